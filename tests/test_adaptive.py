"""The adaptive Dormand–Prince 5(4) and 8(5,3) closed loops of ``<p>_batch.c`` against SciPy references.

Every test runs both adaptive integrators (DOPRI5 and DOP853):

- continuous law, reduced and full plant: the final state within the tolerance of a DOP853 solve_ivp reference
  (rtol 1e-12) on model.json's explicit reduced ODE, at rtol 1e-6, 1e-8, 1e-10, with far fewer steps than RK4;
  DOP853 with fewer evaluations than DOPRI5 at 1e-8 and 1e-10;
- a sampled controller: the same as SciPy integrating exactly from sample to sample with the held input and the
  generated controller's step (the adaptive steps stop at every sample instant);
- a contact loss is located inside its step (dense output + regula falsi) where a SciPy event finds it, and the
  fixed-step run reports the first step after it; divergence and a step limit end a run with their status;
- the dense output (DOPRI5's order 4, DOP853's order 7) matches fine RK4 rows, and asking for it (rows, check
  points inside steps) does not change the run's final state;
- the float build of the same C runs the adaptive loop too (driver, dopri5 and dop853).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from underact.codegen.binding import Library
from underact.codegen.build import BuildConfig, make
from underact.codegen.reference import SymbolicModel, closed_loop_reference
from underact.sim.batch import BatchSimulator, Integrator, RunStatus

ROOT = Path(__file__).resolve().parent.parent

DIST = (0.0, -10.0, 0.0)  # a downward push on the beam that breaks the contact in the first 20 ms
ADAPTIVE = ["dopri5", "dop853"]


@pytest.fixture(scope="module")
def env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("adaptive")
    sim = BatchSimulator.load("ball_beam", build=tmp / "lib")
    sc = next((s for s in sim.spec.scenarios if s.default), sim.spec.scenarios[0])
    return {"sim": sim, "lib": Library(sim.path, sim.model), "sc": sc, "tmp": tmp}


@pytest.fixture(scope="module")
def reference(env: dict[str, Any]) -> np.ndarray:
    sim, sc = env["sim"], env["sc"]
    sol = closed_loop_reference(SymbolicModel(sim.model, sim.spec), sim.design, 46, np.array(sc.x0), sc.duration)
    assert sol.success, sol.message
    return np.asarray(sol.y[:, -1])


def test_dop853_tableau_is_hairers() -> None:
    """codegen/dop853.py holds SciPy's dop853 coefficients exactly, and they are a consistent tableau."""
    from scipy.integrate._ivp import dop853_coefficients as ref

    from underact.codegen import dop853

    assert np.array_equal(np.array(dop853.C), ref.C)
    for s, row in enumerate(dop853.A):
        assert np.array_equal(np.array(row, dtype=float), ref.A[s, :s]), s
        if s:
            assert abs(sum(row) - dop853.C[s]) < 1e-14, s  # row sums are the stage times
    assert np.array_equal(np.array(dop853.E5), ref.E5) and np.array_equal(np.array(dop853.E3), ref.E3)
    assert np.array_equal(np.array(dop853.D), ref.D)
    assert abs(sum(dop853.A[12]) - 1.0) < 1e-14 and abs(sum(dop853.E5)) < 1e-14 and abs(sum(dop853.E3)) < 1e-14


@pytest.mark.parametrize("integrator", ADAPTIVE)
@pytest.mark.parametrize("plant", ["reduced", "full"])
@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_continuous_loop_within_tolerance_of_dop853(integrator: str, plant: str, rtol: float, env: dict[str, Any],
                                                    reference: np.ndarray) -> None:
    sim = env["sim"]
    res = sim.run(sim.defaults(1, law="46", plant=plant, integrator=integrator, rtol=rtol, atol=rtol * 1e-3))
    assert res.status[0] == RunStatus.OK
    final = np.concatenate([res.x_final[0], res.w_final[0]])
    err = np.abs(final - reference).max()
    assert err < rtol, f"{integrator} {plant} rtol {rtol:g}: final state {err:.3g} from DOP853"
    if rtol == 1e-8:  # more accurate than RK4 at 1 ms (1.3e-10 from the reference) for fewer evaluations
        rk4 = sim.run(sim.defaults(1, law="46", plant=plant))
        assert res.rhs_evals[0] < rk4.rhs_evals[0]


