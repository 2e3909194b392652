"""Issue 6: every generated controller on a Cortex-M4F under QEMU reproduces the host (replay and closed loop).

Parametrised over the models with generated C (firmware.targets.discover), so the next model is tested the day
its C is generated. The toolchain tests skip, saying why, when arm-none-eabi-gcc, newlib or qemu-system-arm is
absent (`make test` installs them first through `make firmware-tools`); the report, bound, recipe and
stack-graph logic is tested without them. The stage runs once per session (all models, every law, both
precisions, the closed loops: about 20 s on two cores).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from underact.codegen.artefacts import DesignArtefact, Gains
from underact.codegen.errors import CodegenError
from underact.firmware import __main__ as cli
from underact.firmware import bounds, closed_loop, kinds, report, targets, toolchain

GENERATED = Path(__file__).resolve().parent.parent / "generated"
MODELS = targets.discover(GENERATED)
MISSING = toolchain.missing_tools()
needs_target = pytest.mark.skipif(
    bool(MISSING), reason=f"firmware toolchain missing: {', '.join(MISSING)} (`make firmware-tools` installs "
                          f"{' '.join(toolchain.PACKAGES)} with apt-get, as root)")
#: Double libm functions a float32 controller object must not call.
DOUBLE_LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "sqrt", "pow", "fabs"}


@pytest.fixture(scope="session")
def fw(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    if MISSING:
        pytest.skip(f"firmware toolchain missing: {', '.join(MISSING)}")
    out = tmp_path_factory.mktemp("firmware")
    return cli.run_all(out, generated=GENERATED, jobs=os.cpu_count() or 1), out


def _model(doc: dict[str, Any], name: str) -> dict[str, Any]:
    m: dict[str, Any] = doc["models"][name]
    if "skipped" in m:
        pytest.skip(f"{name}: skipped: {m['skipped']}")
    return m


@needs_target
@pytest.mark.parametrize("name", MODELS)
def test_replay_within_the_derived_bound(fw: tuple[dict[str, Any], Path], name: str) -> None:
    doc = fw[0]
    m = _model(doc, name)
    assert m["per_law"], name
    for law, pl in m["per_law"].items():
        b = pl["bound"]
        e = max(b["host_f32_vs_host_f64"], b["input_rounding_sensitivity"], bounds.F32_FLOOR)
        assert b["f32"] == pytest.approx(bounds.FACTOR * e, rel=1e-12)
        assert b["f64"] == pytest.approx(bounds.FACTOR * e / 2**-24 * 2**-53, rel=1e-12)
        assert pl["records"] >= 100 and pl["host_status"] == "ok"
        for image in pl["images"]:
            i = doc["images"][image]
            assert (i["model"], i["law"]) == (name, law)
            assert i["records"] == pl["records"]
            assert i["max_err_bound"] == b[i["precision"]]
            assert i["max_err_vs_host"] <= i["max_err_bound"], i["worst_case"]
            assert i["max_err_bound"] < 1e-3  # a check that can fail: far below 1 % of the command range
            if i["precision"] == "f32":  # it really computes in float: far above double rounding
                assert i["max_err_vs_host"] > 1e-9, image


@needs_target
@pytest.mark.parametrize("name", MODELS)
def test_closed_loop_within_one_percent_of_the_host(fw: tuple[dict[str, Any], Path], name: str) -> None:
    m = _model(fw[0], name)
    if not kinds.recipe(m["kind"]).closed_loop:
        pytest.skip(f"{name}: kind {m['kind']} runs no closed loop on the target")
    cl = m["closed_loop"]
    assert cl["status"] == "ok" and cl["rtol"] == 0.01
    assert cl["figures"]["status"]["host_ctrl_f32"] == "ok"
    held = 0
    for k, f in cl["figures"].items():
        assert closed_loop.agrees(f["target"], f["host_ctrl_f32"], rtol=0.01, atol=cl["noise_floor"]), (k, f)
        held += not f["below_noise_floor"] and isinstance(f["target"], float)
    assert held >= 3, cl["figures"]  # the comparison is not vacuous
    assert [b for b in report.check(fw[0]) if b.startswith(name)] == []


@needs_target
@pytest.mark.parametrize("name", MODELS)
def test_report_has_every_figure(fw: tuple[dict[str, Any], Path], name: str) -> None:
    m = _model(fw[0], name)
    images = [img for pl in m["per_law"].values() for img in pl["images"]]
    assert {fw[0]["images"][i]["precision"] for i in images} == set(targets.PRECISIONS)
    for image in images:
        e = fw[0]["images"][image]
        assert e["flash_bytes"] > 0 and e["ram_bytes"] > 0
        assert e["stack_path"][0] == f"{name}_ctrl_step" and e["stack_bytes"] > 0
        assert 0 < e["stack_measured_bytes"] < 4096  # the path taken, with the library callees static omits
        assert 10 < e["instructions_per_step"] < 100_000
        assert 0 < e["controller_flash_bytes"] < e["flash_bytes"]
    if kinds.recipe(m["kind"]).closed_loop:
        assert m["closed_loop"]["image"]["flash_bytes"] > 0


@needs_target
@pytest.mark.parametrize("name", MODELS)
def test_float_controller_has_no_double_arithmetic(fw: tuple[dict[str, Any], Path], name: str) -> None:
    """The f32 object calls no soft-double helper (__aeabi_d*) and no double libm function."""
    m = _model(fw[0], name)
    for pl in m["per_law"].values():
        (image,) = [i for i in pl["images"] if i.endswith("_f32")]
        obj = fw[1] / image / f"{name}_ctrl.o"
        nm = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True, check=True,
                            cwd=obj.parent).stdout
        undefined = {line.split()[-1] for line in nm.splitlines() if line.strip()}
        assert not {s for s in undefined if s.startswith("__aeabi_d")}, undefined
        assert not undefined & DOUBLE_LIBM, undefined


@needs_target
def test_report_is_valid_json_and_covers_every_model(fw: tuple[dict[str, Any], Path], tmp_path: Path) -> None:
    report.write(fw[0], tmp_path / "report.json")

    def refuse(c: str) -> float:
        raise ValueError(f"not JSON: {c}")

    doc = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"), parse_constant=refuse)
    assert set(doc["models"]) == set(MODELS)
    for name, why in doc["skipped"].items():
        assert doc["models"][name] == {"skipped": why} and why
    assert report.check(doc) == []
    assert "max_err_bound" in doc["methods"] and doc["target"]["machine"].startswith("qemu-system-arm")


# ---- without the toolchain ----

def test_static_stack_follows_the_deepest_chain(tmp_path: Path) -> None:
    ci = tmp_path / "a.ci"
    ci.write_text('graph: { node: { title: "step" label: "step\\na.c:1:1\\n40 bytes (static)" }\n'
                  'node: { title: "a.c:law" label: "law\\na.c:2:1\\n24 bytes (static)" }\n'
                  'node: { title: "a.c:leaf" label: "leaf\\na.c:3:1\\n8 bytes (static)" }\n'
                  'edge: { sourcename: "step" targetname: "a.c:law" label: "" }\n'
                  'edge: { sourcename: "step" targetname: "a.c:leaf" label: "" }\n'
                  'edge: { sourcename: "a.c:law" targetname: "sinf" label: "" }\n}\n', encoding="utf-8")
    st = toolchain.static_stack([ci], "step")
    assert (st.bytes, st.path, st.external) == (64, ("step", "law"), ("sinf",))
    ci.write_text(ci.read_text(encoding="utf-8").replace('targetname: "sinf"', 'targetname: "step"'),
                  encoding="utf-8")
    with pytest.raises(CodegenError, match="recursion"):
        toolchain.static_stack([ci], "step")


def test_check_names_a_violation() -> None:
    worst = {"record": 3}
    doc = {"images": {"x_f64": {"max_err_vs_host": 1e-9, "max_err_bound": 1e-12, "worst_case": worst},
                      "x_f32": {"max_err_vs_host": 1e-7, "max_err_bound": 2e-6, "worst_case": worst}},
           "models": {"x": {"closed_loop": {"rtol": 0.01, "noise_floor": 1e-9, "figures": {
               "a": {"target": 1.0, "host_ctrl_f32": 1.005}, "b": {"target": 1e-12, "host_ctrl_f32": 3e-12},
               "c": {"target": 2.0, "host_ctrl_f32": 1.0}}}}, "y": {"skipped": "why"}}}
    msgs = report.check(doc)
    assert len(msgs) == 2 and msgs[0].startswith("x_f64: error 1e-09")
    assert msgs[1].startswith("x closed loop: c = 2.0")


def _target(**kw: Any) -> targets.ControllerTarget:
    base: dict[str, Any] = dict(model="m", kind="lq_servo", c_dir=Path("/nonexistent"), n_in=8, n_out=3, variant=2,
                                variant_label="Ts0.02", sample_time=0.02, law_name="46", law_number=46)
    return targets.ControllerTarget(**(base | kw))


def test_adapter_is_written_from_the_common_api() -> None:
    t = _target()
    text = t.adapter()
    for s in ('#include "m_ctrl.h"', "typedef m_ctrl_real_t fw_real_t;", "#define FW_NIN M_CTRL_NX",
              "#define FW_NOUT M_CTRL_NU", "m_ctrl_config_init(&fw_cfg, 2, 46)", "m_ctrl_init(&fw_cfg, &fw_st)",
              "m_ctrl_step(&fw_cfg, &fw_st, t, in, out)"):
        assert s in text, s
    assert (t.image("f32"), t.float_define, t.step_function) == ("m_ctrl_law46_f32", "-DM_CTRL_FLOAT", "m_ctrl_step")
    assert _target(law_name="lqr", law_number=0).image("f64") == "m_ctrl_lqr_f64"


def test_laws_come_from_the_codegen_kinds() -> None:
    from underact.base import kinds as registry
    from underact.kinds.lq_servo import emit as lq_servo
    from underact.kinds.lqr import emit as lqr

    assert targets.laws_of("lq_servo") == lq_servo.LAWS and targets.laws_of("lqr") == lqr.LAWS
    for kind in registry.names():
        assert kinds.recipe(kind).primary_law in dict(targets.laws_of(kind)), kind


def test_the_discrete_design_with_the_largest_sample_time() -> None:
    g = [Gains(label, ts, np.zeros((1, 1)), np.zeros((1, 0))) for label, ts in
         (("continuous", None), ("Ts0.001", 0.001), ("Ts0.02", 0.02))]
    d = DesignArtefact(sha256="", kind="lqr", x_op=np.zeros(1), u_g=np.zeros(1), continuous=g[0],
                       discrete=tuple(g[1:]), integrator="", kept=(0,), doc={})
    assert targets.discrete_variant(d) == (2, "Ts0.02", 0.02)
    # a kind whose gains the loader does not parse: the same order from design.json's keys
    raw = DesignArtefact(sha256="", kind="oscillator", x_op=np.zeros(1), u_g=np.zeros(1), continuous=None,
                         discrete=(), integrator="", kept=(0,), doc={"discrete": {"0.02": {}, "0.005": {}}})
    assert targets.discrete_variant(raw) == (1, "Ts0.02", 0.02)
    with pytest.raises(targets.NoFirmware, match="no discrete design"):
        targets.discrete_variant(DesignArtefact(sha256="", kind="lqr", x_op=np.zeros(1), u_g=np.zeros(1),
                                                continuous=g[0], discrete=(), integrator="", kept=(0,), doc={}))


def test_a_kind_without_a_recipe_is_skipped_with_the_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    from underact.base import kinds as registry
    from underact.kinds.lqr import firmware as part

    with pytest.raises(registry.UnknownKindError, match="controller kind 'mpc' is unknown"):
        kinds.recipe("mpc")
    monkeypatch.setattr(part, "RECIPE", None)
    with pytest.raises(targets.NoFirmware, match="'lqr' has no firmware recipe yet; set RECIPE in kinds/lqr"):
        kinds.recipe("lqr")


def test_driver_plant_and_arguments() -> None:
    assert kinds.driver_plant(("full", "reduced")) == "full"
    assert kinds.driver_plant(("reduced",)) == "reduced"
    with pytest.raises(targets.NoFirmware, match="lists no plants"):
        kinds.driver_plant(())
    run = kinds.DriverRun(plants=("full", "reduced"), law="46", variant="Ts0.02", csv="/o.csv", log_every=20,
                          scenario="s")
    assert kinds.recipe("lq_servo").argv(run) == ["full", "46", "Ts0.02", "/o.csv", "20", "0", "0", "1", "s"]


def test_bounds_follow_the_stated_rule() -> None:
    ref = np.array([[1.0, -2.0], [0.5, 0.25]])
    f32 = ref * (1 + 1e-6)
    b = bounds.derive(host_f64=ref, host_f32=f32, host_f64_rounded_inputs=ref)
    assert b.host_f32 == pytest.approx(1e-6) and b.input_rounding == 0.0
    assert b.f32 == pytest.approx(4e-6) and b.f64 == pytest.approx(4e-6 * 2.0**-29)
    tiny = bounds.derive(host_f64=ref, host_f32=ref, host_f64_rounded_inputs=ref)
    assert tiny.f32 == bounds.FACTOR * bounds.F32_FLOOR  # never below one float32 ulp


def test_closed_loop_figures_flatten_and_compare() -> None:
    flat = closed_loop.flatten({"outputs": {"y": {"rms": 1, "lag": None}}, "u_min": [1.0, 2.0], "status": "ok"})
    assert flat == {"outputs.y.lag": None, "outputs.y.rms": 1.0, "status": "ok", "u_min.0": 1.0, "u_min.1": 2.0}
    assert closed_loop.agrees(1e-18, 3e-18, rtol=0.01, atol=1e-9)
    assert not closed_loop.agrees(1.0, 1.02, rtol=0.01, atol=1e-9)
    assert not closed_loop.agrees(None, 1.0, rtol=0.01, atol=1.0) and closed_loop.agrees(None, None, rtol=0, atol=0)


def _tracking_run() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Host double commands of two inputs, one crossing zero while tracking (the case where a per-record relative
    error measured cancellation), the float32 build of them and the double build on float32-rounded inputs."""
    t = np.linspace(0.0, 10.0, 1001)
    ref = np.column_stack([2.0 * np.sin(2 * np.pi * 0.5 * t), 9.81 + 0.3 * np.cos(t)])
    f32 = ref.astype(np.float32).astype(float) + 1e-7 * np.sin(7 * t)[:, None]
    return ref, f32, ref + 1e-8 * np.cos(3 * t)[:, None]


