"""Law 46+FF (issue 15): the periodic stable inversion, its generated C, the closed loops and the refusals.

The inversion is read from the committed design.json (computed once by ``make synth``, not here), checked against
model.json's own reduced dynamics in the M_c form (seed 001 eq. 30), which the solver never saw (it solved derive's
explicit ẍ_c); the generated C's x_d, u_ff and law 46+FF against NumPy on design.json's numbers, double and float;
the §4.1 closed loops on the compiled driver against the issue's targets; and each bad input refused in one line.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy as sp

from underact.codegen import testing
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.binding import Library
from underact.codegen.build import BuildConfig, make
from underact.derive.serialise import load_expr
from underact.sim import metrics as sim_metrics
from underact.sim import run as sim
from underact.sim.kinds.state_feedback import Run, execute
from underact.synth import inversion
from underact.synth.linearise import LinearModel
from underact.synth.serialise import hold_coefficients

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("ball_beam", "pivoted_ball_beam")
LAW46FF, LAW46FF_TK, LAW46FF_MID = 460, 461, 462


def _design(name: str) -> dict[str, Any]:
    doc: dict[str, Any] = json.loads((ROOT / "generated" / name / "design.json").read_text())
    return doc


def _ff(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    ff = _design(name)["feedforward"]
    return np.array(ff["x_d"]["coefficients"]), np.array(ff["u_ff"]["coefficients"]), float(ff["omega_rad_s"])


# The inversion itself ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", MODELS)
def test_inversion_satisfies_the_reduced_dynamics_in_M_c_form(name: str) -> None:
    """M_c ẍ_d + C_c ẋ_d + F_gc − Q_c = B_c u_ff and y(x_d) = r on 200 times of the period, from model.json."""
    doc = json.loads((ROOT / "generated" / name / "model.json").read_text())
    X, U, w = _ff(name)
    pos = [load_expr(s) for s in doc["x_c"]]
    vel = [load_expr(s) for s in doc["xd_c"]]
    u = [load_expr(s) for s in doc["u"]]
    vals = {load_expr(v["symbol"]): float(v["numeric"]) for v in doc["parameters"].values()}
    M, C, F, B, Q = (sp.Matrix(load_expr(doc[k])).xreplace(vals) for k in ("M_c", "C_c", "F_gc", "B_c", "Q_c"))
    n = len(pos)
    acc = sp.symbols(f"a0:{n}", real=True)
    res = M * sp.Matrix(acc) + C * sp.Matrix(vel) + F - Q - B * sp.Matrix(u)
    f = sp.lambdify([*pos, *vel, *acc, *u], list(res), modules="numpy")
    t = np.linspace(0.0, 2 * math.pi / w, 200, endpoint=False)
    x = inversion.evaluate(X, w, t)
    a = inversion.evaluate(X[n:], w, t, derivative=1)
    uu = inversion.evaluate(U, w, t)
    r = np.array([np.broadcast_to(v, t.shape) for v in f(*x, *a, *uu)])
    assert float(np.max(np.abs(r))) <= 1e-8 * max(1.0, float(np.max(np.abs(uu))))
    # The velocities are the positions' derivatives, exactly.
    np.testing.assert_allclose(x[n:], inversion.evaluate(X[:n], w, t, derivative=1), atol=1e-12)
    # The outputs follow the declared reference (a coordinate not referenced is held at its operating value 0).
    ref = doc["controller"]["reference"]
    rvals = {load_expr(p["symbol"]): float(p["numeric"]) for p in ref["parameters"].values()}
    ts = load_expr(ref["time"])
    for i, s in enumerate(pos):
        if s.name in ref["r"]:
            want = sp.lambdify([ts], load_expr(ref["r"][s.name]).xreplace(rvals), modules="numpy")(t)
            np.testing.assert_allclose(x[i], want, atol=1e-11)
        elif s.name in doc["outputs"]:
            np.testing.assert_allclose(x[i], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", MODELS)
def test_convergence_study_and_linear_check(name: str) -> None:
    ff = _design(name)["feedforward"]
    conv = ff["convergence"]
    res = [c["dynamics_residual"] for c in conv]
    assert conv[-1]["harmonics"] == ff["harmonics"] and res[-1] <= ff["residual"]["tolerance"]
    # The kept N has the smallest residual (an odd solution gains nothing from an even harmonic, so the residual
    # need not fall at every step: it is measured on each N's own check grid).
    assert res[-1] == min(res) and res[-1] < 1e-3 * res[0], res
    assert all(r > ff["residual"]["tolerance"] for r in res[:-1])  # and the first N that meets it is kept
    # The linear solution agrees to the size of the nonlinear terms (amplitude² effects), far below the signal.
    X = np.array(ff["x_d"]["coefficients"])
    assert ff["linear_check"]["x_d_max_abs_diff"] <= 1e-4 * float(np.max(np.abs(X)))


def test_ball_beam_internal_dynamics_and_law46_prediction() -> None:
    """The zero dynamics of φ_F are ±√(m_O g r_O / J_O); the linear loop predicts law 46's measured drift."""
    d = _design("ball_beam")
    ff, p = d["feedforward"], d["parameters"]
    rate = math.sqrt(p["m_O"] * p["g"] * p["r_O"] / p["J_O"])
    zeros = sorted(z[0] for z in ff["internal_dynamics_eigenvalues"])
    np.testing.assert_allclose(zeros, [-rate, rate], rtol=1e-9)
    amp = dict(zip(d["names"]["outputs"], ff["law46_linear_error"]["amplitude"], strict=True))
    assert 7e-3 < amp["p_Ox"] < 9e-3  # README: law 46 leaves |p_O| up to 8.06 mm on the full plant