@pytest.mark.parametrize("plant", ["reduced", "full"])
@pytest.mark.parametrize("rtol", [1e-8, 1e-10])
def test_dop853_needs_fewer_evaluations_at_tight_tolerances(plant: str, rtol: float, env: dict[str, Any],
                                                            reference: np.ndarray) -> None:
    """The point of the eighth-order pair: at the same tolerance it is more accurate and cheaper (the integration
    alone, checked at the end)."""
    sim = env["sim"]
    out = {}
    for integrator in ADAPTIVE:
        runs = sim.defaults(1, law="46", plant=plant, integrator=integrator, rtol=rtol, atol=rtol * 1e-3)
        res = sim.run(runs.replace(monitor_dt=-1.0))
        assert res.status[0] == RunStatus.UNMONITORED
        err = np.abs(np.concatenate([res.x_final[0], res.w_final[0]]) - reference).max()
        out[integrator] = (int(res.rhs_evals[0]), float(err))
    assert out["dop853"][0] < out["dopri5"][0], out
    assert out["dop853"][1] <= out["dopri5"][1], out


def _sampled_reference(env: dict[str, Any], variant: int, duration: float) -> np.ndarray:
    """SciPy DOP853 from sample to sample on the generated reduced plant, u from the generated controller step."""
    lib, sc = env["lib"], env["sc"]
    p = lib.params()
    cfg = lib.ctrl_config(variant, 46)
    st = lib.ctrl_state(cfg)
    Ts = float(cfg.Ts)
    x = np.array(sc.x0, dtype=float)
    n = int(np.ceil(duration / Ts - 1e-9))
    for k in range(n):
        t0, t1 = k * Ts, min((k + 1) * Ts, duration)
        u = lib.ctrl_step(cfg, st, t0, x).u
        sol = solve_ivp(lambda _t, y, u=u: lib.reduced_rhs(p, y, u), (t0, t1), x, method="DOP853", rtol=1e-12,
                        atol=1e-14)
        x = sol.y[:, -1]
    return x


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_sampled_loop_stops_at_every_sample(integrator: str, env: dict[str, Any]) -> None:
    sim = env["sim"]
    variant = sim.variants.index("Ts0.02")
    duration = 4.0
    ref = _sampled_reference(env, variant, duration)
    runs = sim.defaults(1, law="46", variant="Ts0.02", plant="reduced", integrator=integrator, rtol=1e-10,
                        atol=1e-13).replace(duration=duration, window=duration)
    res = sim.run(runs)
    assert res.status[0] == RunStatus.OK
    err = np.abs(res.x_final[0] - ref).max()
    assert err < 1e-9, f"sampled loop {err:.3g} from the sample-to-sample DOP853 reference"
    assert res.steps[0] >= duration / 0.02, "fewer steps than samples: a step crossed a sample instant"


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_a_long_step_does_not_cross_a_sample(integrator: str, env: dict[str, Any]) -> None:
    """Loose tolerances and a huge first step: the held input still changes exactly at k Ts (same result as the
    tight run to within the loose tolerance)."""
    sim = env["sim"]
    base = sim.defaults(1, law="46", variant="Ts0.02", plant="reduced", integrator=integrator).replace(duration=2.0)
    loose = sim.run(base.replace(rtol=1e-5, atol=1e-8, h=1.0))
    tight = sim.run(base.replace(rtol=1e-11, atol=1e-14))
    assert np.abs(loose.x_final[0] - tight.x_final[0]).max() < 1e-5


