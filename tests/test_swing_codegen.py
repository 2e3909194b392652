"""The swing's generated C (oscillator kind, servo-actuated plant) against the symbolic model and a Python reference.

Plant: the actuated right-hand side and the computed force f (eq. 4 corrected) against model.json's expressions
at seeded random states, the energy balance dE/dt = f l̇ − c θ̇², the servo's set point (stroke, rate limit) and
its RK4 step. Controller: the Runge–Kutta–Gill step of eq. 18 bit for bit against synth.oscillator.harmonic's, its
order, the laws of eq. 31 (SATURATED exactly when clipped) and the open loop, the uniform API's refusals and
statuses, the gyro bound declared with the model (its derivation, and that no sample of a shipped scenario comes
near it). Driver: every sample of a run with noise, bias, an impulse and a law switch against a Python reference
of the same loop, its command line and its refusal of bad parameters. (Strict gcc/clang double/float builds of
generated/swing/c are in test_every_model; the status contract across kinds, bit-equal recovery included, is in
test_controller_robustness.)
"""

from __future__ import annotations

import ctypes as ct
import json
import math
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy as sp

from underact.codegen import testing
from underact.codegen.artefacts import ModelArtefact, load_model
from underact.codegen.binding import CtrlStatus, Library
from underact.codegen.build import BuildConfig, make
from underact.derive import registry
from underact.sim.metrics import load_csv
from underact.synth.oscillator import harmonic

swing = registry.module("swing")

ROOT = Path(__file__).resolve().parent.parent
MASK64 = (1 << 64) - 1
PUMP, DAMP, OPEN_LOOP = 1, -1, 0


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[ModelArtefact, Library, Path, dict[str, Any]]:
    src = testing.sources("swing")
    m = load_model(src.model_path)
    bdir = tmp_path_factory.mktemp("swing_c")
    make(src.folder, bdir, BuildConfig())
    design = json.loads(src.design_path.read_text(encoding="utf-8"))
    return m, Library(bdir / "libswing.so", m), bdir / "swing_sim", design


def _arr(v: list[float]) -> Any:
    return (ct.c_double * len(v))(*v)


class Reference:
    """model.json's swing, lambdified: θ̈(x), f(x, l̈) from the l row, E(x); the servo, RK4 and set point as the C."""

    def __init__(self, m: ModelArtefact, p: dict[str, float]) -> None:
        self.p = p
        vals = {q.symbol: p[q.name] for q in m.parameters}
        x = [*m.x, *m.xd]
        (f,) = m.u
        a = sp.Symbol("a", real=True)
        qdd = m.matrix("xc_ddot").subs(vals)
        self.theta_ddot = sp.lambdify([x], qdd[0], "math")
        (f_of_a,) = sp.solve(sp.Eq(qdd[1], a), f)
        self.force = sp.lambdify([x, a], f_of_a, "math")
        self.energy = sp.lambdify([x], m.expr("energy_c").subs(vals), "math")

    def servo(self, x: list[float], r: float) -> float:
        p = self.p
        return p["servo_wn"] ** 2 * (r - x[1]) - 2 * p["servo_zeta"] * p["servo_wn"] * x[3]

    def rhs(self, x: list[float], r: float) -> list[float]:
        return [x[2], x[3], float(self.theta_ddot(x)), self.servo(x, r)]

    def step(self, x: list[float], r0: float, r1: float, h: float) -> list[float]:
        rm = 0.5 * (r0 + r1)
        k1 = self.rhs(x, r0)
        k2 = self.rhs([x[i] + 0.5 * h * k1[i] for i in range(4)], rm)
        k3 = self.rhs([x[i] + 0.5 * h * k2[i] for i in range(4)], rm)
        k4 = self.rhs([x[i] + h * k3[i] for i in range(4)], r1)
        return [x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]

    def advance(self, r: float, cmd: float, h: float) -> float:
        p = self.p
        lo, hi, dmax = p["l0"] - p["stroke"], p["l0"] + p["stroke"], p["servo_rate"] * h
        d = min(max(cmd, lo), hi) - r
        return r + min(max(d, -dmax), dmax)


class Rng:
    """splitmix64 and Box–Muller, as the driver's."""

    def __init__(self, seed: int) -> None:
        self.s = seed & MASK64

    def next(self) -> int:
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK64
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)

    def gauss(self) -> float:
        u1 = (float(self.next() >> 11) + 1.0) * (1.0 / 9007199254740992.0)
        u2 = float(self.next() >> 11) * (1.0 / 9007199254740992.0)
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(6.283185307179586 * u2)


