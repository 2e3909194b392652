"""Outlier bounds of the state-feedback controllers (issue 19, problem 10), declaration to generated C.

- the default rule (synth.outliers, derive.spec.OUTLIER_RULE) recomputed from design.json's weights and the
  model's scenarios for every lq_servo and lqr model, and never tighter than the simulation's divergence limit
  plus the scenario's offset (so no shipped run that the simulation still counts as alive can trip it);
- the compiled controller (gcc, double and float, through the binding): a sample with one design state just
  beyond its bound (either sign) or at 1e30 is REJECTED_MEASUREMENT with the state untouched and the last
  command held, just inside it is accepted; the issue's case: x[0] = 1e30 into lq_servo leaves the integrators
  where they were and the following commands equal those of the run without it;
- the declaration ``Controller(outlier_bounds=...)``: optional (model.json has no key unless declared), round-trips
  through model.json, is refused in one line for a wrong state, an excluded one, a non-positive or NaN value, or
  the oscillator kind; a declared bound reaches design.json and the C constant; codegen refuses a design.json
  whose bounds are missing, not finite and positive, or for other states.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy as sp

from underact.codegen import emit_common
from underact.codegen import outliers as c_outliers
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.binding import CtrlStatus, Library
from underact.codegen.build import BuildConfig, have_compiler, make
from underact.codegen.errors import ArtefactError
from underact.codegen.plant import CNames
from underact.derive import registry, spec_check, spec_json
from underact.derive.errors import ModelError
from underact.derive.spec import DEFAULT_PERTURBATION, Controller
from underact.synth import outliers
from underact.synth.design import design
from underact.synth.load import load
from underact.synth.serialise import to_json

ROOT = Path(__file__).resolve().parent.parent


def _doc(model: str) -> dict[str, Any]:
    try:
        return dict(json.loads((ROOT / "generated" / model / "design.json").read_text(encoding="utf-8")))
    except (OSError, ValueError):
        return {}


MODELS = [m for m in registry.available() if _doc(m).get("kind") in ("lq_servo", "lqr")]
SERVO_MODELS = [m for m in MODELS if _doc(m)["kind"] == "lq_servo"]


def test_synth_uses_the_simulations_divergence_limits() -> None:
    assert outliers.DIVERGE_LIMIT == emit_common.DIVERGE_LIMIT
    assert outliers.DIVERGE_RATE_LIMIT == emit_common.DIVERGE_RATE_LIMIT


@pytest.mark.parametrize("model", MODELS)
def test_default_rule_from_design_json(model: str) -> None:
    d = _doc(model)
    mj = json.loads((ROOT / "generated" / model / "model.json").read_text(encoding="utf-8"))
    names = d["names"]["model_state"]
    kept = d["names"]["design_state_indices"]
    n_pos = len(mj["x_c"])
    x_eq = d["operating_point"]["x"]
    q = np.diag(np.asarray(d["continuous"]["Q"], dtype=float))
    scen = mj.get("scenarios", [])
    ob = d["outlier_bounds"]
    assert ob["declared"] == [] and set(ob["bound"]) == {names[i] for i in kept}
    for j, i in enumerate(kept):
        if scen:
            e = max(abs(s["initial"].get(names[i], x_eq[i]) - x_eq[i]) for s in scen)
        else:
            e = DEFAULT_PERTURBATION if i < n_pos else 0.0
        lim = 1000.0 if i >= n_pos else 10.0
        want = max(10.0 / math.sqrt(q[j]) if q[j] > 0 else 0.0, lim) + e
        assert ob["bound"][names[i]] == pytest.approx(want, rel=1e-5), names[i]
        assert ob["bound"][names[i]] >= lim + e  # wider than what the simulation still calls alive


# --------------------------------------------------------------------------------------------------------------
# the compiled controller

@pytest.fixture(scope="module")
def libs(tmp_path_factory: pytest.TempPathFactory) -> Any:
    cache: dict[tuple[str, bool], tuple[Library, Any]] = {}

    def get(model: str, float_build: bool) -> tuple[Library, Any]:
        if not have_compiler("gcc"):
            pytest.skip("gcc is not installed")
        if (model, float_build) not in cache:
            folder = ROOT / "generated" / model
            m = load_model(folder / "model.json")
            cfg = BuildConfig("gcc", float_build)
            out = tmp_path_factory.mktemp(f"{model}-{cfg.tag}")
            make(folder / "c", out, cfg, str(out / f"lib{model}.so"))
            cache[(model, float_build)] = (Library(out / f"lib{model}.so", m, float_build=float_build),
                                           load_design_for(folder / "design.json", m))
        return cache[(model, float_build)]

    return get


def _bounds(model: str) -> list[tuple[int, float]]:
    d = _doc(model)
    names = d["names"]["model_state"]
    return [(i, float(d["outlier_bounds"]["bound"][names[i]])) for i in d["names"]["design_state_indices"]]


@pytest.mark.parametrize("float_build", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("model", MODELS)
def test_each_state_beyond_its_bound_is_rejected(model: str, float_build: bool, libs: Any) -> None:
    lib, d = libs(model, float_build)
    v = len(d.variants) - 1
    cfg = lib.ctrl_config(v, lib_law(d))
    st = lib.ctrl_state(cfg)
    ts = float(d.variants[v].Ts)
    u0, s0 = lib.ctrl_step(cfg, st, 0.0, d.x_op)
    assert s0 in (CtrlStatus.OK, CtrlStatus.SATURATED)
    t = ts
    for i, b in _bounds(model):
        for value in (d.x_op[i] + 1.001 * b, d.x_op[i] - 1.001 * b, 1e30, -1e30):
            x = d.x_op.copy()
            x[i] = value
            before = bytes(st)
            u, s = lib.ctrl_step(cfg, st, t, x)
            assert s == CtrlStatus.REJECTED_MEASUREMENT, f"{model}: x[{i}] = {value:g} (bound {b:g}) gave {s!r}"
            assert bytes(st) == before
            np.testing.assert_array_equal(u, u0)
        x = d.x_op.copy()
        x[i] = d.x_op[i] + 0.999 * b  # inside: accepted
        _, s = lib.ctrl_step(cfg, st, t, x)
        assert s in (CtrlStatus.OK, CtrlStatus.SATURATED), f"{model}: x[{i}] inside its bound gave {s!r}"
        u0, _ = lib.ctrl_step(cfg, st, t, d.x_op)
        t += ts


def lib_law(d: Any) -> int:
    return 0 if d.kind == "lqr" else 44


@pytest.mark.parametrize("model", SERVO_MODELS)
def test_one_absurd_sample_leaves_the_integrators_alone(model: str, libs: Any) -> None:
    lib, d = libs(model, False)
    v = len(d.variants) - 1
    ts = float(d.variants[v].Ts)
    rng = np.random.default_rng(19)
    xs = [d.x_op + rng.uniform(-0.1, 0.1, d.x_op.size) for _ in range(40)]
    for law in (44, 46):
        cfg = lib.ctrl_config(v, law)
        clean, dirty = lib.ctrl_state(cfg), lib.ctrl_state(cfg)
        for k, x in enumerate(xs):
            if k == 20:
                w_before = np.array(dirty.w[:])
                bad = x.copy()
                bad[0] = 1e30
                _, s = lib.ctrl_step(cfg, dirty, k * ts, bad)
                assert s == CtrlStatus.REJECTED_MEASUREMENT
                np.testing.assert_array_equal(np.array(dirty.w[:]), w_before)
            uc, _ = lib.ctrl_step(cfg, clean, k * ts, x)
            ud, _ = lib.ctrl_step(cfg, dirty, k * ts, x)
            assert uc.tobytes() == ud.tobytes(), f"law {law} sample {k}"
        assert bytes(clean) == bytes(dirty)
        assert np.all(np.abs(np.array(dirty.w[:])) < 1e3)


# --------------------------------------------------------------------------------------------------------------
# the declaration

def test_absent_unless_declared() -> None:
    assert "outlier_bounds" not in spec_json._controller(Controller())
    for m in registry.available():
        mj = json.loads((ROOT / "generated" / m / "model.json").read_text(encoding="utf-8"))
        assert "outlier_bounds" not in (mj.get("controller") or {}), m


def test_declaration_round_trips() -> None:
    th, th_dot = sp.Symbol("theta", real=True), sp.Symbol("theta_dot", real=True)
    c = Controller(kind="lqr", outlier_bounds={th_dot: 50.0, th: 1.5})
    doc = {"controller": spec_json._controller(c)}
    assert doc["controller"]["outlier_bounds"] == {"theta": 1.5, "theta_dot": 50.0}
    back = spec_json.read_controller(doc, {"theta": th, "theta_dot": th_dot})
    assert back is not None and back.outlier_bounds == {th: 1.5, th_dot: 50.0}


@pytest.mark.parametrize(("bounds", "kind", "match"), [
    ({"nope": 1.0}, "lqr", "not a state of the reduced state"),
    ({"x": 1.0}, "lqr", "controller.excluded leaves out"),
    ({"theta": 0.0}, "lqr", "finite positive"),
    ({"theta": -1.0}, "lq_servo", "finite positive"),
    ({"theta": math.nan}, "lqr", "finite positive"),
    ({"theta": math.inf}, "lqr", "finite positive"),
    ({"theta": "1"}, "lqr", "finite positive"),
    ({"theta": True}, "lqr", "finite positive"),
    ({"theta": 1.0}, "oscillator", "measurement_bound"),
])
def test_bad_declarations_are_refused(bounds: dict[str, Any], kind: str, match: str) -> None:
    x, th = sp.Symbol("x", real=True), sp.Symbol("theta", real=True)
    state = [x, th, sp.Symbol("x_dot", real=True), sp.Symbol("theta_dot", real=True)]
    syms = {s.name: s for s in state} | {"nope": sp.Symbol("nope", real=True)}
    c = Controller(kind=kind, excluded={x: "cyclic"}, outlier_bounds={syms[k]: v for k, v in bounds.items()})
    with pytest.raises(ModelError, match=match):
        spec_check._check_outlier_bounds(c, state)
    with pytest.raises(ModelError, match="give a dict"):
        spec_check._check_outlier_bounds(dataclasses.replace(c, outlier_bounds=[1.0]), state)  # type: ignore[arg-type]


def test_declared_bound_reaches_design_json_and_the_c(tmp_path: Path) -> None:
    mj = json.loads((ROOT / "generated" / "cart_pole" / "model.json").read_text(encoding="utf-8"))
    mj["controller"]["outlier_bounds"] = {"theta": 0.5}
    path = tmp_path / "model.json"
    path.write_text(json.dumps(mj), encoding="utf-8")
    doc = to_json(design(load(path, "cart_pole")))
    ob = doc["outlier_bounds"]
    assert ob["declared"] == ["theta"] and ob["bound"]["theta"] == 0.5
    assert ob["bound"]["x"] == _doc("cart_pole")["outlier_bounds"]["bound"]["x"]  # the others: the default
    dpath = tmp_path / "design.json"
    dpath.write_text(json.dumps(doc), encoding="utf-8")
    m = load_model(path)
    da = load_design_for(dpath, m)
    names = [s.name for s in (*m.x, *m.xd)]
    got = c_outliers.bounds(da, names)
    assert got[names.index("theta")] == 0.5
    assert "CART_POLE_CTRL_R(0.5)" in c_outliers.table(CNames("cart_pole"), "x_bound", got)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d.pop("outlier_bounds"), "has no outlier_bounds"),
    (lambda d: d["outlier_bounds"]["bound"].pop("theta"), "the design states are"),
    (lambda d: d["outlier_bounds"]["bound"].update(nope=1.0), "the design states are"),
    (lambda d: d["outlier_bounds"]["bound"].update(theta=-1.0), "not a finite positive"),
    (lambda d: d["outlier_bounds"]["bound"].update(theta=0.0), "not a finite positive"),
    (lambda d: d["outlier_bounds"]["bound"].update(theta="1"), "not a finite positive"),
    (lambda d: d["outlier_bounds"].update(bound=[1.0]), "has no outlier_bounds"),
])
def test_codegen_refuses_bad_bounds(edit: Any, match: str) -> None:
    m = load_model(ROOT / "generated" / "cart_pole" / "model.json")
    da = load_design_for(ROOT / "generated" / "cart_pole" / "design.json", m)
    doc = json.loads(json.dumps(da.doc))
    edit(doc)
    names = [s.name for s in (*m.x, *m.xd)]
    with pytest.raises(ArtefactError, match=match):
        c_outliers.bounds(dataclasses.replace(da, doc=doc), names)