def _contact_event_time(env: dict[str, Any]) -> float:
    """A SciPy DOP853 event: when the normal force of the reduced continuous loop under DIST reaches 0."""
    lib, sc, sim = env["lib"], env["sc"], env["sim"]
    p = lib.params()
    cfg = lib.ctrl_config(0, 46)
    nx, normal = sim.nx, sim.spec.normal_index
    d = np.array(DIST)

    def u_of(t: float, y: np.ndarray) -> np.ndarray:
        return lib.ctrl_law(cfg, t, y[:nx], y[nx:]) + d

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate([lib.reduced_rhs(p, y[:nx], u_of(t, y)), lib.ctrl_integrand(cfg, t, y[:nx])])

    def fn(t: float, y: np.ndarray) -> float:
        return float(lib.reduced_contact_force(p, y[:nx], u_of(t, y))[normal])

    fn.terminal = True  # type: ignore[attr-defined]
    y0 = np.concatenate([np.array(sc.x0), np.zeros(sim.ny)])
    sol = solve_ivp(rhs, (0.0, 0.2), y0, method="DOP853", rtol=1e-12, atol=1e-14, events=fn)
    assert sol.status == 1 and sol.t_events[0].size == 1
    return float(sol.t_events[0][0])


@pytest.mark.parametrize("integrator", ADAPTIVE)
@pytest.mark.parametrize("rtol", [1e-4, 1e-10])
def test_contact_loss_is_located_inside_the_step(integrator: str, rtol: float, env: dict[str, Any]) -> None:
    sim = env["sim"]
    t_ev = env.setdefault("t_event", _contact_event_time(env))
    runs = sim.defaults(1, law="46", plant="reduced", integrator=integrator, rtol=rtol, atol=rtol * 1e-3)
    res = sim.run(runs.replace(dist=[DIST], monitor_dt=0.0))
    assert res.status[0] == RunStatus.CONTACT_LOST
    assert abs(res.t_end[0] - t_ev) < (1e-9 if rtol < 1e-6 else 1e-5), f"{res.t_end[0]!r} vs event {t_ev!r}"
    rk4 = sim.run(sim.defaults(1, law="46", plant="reduced").replace(dist=[DIST]))
    assert rk4.status[0] == RunStatus.CONTACT_LOST
    assert 0.0 <= rk4.t_end[0] - t_ev < runs.h[0], "RK4 reports the first step with a force <= 0"


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_full_plant_contact_loss_agrees(integrator: str, env: dict[str, Any]) -> None:
    sim = env["sim"]
    t_ev = env.setdefault("t_event", _contact_event_time(env))
    runs = sim.defaults(1, law="46", plant="full", integrator=integrator, rtol=1e-10, atol=1e-13)
    res = sim.run(runs.replace(dist=[DIST]))
    assert res.status[0] == RunStatus.CONTACT_LOST
    assert abs(res.t_end[0] - t_ev) < 1e-6  # the full plant's Baumgarte terms move it by less than that