def test_hold_options_are_the_shifted_and_averaged_series() -> None:
    """mean over [t, t + Ts] of u_ff equals the 'average' series at t, and 'midpoint' is u_ff(t + Ts/2)."""
    X, U, w = _ff("ball_beam")
    Ts = 0.02
    h = hold_coefficients(U, w, Ts)
    t = np.linspace(0.0, 5.0, 13)
    fine = np.linspace(0.0, Ts, 2001)
    mean = np.array([np.trapezoid(inversion.evaluate(U, w, tk + fine), fine, axis=1) / Ts for tk in t]).T
    np.testing.assert_allclose(inversion.evaluate(h["average"], w, t), mean, atol=1e-9)
    np.testing.assert_allclose(inversion.evaluate(h["midpoint"], w, t), inversion.evaluate(U, w, t + Ts / 2),
                               atol=1e-12)


# Refusals on synthetic inputs ----------------------------------------------------------------------------------
def _linear(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> LinearModel:
    return LinearModel(A=A, B=B, C=C, D=np.zeros((C.shape[0], B.shape[1])), A_symbolic=A, B_symbolic=B,
                       residual=np.zeros(A.shape[0]), A_raw_diff=0.0, B_raw_diff=0.0)


def test_imaginary_axis_internal_dynamics_name_the_harmonic() -> None:
    """Two masses and a spring, the driven one tracked: its partner's ±j√(k/m₂) at harmonic 2 is refused."""
    k, m1, m2 = 4.0, 1.0, 1.0  # internal dynamics ±2j rad/s
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0], A[2, 1], A[3, 0], A[3, 1] = -k / m1, k / m1, k / m2, -k / m2
    B = np.array([[0.0], [0.0], [1.0 / m1], [0.0]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    with pytest.raises(inversion.InversionError, match=r"imaginary axis at harmonic 2 of the reference"):
        inversion.check_harmonics(_linear(A, B, C), 1.0, 4)
    zeros = inversion.check_harmonics(_linear(A, B, C), 1.5, 4)  # 2 rad/s is no harmonic of 1.5 rad/s
    np.testing.assert_allclose(sorted(zeros.imag), [-2.0, 2.0], atol=1e-9)


def test_fundamental_of_references() -> None:
    t = sp.Symbol("t", real=True)
    w, h = inversion.fundamental({"r": sp.sin(2 * t) + sp.cos(3 * t) ** 2}, t, max_harmonics=24)
    assert math.isclose(w, 1.0) and h == 6  # cos² 3t has harmonic 6 of the common 1 rad/s
    with pytest.raises(inversion.InversionError, match="not periodic"):
        inversion.fundamental({"r": t * sp.sin(t)}, t, max_harmonics=24)
    with pytest.raises(inversion.InversionError, match="not linear in t"):
        inversion.fundamental({"r": sp.sin(t**2)}, t, max_harmonics=24)
    with pytest.raises(inversion.InversionError, match="no common period"):
        inversion.fundamental({"r": sp.sin(t) + sp.sin(sp.sqrt(2) * t)}, t, max_harmonics=24)
    with pytest.raises(inversion.InversionError, match="cannot resolve"):
        inversion.fundamental({"r": sp.sin(t) + sp.sin(sp.Rational(31, 30) * t)}, t, max_harmonics=24)
    with pytest.raises(inversion.InversionError, match="does not depend on time"):
        inversion.fundamental({"r": sp.Float(0.1)}, t, max_harmonics=24)


# Bad declarations through the command lines: one line, exit 2, no design.json -----------------------------------
PENDULUM = '''
import sympy as sp

from underact.derive.model import MechanicalModel, OperatingPoint, coordinates, parameter
from underact.derive.spec import Controller, Reference


def model() -> MechanicalModel:
    m = parameter("m", 0.5, "kg", "bob mass")
    l = parameter("l", 0.3, "m", "rod length")
    g = parameter("g", 9.81, "m/s^2", "gravity")
    (th,), (th_d,) = coordinates("theta")
    tau, t = sp.Symbol("tau", real=True), sp.Symbol("t", real=True)
    return MechanicalModel(
        name="ffpend", title="Inverted pendulum", source="test",
        parameters=(m, l, g), q=(th,), qd=(th_d,),
        kinetic=m.symbol * l.symbol**2 * th_d**2 / 2,
        potential=m.symbol * g.symbol * l.symbol * sp.cos(th),
        inputs=(tau,), B=sp.Matrix([[1]]),
        outputs={"theta": th},
        operating_point=OperatingPoint(state={th: 0, th_d: 0}, inputs={tau: 0}),
        controller=Controller(kind="lq_servo", reference=Reference(time=t, r={th: REFERENCE}),
                              options=OPTIONS),
    )
'''

CASES = {
    "non_periodic": ("0.1 * sp.tanh(t)", '{"feedforward": 1}', r"is not periodic in t"),
    "unresolvable_period": ("0.1 * sp.sin(t) + 0.1 * sp.sin(sp.sqrt(2) * t)", '{"feedforward": 1}',
                            r"have no common period"),
    "not_converging": ("0.8 * sp.sin(2 * sp.pi * t)", '{"feedforward": 1, "feedforward_max_harmonics": 2}',
                       r"did not converge: residual \S+ \(dynamics\) and \S+ \(outputs\) at 2 harmonics"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_feedforward_is_refused_in_one_line(case: str, tmp_path: Path) -> None:
    ref, opts, pattern = CASES[case]
    models, gen = tmp_path / "models", tmp_path / "generated"
    models.mkdir()
    (models / "ffpend.py").write_text(PENDULUM.replace("REFERENCE", ref).replace("OPTIONS", opts))
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True,
                              check=False, timeout=300)

    d = run("-m", "underact.derive", "--out", str(gen), "ffpend")
    assert d.returncode == 0, d.stderr
    s = run("-m", "underact.synth", "--out", str(gen), "ffpend")
    lines = s.stderr.strip().splitlines()
    assert s.returncode == 2 and len(lines) == 1, s.stderr
    assert re.match(r"^error: synth: ", lines[0]) and re.search(pattern, lines[0]), lines[0]
    assert not (gen / "ffpend" / "design.json").exists()
    assert not list((gen / "ffpend").glob("*.tmp*"))


SPRING = '''
import sympy as sp

from underact.derive.model import MechanicalModel, OperatingPoint, coordinates, parameter
from underact.derive.spec import Controller, Reference


def model() -> MechanicalModel:
    m1 = parameter("m1", 1.0, "kg", "driven mass")
    m2 = parameter("m2", 1.0, "kg", "free mass")
    k = parameter("k", 4.0, "N/m", "spring between them")
    (x1, x2), (v1, v2) = coordinates("x1 x2")
    f, t = sp.Symbol("f", real=True), sp.Symbol("t", real=True)
    return MechanicalModel(
        name="ffspring", title="Two masses and a spring", source="test",
        parameters=(m1, m2, k), q=(x1, x2), qd=(v1, v2),
        kinetic=(m1.symbol * v1**2 + m2.symbol * v2**2) / 2, potential=k.symbol * (x1 - x2) ** 2 / 2,
        inputs=(f,), B=sp.Matrix([[1], [0]]), outputs={"x1": x1},
        operating_point=OperatingPoint(state={x1: 0, x2: 0, v1: 0, v2: 0}, inputs={f: 0}),
        controller=Controller(kind="lq_servo", reference=Reference(time=t, r={x1: 0.01 * sp.sin(2 * t)}),
                              options={"feedforward": 1}),
    )
'''


def test_resonant_internal_dynamics_are_refused_by_synth(tmp_path: Path) -> None:
    """x1 tracked at 2 rad/s leaves x2'' = (k/m2)(x1 - x2): eigenvalues ±2j at harmonic 1, no bounded x2."""
    models, gen = tmp_path / "models", tmp_path / "generated"
    models.mkdir()
    (models / "ffspring.py").write_text(SPRING)
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True,
                              check=False, timeout=300)

    assert run("-m", "underact.derive", "--out", str(gen), "ffspring").returncode == 0
    s = run("-m", "underact.synth", "--out", str(gen), "ffspring")
    lines = s.stderr.strip().splitlines()
    assert s.returncode == 2 and len(lines) == 1, s.stderr
    assert re.search(r"^error: synth: .*eigenvalue on the imaginary axis at harmonic 1 of the reference", lines[0])
    assert not (gen / "ffspring" / "design.json").exists()


def test_feedforward_option_is_checked_by_derive(tmp_path: Path) -> None:
    models, gen = tmp_path / "models", tmp_path / "generated"
    models.mkdir()
    (models / "ffpend.py").write_text(PENDULUM.replace("REFERENCE", "0.1 * sp.sin(t)")
                                      .replace("OPTIONS", '{"feedforward": 2}'))
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}
    d = subprocess.run([sys.executable, "-m", "underact.derive", "--out", str(gen), "ffpend"], cwd=ROOT, env=env,
                       capture_output=True, text=True, check=False, timeout=300)
    assert d.returncode == 2 and "controller option feedforward = 2" in d.stderr, d.stderr
    assert not (gen / "ffpend").exists()


# The generated C --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def libs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, bool], Library]:
    tmp = tmp_path_factory.mktemp("ff")
    out = {}
    for name in MODELS:
        src = testing.sources(name)
        model = load_model(src.model_path)
        for fl in (False, True):
            bdir = tmp / name / BuildConfig(float_build=fl).tag
            make(src.folder, bdir, BuildConfig(float_build=fl), str(bdir / f"lib{name}.so"))
            out[(name, fl)] = Library(bdir / f"lib{name}.so", model, float_build=fl)
    return out


@pytest.mark.parametrize("fl", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("name", MODELS)
def test_c_feedforward_and_law_match_design(libs: dict[tuple[str, bool], Library], name: str, fl: bool) -> None:
    """<p>_ctrl_feedforward, <p>_ctrl_law and <p>_ctrl_step (angle addition) under 46+FF against NumPy."""
    lib = libs[(name, fl)]
    X, U, w = _ff(name)
    doc = _design(name)
    tol = 2e-6 if fl else 1e-12
    rng = np.random.default_rng(20261215)
    labels = ["continuous", *doc["discrete"]]
    for v, label in enumerate(labels):
        Ts = None if label == "continuous" else float(label)
        sets = {"average": U, "sampled": U, "midpoint": U} if Ts is None else hold_coefficients(U, w, Ts)
        for law, hold in ((LAW46FF, "average"), (LAW46FF_TK, "sampled"), (LAW46FF_MID, "midpoint")):
            cfg = lib.ctrl_config(v, law)
            KF, KI, _ = lib.gains(cfg)
            Uh = np.array(doc["feedforward"]["hold"]["sample_times"][label][hold]) if Ts is not None else U
            np.testing.assert_allclose(Uh, sets[hold], atol=1e-11 * max(1.0, float(np.max(np.abs(U)))))
            for t in rng.uniform(0.0, 40.0, 25):
                xd, uff = lib.feedforward(cfg, t)
                want_x = inversion.evaluate(X, w, np.array([t]))[:, 0]
                want_u = inversion.evaluate(Uh, w, np.array([t]))[:, 0]
                assert np.max(np.abs(xd - want_x)) <= tol * max(1.0, float(np.max(np.abs(want_x))))
                assert np.max(np.abs(uff - want_u)) <= tol * max(1.0, float(np.max(np.abs(want_u))))
                x = want_x + rng.normal(0.0, 0.05, want_x.size)
                wv = rng.normal(0.0, 0.05, lib.ny)
                u = lib.ctrl_law(cfg, t, x, wv)
                want = want_u - KF @ (x - want_x) - KI @ wv
                assert np.max(np.abs(u - want)) <= 10 * tol * max(1.0, float(np.max(np.abs(want))))
    # The stepped controller (sines and cosines advanced by angle addition) gives ctrl_law's command.
    v = labels.index(max(doc["discrete"], key=float)) if doc["discrete"] else 0
    cfg = lib.ctrl_config(v, LAW46FF)
    st = lib.ctrl_state(cfg)
    Ts = float(labels[v])
    w_int = np.zeros(lib.ny)
    for k in range(600):
        t = k * Ts
        x = inversion.evaluate(X, w, np.array([t]))[:, 0] + 0.01 * np.sin(0.3 * k + np.arange(X.shape[0]))
        step = lib.ctrl_step(cfg, st, t, x)
        ref = lib.ctrl_law(cfg, t, x, w_int)
        assert np.max(np.abs(step.u - ref)) <= 50 * tol * max(1.0, float(np.max(np.abs(ref))))
        w_int = w_int + Ts * lib.ctrl_integrand(cfg, t, x)


def test_config_init_knows_the_feedforward_laws_only_where_designed(libs: dict[tuple[str, bool], Library]) -> None:
    lib = libs[("ball_beam", False)]
    for law in (44, 46, LAW46FF, LAW46FF_TK, LAW46FF_MID):
        lib.ctrl_config(0, law)
    with pytest.raises(ValueError, match="unknown controller variant"):
        lib.ctrl_config(0, 463)
    for name in ("cart_pole", "acrobot", "wheeled_pendulum", "swing"):
        header = (ROOT / "generated" / name / "c" / f"{name}_ctrl.h").read_text()
        assert "LAW46FF" not in header and "ff_omega" not in header


# The closed loops of seed 001 §4.1 on the full constrained plant ------------------------------------------------
@pytest.fixture(scope="module")
def driver(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("ffsim")
    return sim.build_driver("ball_beam", tmp, src=testing.sources("ball_beam").folder), tmp


@pytest.mark.parametrize("variant", ["continuous", "Ts0.02"])
def test_ball_beam_46ff_meets_the_targets(driver: tuple[Path, Path], variant: str) -> None:
    """p_O max and α_F RMS error over the last 10 s ≤ 0.05 mm, normal force positive, continuous and at 20 ms."""
    exe, tmp = driver
    model = load_model(ROOT / "generated" / "ball_beam" / "model.json")
    load_design_for(ROOT / "generated" / "ball_beam" / "design.json", model)
    r = Run(f"ff_{variant}", "46+FF", variant, "full", "paper41")
    status = execute(exe, r, tmp / f"{r.name}.csv", log_every=10)
    assert status["status"] == "ok"
    cols = sim_metrics.load_csv(tmp / f"{r.name}.csv")
    t = cols["t"]
    last = t >= t[-1] - 10.0
    pO = np.hypot(cols["x.p_Ox"], cols["x.p_Oy"])[last]
    err = (cols["x.alpha_F"] - cols["ref.alpha_F"])[last]
    assert float(pO.max()) <= 5e-5 and float(np.sqrt(np.mean(err**2))) <= 5e-5
    assert status["fn_min"] > 0.0