def test_replay_error_is_per_input_against_the_command_range() -> None:
    ref, f32, rounded = _tracking_run()
    assert np.array_equal(bounds.command_ranges(ref), np.abs(ref).max(axis=0))
    assert np.array_equal(bounds.command_ranges(np.zeros((3, 2))), np.ones(2))  # zero throughout: absolute
    e = bounds.scaled_errors(f32, ref)
    assert e.shape == ref.shape and bounds.max_error(f32, ref) == float(e.max()) < 1e-6
    # the per-record relative figure of before, for the single input that crosses zero (pivoted_ball_beam's case),
    # was large here (it measured cancellation): the figure per input against its range is not
    one = slice(0, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_record = np.max(np.abs(f32[:, one] - ref[:, one]), axis=1) / np.max(np.abs(ref[:, one]), axis=1)
    assert np.nanmax(per_record[1:]) > 100 * bounds.max_error(f32[:, one], ref[:, one])
    bad = f32.copy()
    bad[5, 1] = np.nan
    assert bounds.max_error(bad, ref) == math.inf


@pytest.mark.parametrize("precision", ["f32", "f64"])
@pytest.mark.parametrize("record", [0, 250, 500, 1000])  # record 500: the first input passes zero there
@pytest.mark.parametrize("column", [0, 1])
def test_a_command_altered_by_one_percent_of_its_range_fails(precision: str, record: int, column: int) -> None:
    ref, f32, rounded = _tracking_run()
    b = bounds.derive(host_f64=ref, host_f32=f32, host_f64_rounded_inputs=rounded)
    assert b.f32 < 1e-5 and b.f64 < 1e-13, b
    target = f32 if precision == "f32" else ref.copy()
    worst = {"record": 0}

    def doc(u: np.ndarray) -> dict[str, Any]:
        return {"images": {f"m_{precision}": {"max_err_vs_host": bounds.max_error(u, ref),
                                               "max_err_bound": b.for_precision(precision), "worst_case": worst}},
                "models": {}}

    assert report.check(doc(target)) == []  # the faithful replay passes
    corrupted = target.copy()
    corrupted[record, column] += 0.01 * bounds.command_ranges(ref)[column]
    msgs = report.check(doc(corrupted))
    assert len(msgs) == 1 and msgs[0].startswith(f"m_{precision}: error 0.01 of the command range"), msgs
    tiny = target.copy()  # and a far smaller corruption still fails the float32 bound: it bites
    tiny[record, column] += 1e-4 * bounds.command_ranges(ref)[column]
    assert report.check(doc(tiny)) != []