@pytest.mark.parametrize("integrator", ["rk4", *ADAPTIVE])
def test_divergence_ends_the_run(integrator: str, env: dict[str, Any]) -> None:
    sim = env["sim"]
    g = sim.default_gains(0, "46")
    runs = sim.defaults(1, law="46", plant="reduced", integrator=integrator).replace(gains=[-g])
    res = sim.run(runs)
    assert res.status[0] in (RunStatus.DIVERGED, RunStatus.CONTACT_LOST)
    assert res.t_end[0] < runs.duration[0]
    if res.status[0] == RunStatus.DIVERGED:
        assert np.abs(res.x_final[0] - runs.x0[0]).max() >= 10.0 or not np.all(np.isfinite(res.x_final[0]))


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_step_limit_ends_the_run(integrator: str, env: dict[str, Any]) -> None:
    sim = env["sim"]
    res = sim.run(sim.defaults(1, law="46", integrator=integrator).replace(max_steps=50))
    assert res.status[0] == RunStatus.STEP_FAILED
    assert res.steps[0] + res.rejected_steps[0] == 50 and 0 < res.t_end[0] < 20.0


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_dense_trajectory_rows(integrator: str, env: dict[str, Any]) -> None:
    """Rows every traj_dt by dense output, within the tolerance of RK4 rows (h = 0.1 ms) at the same times; the
    rows and check points inside the steps (DOP853: three more stages per step) leave the run as it was."""
    sim = env["sim"]
    base = sim.defaults(1, law="46", plant="reduced").replace(duration=2.0, traj_dt=0.1)
    adaptive = base.replace(integrator=int(Integrator[integrator.upper()]), rtol=1e-10, atol=1e-13)
    a = sim.run(adaptive, traj_rows=100)
    b = sim.run(base.replace(h=1e-4, monitor_dt=1e-4), traj_rows=100)
    assert a.traj is not None and b.traj is not None and a.traj_rows is not None
    assert int(a.traj_rows[0]) == 21
    ta, tb = a.traj[0, :21], b.traj[0, :21]
    assert np.allclose(ta[:, 0], np.arange(21) * 0.1, rtol=0, atol=1e-12)
    # DOP853's steps are ~4x longer at the same rtol; its order-7 interpolant is then 1.7e-9 off in the fastest
    # velocity (SciPy's DOP853 dense output at rtol 1e-10 on the same loop: 2.7e-9), DOPRI5's 6e-11.
    assert np.abs(ta[:, 1:] - tb[:, 1:]).max() < (1e-9 if integrator == "dopri5" else 5e-9)
    bare = sim.run(adaptive.replace(traj_dt=0.0, monitor_dt=0.0))
    assert np.array_equal(bare.x_final, a.x_final) and np.array_equal(bare.w_final, a.w_final)
    assert bare.steps[0] == a.steps[0] and bare.rhs_evals[0] < a.rhs_evals[0]


@pytest.mark.parametrize("integrator", ADAPTIVE)
def test_float_build_runs_the_adaptive_loop(integrator: str, env: dict[str, Any]) -> None:
    import json
    import subprocess

    src = ROOT / "generated" / "ball_beam" / "c"
    out: dict[bool, Any] = {}
    for fl in (False, True):
        bdir = env["tmp"] / ("f32" if fl else "f64")
        if not (bdir / "ball_beam_sim").is_file():
            make(src, bdir, BuildConfig(float_build=fl), str(bdir / "ball_beam_sim"))
        res = subprocess.run([str(bdir / "ball_beam_sim"), "full", "46", "continuous", str(bdir / "r.csv"), "1000000",
                              "0", "0", "1", env["sc"].name, f"{integrator}:1e-5:1e-7"], capture_output=True, text=True,
                             check=True)
        out[fl] = json.loads(res.stdout.strip().splitlines()[-1])
        rows = np.loadtxt(bdir / "r.csv", delimiter=",", skiprows=1)
        out[fl]["final"] = rows[-1]
    assert out[True]["status"] == out[False]["status"] == "ok"
    assert out[True]["integrator"] == out[False]["integrator"] == integrator
    # The float build refuses a tolerance its real type cannot resolve (below 10 FLT_EPSILON), in one line.
    bad = subprocess.run([str(env["tmp"] / "f32" / "ball_beam_sim"), "full", "46", "continuous", "-", "1000000", "0",
                          "0", "1", env["sc"].name, f"{integrator}:1e-7:1e-10"], capture_output=True, text=True,
                         check=False)
    assert bad.returncode == 2 and "is below 10 eps of the plant's real type" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    assert json.loads(bad.stdout)["status"] == "bad_arguments"  # the JSON status object on a refusal too
    assert np.abs(out[True]["final"][1:] - out[False]["final"][1:]).max() < 1e-3