def command(c: dict[str, Any], law: int, z: tuple[float, float], t: float) -> float:
    """Eq. 31 clipped to the stroke, or the driver's open loop (law 0, not clipped: the servo clips)."""
    cmd = c["command"]
    if law == OPEN_LOOP:
        return float(cmd["center"] + cmd["open_loop"]["amplitude"] * math.sin(
            6.283185307179586 * cmd["open_loop"]["frequency_hz"] * t))
    u = cmd["center"] - float(law) * cmd["gamma"] * z[0] * z[1]
    return float(min(max(u, cmd["limits"][0]), cmd["limits"][1]))


def clipped(c: dict[str, Any], law: int, z: tuple[float, float]) -> bool:
    """Whether eq. 31's command at z lies outside the stroke (ctrl_step then returns SATURATED)."""
    cmd = c["command"]
    u = cmd["center"] - float(law) * cmd["gamma"] * z[0] * z[1]
    return bool(u < cmd["limits"][0] or u > cmd["limits"][1])


def test_actuated_plant_matches_the_symbolic_model(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    m, lib, _, _ = built
    rng = np.random.default_rng(testing.SEED)
    c = lib._lib
    for _ in range(50):
        P = {q.name: q.numeric * float(rng.uniform(0.5, 1.5)) for q in m.parameters}
        p = lib.params(P)
        ref = Reference(m, P)
        x = [float(rng.uniform(-3, 3)), float(rng.uniform(0.05, 0.15)), float(rng.uniform(-8, 8)),
             float(rng.uniform(-0.3, 0.3))]
        r = float(rng.uniform(0.09, 0.11))
        dx, a, u = _arr([0.0] * 4), _arr([0.0]), _arr([0.0])
        c.swing_actuated_rhs(ct.byref(p), _arr(x), _arr([r]), dx)
        np.testing.assert_allclose(list(dx), ref.rhs(x, r), rtol=1e-13, atol=1e-13)
        c.swing_servo_accel(ct.byref(p), _arr(x), _arr([r]), a)
        c.swing_actuator_inputs(ct.byref(p), _arr(x), a, u)
        assert a[0] == pytest.approx(ref.servo(x, r), rel=1e-13, abs=1e-13)
        assert u[0] == pytest.approx(ref.force(x, a[0]), rel=1e-13, abs=1e-13)
        # eq. 4 corrected: f = m l̈ − m l θ̇² − m g cos θ (the paper prints m θ̇² for m l θ̇²)
        assert u[0] == pytest.approx(P["m"] * a[0] - P["m"] * x[1] * x[2] ** 2 - P["m"] * P["g"] * math.cos(x[0]),
                                     rel=1e-12, abs=1e-12)
        # one RK4 step, set point linear over it
        xs = _arr(x)
        c.swing_actuated_step(ct.byref(p), xs, _arr([r]), _arr([r + 1e-4]), ct.c_double(1e-3))
        np.testing.assert_allclose(list(xs), ref.step(x, r, r + 1e-4, 1e-3), rtol=1e-13, atol=1e-15)


def test_energy_balance(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    """dE/dt along the actuated right-hand side equals f l̇ − c θ̇² (f the actuator's force)."""
    m, lib, _, _ = built
    p = lib.params()
    c = lib._lib
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = [float(rng.uniform(-3, 3)), float(rng.uniform(0.09, 0.11)), float(rng.uniform(-8, 8)),
             float(rng.uniform(-0.3, 0.3))]
        r = float(rng.uniform(0.09, 0.11))
        dx, a, f = _arr([0.0] * 4), _arr([0.0]), _arr([0.0])
        c.swing_actuated_rhs(ct.byref(p), _arr(x), _arr([r]), dx)
        c.swing_servo_accel(ct.byref(p), _arr(x), _arr([r]), a)
        c.swing_actuator_inputs(ct.byref(p), _arr(x), a, f)
        eta = 1e-6
        de = (lib.reduced_energy(p, [x[i] + eta * dx[i] for i in range(4)])
              - lib.reduced_energy(p, [x[i] - eta * dx[i] for i in range(4)])) / (2 * eta)
        power = f[0] * x[3] - p.c_theta * x[2] ** 2
        assert abs(de - power) <= 1e-6 * max(1.0, abs(power)), (de, power)


def test_servo_set_point_stroke_and_rate_limit(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    m, lib, _, _ = built
    p = lib.params()
    P = {q.name: q.numeric for q in m.parameters}
    ref = Reference(m, P)
    out = _arr([0.0])
    for r, cmd, h in ((0.1, 0.2, 1e-3), (0.1, 0.0, 1e-3), (0.1, 0.1001, 1e-3), (0.109, 0.2, 0.02), (0.1, 0.05, 0.1)):
        lib._lib.swing_servo_advance(ct.byref(p), _arr([r]), _arr([cmd]), ct.c_double(h), out)
        assert out[0] == ref.advance(r, cmd, h)
    lib._lib.swing_servo_advance(ct.byref(p), _arr([0.1]), _arr([0.2]), ct.c_double(1e-3), out)
    assert out[0] == pytest.approx(0.1 + 0.35e-3)  # the rate limit
    lib._lib.swing_servo_advance(ct.byref(p), _arr([0.1]), _arr([0.2]), ct.c_double(1.0), out)
    assert out[0] == pytest.approx(0.11)  # the stroke


def _cfg(lib: Library, law: int) -> Any:
    return lib.ctrl_config(0, law)


def test_controller_gill_step_and_laws(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    """ctrl_step = one RK-Gill step of eq. 18 (bit for bit the Python one) and eq. 31's clipped command, SATURATED
    exactly when it was clipped (the swing's pumping clips routinely: a status, not an error)."""
    _, lib, _, design = built
    c = design["controller"]
    o = c["observer"]
    osc = harmonic.Oscillator(K=o["K"], eps=o["eps"], Omega=o["Omega"])
    rng = np.random.default_rng(3)
    seen = set()
    for law in (PUMP, DAMP):
        cfg = _cfg(lib, law)
        st = lib.ctrl_state(cfg)
        z = (o["x0"], o["x_dot0"])
        for k in range(50):
            x = rng.uniform(-2, 2, 4)
            x[2] += 6.0 * math.sin(o["Omega"] * 0.02 * k)  # θ̇ near the observer's frequency: large enough to clip
            t = 0.02 * k
            u, status = lib.ctrl_step(cfg, st, t, x)
            z = harmonic.gill_step(osc, z, float(x[2]), c["sample_times"][0])
            assert u[0] == command(c, law, z, t)
            assert status == (CtrlStatus.SATURATED if clipped(c, law, z) else CtrlStatus.OK), (law, k, z)
            seen.add(status)
    assert seen == {CtrlStatus.OK, CtrlStatus.SATURATED}
    with pytest.raises(ValueError, match="unknown controller"):
        lib.ctrl_config(1, PUMP)
    for bad_law in (7, OPEN_LOOP):  # the open loop is the driver's, not a controller law
        with pytest.raises(ValueError, match="unknown controller"):
            lib.ctrl_config(0, bad_law)


def test_controller_refuses_bad_input_without_changing_state(
        built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    """A bad gyro sample (NaN, infinite, beyond the declared bound) or a NaN elsewhere in x is rejected: the state
    as it was, u the held command (the stroke's centre before the first sample); the status values are those of
    every kind's header."""
    _, lib, _, design = built
    header = (testing.sources("swing").folder / "swing_ctrl.h").read_text(encoding="utf-8")
    for name, value in (("OK", 0), ("REJECTED_MEASUREMENT", 1), ("REJECTED_TIME", 2), ("SATURATED", 3),
                        ("NO_PERIOD", -1)):
        assert f"SWING_CTRL_{name} = {value}" in header and CtrlStatus[name] == value
    bound = design["controller"]["options"]["measurement_bound"]
    cfg = _cfg(lib, PUMP)
    st = lib.ctrl_state(cfg)
    before = bytes(st)
    for bad in ([0.0, 0.1, math.nan, 0.0], [0.0, 0.1, math.inf, 0.0], [0.0, 0.1, -1.001 * bound, 0.0],
                [math.nan, 0.1, 0.0, 0.0], [0.0, 0.1, 0.0, -math.inf]):
        u = _arr([0.5])
        assert lib._lib.swing_ctrl_step(ct.byref(cfg), ct.byref(st), ct.c_double(0.0), _arr(bad), u) == 1, bad
        assert bytes(st) == before and u[0] == design["controller"]["command"]["center"], bad
    u = _arr([0.5])
    assert lib._lib.swing_ctrl_step(ct.byref(cfg), ct.byref(st), ct.c_double(math.nan), _arr([0.0] * 4), u) == 2
    assert bytes(st) == before and u[0] == design["controller"]["command"]["center"]
    cfg2 = _cfg(lib, PUMP)
    snapshot = bytes(cfg2)
    assert lib._lib.swing_ctrl_config_init(ct.byref(cfg2), 0, 5) == -1 and bytes(cfg2) == snapshot


def test_gyro_bound_is_the_models_and_no_shipped_sample_comes_near_it(
        built: tuple[ModelArtefact, Library, Path, dict[str, Any]], tmp_path: Path) -> None:
    """measurement_bound = 4 × 2√(g/(l0 − stroke)) from the model's own numbers; every shipped scenario runs with
    no rejected sample, and its largest measured |θ̇| (the gyro-noise run's noise and bias included) is below the
    value the model's justification states, which is below the bound."""
    m, _, exe, design = built
    P = {q.name: q.numeric for q in m.parameters}
    bound = design["controller"]["options"]["measurement_bound"]
    assert bound == pytest.approx(swing.GYRO_BOUND_FACTOR * 2.0 * math.sqrt(P["g"] / (P["l0"] - P["stroke"])),
                                  rel=1e-12)
    assert "measurement_bound: " in design["controller"]["source"] and f"{bound:.1f} rad/s" in design["controller"][
        "source"]
    names = json.loads(subprocess.run([str(exe), "list"], capture_output=True, text=True, check=True).stdout)
    largest = 0.0
    for sc in names["scenarios"]:
        csv = tmp_path / f"{sc}.csv"
        res = subprocess.run([str(exe), sc, str(csv)], capture_output=True, text=True, check=True)
        status = json.loads(res.stdout)
        assert status["status"] == "ok" and status["rejected"] == 0, status
        largest = max(largest, float(np.abs(load_csv(csv)["meas.theta_dot"]).max()))
    assert largest <= swing.LARGEST_SIMULATED_THETA_DOT < bound / 2.5, (largest, bound)


def test_rk_gill_is_fourth_order_in_c(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    """ε = 0, K = 0: x'' + Ω² x = 0 from (1, 0); halving h divides the error at t = 2 s by ≈ 16."""
    _, lib, _, _ = built
    cfg = _cfg(lib, PUMP)
    c = lib._lib
    # the config's fields in order: Ts, K, eps, Omega, ... (oscillator_ctrl.h.in)
    fields = (ct.c_double * 4).from_buffer(cfg)
    fields[1], fields[2] = 0.0, 0.0
    omega = fields[3]
    errs = []
    for n in (200, 400, 800):
        z = _arr([1.0, 0.0])
        for _ in range(n):
            c.swing_ctrl_gill(ct.byref(cfg), z, ct.c_double(0.0), ct.c_double(2.0 / n))
        errs.append(math.hypot(z[0] - math.cos(omega * 2.0), z[1] + omega * math.sin(omega * 2.0)))
    assert 15.0 < errs[0] / errs[1] < 17.0 and 15.5 < errs[1] / errs[2] < 16.5, errs


def reference_run(m: ModelArtefact, design: dict[str, Any], *, duration: float, theta0: float, noise: float,
                  bias: float, seed: int, impulse: tuple[float, float], switches: dict[float, int]) -> np.ndarray:
    """The driver's loop in Python: rows (t, x, u, r, f, meas θ̇, obs x, ẋ, law, E)."""
    P = {q.name: q.numeric for q in m.parameters}
    ref = Reference(m, P)
    c = design["controller"]
    o = c["observer"]
    osc = harmonic.Oscillator(K=o["K"], eps=o["eps"], Omega=o["Omega"])
    h = c["sample_times"][0]
    sub = 20
    hp = h / sub
    x = [theta0, P["l0"], 0.0, 0.0]
    r = x[1]
    z = (o["x0"], o["x_dot0"])
    law, feedback = PUMP, PUMP
    rng = Rng(seed)
    rows = []
    for k in range(int(duration / h + 0.5)):
        t = k * h
        for ts, lw in switches.items():
            if k == int(ts / h + 0.5):
                law = lw
                feedback = lw if lw != OPEN_LOOP else feedback
        if k == int(impulse[0] / h + 0.5):
            x[2] += impulse[1]
        y = x[2] + bias
        if noise > 0.0:
            y += noise * rng.gauss()
        z = harmonic.gill_step(osc, z, y, h)
        u = command(c, law, z, t) if law == OPEN_LOOP else command(c, feedback, z, t)
        rows.append([t, *x, u, r, ref.force(x, ref.servo(x, r)), y, z[0], z[1], law, ref.energy(x)])
        for _ in range(sub):
            r1 = ref.advance(r, u, hp)
            x = ref.step(x, r, r1, hp)
            r = r1
    return np.array(rows, dtype=float)


def test_driver_matches_the_python_reference(built: tuple[ModelArtefact, Library, Path, dict[str, Any]],
                                             tmp_path: Path) -> None:
    """Every sample of 3 s with noise, bias, an impulse, a switch to damping and one to the driver's open loop:
    within 1e-11 of the reference."""
    m, _, exe, design = built
    csv = tmp_path / "run.csv"
    res = subprocess.run([str(exe), "b_pump", str(csv), "duration=3.0", "x0.theta=0.3", "opt.x0=0.05",
                          "noise.theta_dot=0.05", "bias.theta_dot=0.01", "seed=12345", "impulse=1.0:theta_dot:0.7",
                          "switch=2.0:DAMP", "switch=2.6:OPEN_LOOP"], capture_output=True, text=True, check=True)
    status = json.loads(res.stdout)
    assert status == {"status": "ok", "scenario": "b_pump", "t_end": 3.0, "steps": 3000, "samples": 150,
                      "rejected": 0, "message": ""}
    cols = load_csv(csv)
    names = ["t", "x.theta", "x.l", "x.theta_dot", "x.l_dot", "u.l", "servo.l", "input.f", "meas.theta_dot",
             "obs.x", "obs.x_dot", "law", "energy"]
    got = np.column_stack([cols[n] for n in names])
    design = json.loads(json.dumps(design))
    design["controller"]["observer"]["x0"] = 0.05
    want = reference_run(m, design, duration=3.0, theta0=0.3, noise=0.05, bias=0.01, seed=12345,
                         impulse=(1.0, 0.7), switches={2.0: DAMP, 2.6: OPEN_LOOP})
    assert got.shape == want.shape
    rel = np.abs(got - want).max(axis=0) / np.maximum(np.abs(want).max(axis=0), 1e-300)
    assert rel.max() <= 1e-11, dict(zip(names, rel, strict=True))
    assert set(cols["law"][:50]) == {PUMP} and set(cols["law"][110:120]) == {DAMP}
    assert set(cols["law"][-10:]) == {OPEN_LOOP}


def test_driver_command_line(built: tuple[ModelArtefact, Library, Path, dict[str, Any]]) -> None:
    _, _, exe, _ = built

    def run(*args: str) -> tuple[int, dict[str, Any]]:
        r = subprocess.run([str(exe), *args], capture_output=True, text=True, check=False)
        return r.returncode, json.loads(r.stdout)

    rc, doc = run("list")
    assert rc == 0 and doc["scenarios"][:3] == ["b_pump", "a_open", "d_damp"]
    for bad in (["nope"], ["b_pump", "-", "law=SIDEWAYS"], ["b_pump", "-", "x0.psi=1"], ["b_pump", "-", "step=0.003"],
                ["b_pump", "-", "variant=3"], ["b_pump", "-", "impulse=1:theta_dot"]):
        rc, doc = run(*bad)
        assert rc == 2 and doc["status"] == "bad_arguments", bad
    rc, doc = run("b_pump", "-", "duration=1", "param.servo_wn=1e300")
    assert rc == 3 and doc["status"] == "diverged" and doc["samples"] < 50
    # swing_params_check: a parameter that is not finite or lacks its sign, named (exit 2, before any step)
    for bad, field in (("param.m=-0.2", "m"), ("param.m=0", "m")):
        r = subprocess.run([str(exe), "b_pump", "-", bad], capture_output=True, text=True, check=False)
        doc = json.loads(r.stdout)
        assert r.returncode == 2 and doc["status"] == "bad_parameters" and doc["steps"] == 0, bad
        assert f"parameter {field} (field" in doc["message"] and f"parameter {field} (field" in r.stderr, bad
    # a non-finite number is refused where it is read, before it reaches the parameters
    for bad in ("param.g=nan", "param.l0=inf"):
        r = subprocess.run([str(exe), "b_pump", "-", bad], capture_output=True, text=True, check=False)
        doc = json.loads(r.stdout)
        assert r.returncode == 2 and doc["status"] == "bad_arguments" and doc["steps"] == 0, bad
        assert bad in doc["message"] and bad in r.stderr, bad
    # a gyro sample the controller rejects (noise far beyond the bound) is counted, the run goes on
    rc, doc = run("b_pump", "-", "duration=1", "noise.theta_dot=1e3")
    assert rc == 0 and doc["status"] == "ok" and 0 < doc["rejected"] < doc["samples"] == 50


def test_sources_have_no_heap_or_mutable_globals() -> None:
    for f in (ROOT / "generated" / "swing" / "c").glob("*.[ch]"):
        text = f.read_text(encoding="utf-8")
        assert "malloc" not in text and "Do not edit by hand" in text, f
        statics = [ln for ln in text.splitlines() if ln.startswith("static ") and "const " not in ln and "(" not in ln]
        assert not statics, (f, statics)
