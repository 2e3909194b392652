"""Batched closed loops (``<p>_sim_batch``, :mod:`sim.batch`) against the simulation driver and against themselves.

- every state-feedback model, every law and design, full and reduced plant: a batch RK4 run ends in the driver's
  final state bit for bit, with the driver's extremes (normal force, friction ratio, residuals, inputs);
- the driver's adaptive modes (INTEGRATOR dopri5, dop853) and a DOPRI5 / DOP853 batch run are the same
  computation, bit for bit;
- N runs in one call equal N single calls bit for bit (parameters, noise seeds, gains, sample times, integrators
  mixed);
- the online metrics (RMS and max of the errors over the window) equal the same sums over the recorded
  trajectory; the flat gains round-trip; bad rows are refused in one line by Python and by C.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from underact.codegen.binding import Library
from underact.derive import registry
from underact.sim import metrics as sim_metrics
from underact.sim import run as sim_run
from underact.sim.batch import BatchInputError, BatchSimulator, Integrator, RunStatus
from underact.sim.kinds.state_feedback import Run, execute

ROOT = Path(__file__).resolve().parent.parent

MODELS = [m for m in registry.available() if (ROOT / "generated" / m / "c" / f"{m}_batch.h").is_file()]


class _Built(dict[str, tuple[BatchSimulator, Path]]):
    def __init__(self, factory: pytest.TempPathFactory) -> None:
        super().__init__()
        self.factory = factory

    def __missing__(self, model: str) -> tuple[BatchSimulator, Path]:
        tmp = self.factory.mktemp(f"batch_{model}")
        sim = BatchSimulator.load(model, build=tmp / "lib")
        exe = sim_run.build_driver(model, tmp)
        self[model] = (sim, exe)
        return self[model]


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> _Built:
    return _Built(tmp_path_factory)


def _driver(exe: Path, csv: Path, sim: BatchSimulator, law: str, variant: str, plant: str,
            **kw: Any) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    sc = next((s for s in sim.spec.scenarios if s.default), sim.spec.scenarios[0])
    status = execute(exe, Run("r", law, variant, plant, sc.name), csv, log_every=10**9, **kw)
    return status, sim_metrics.load_csv(csv)


def _final_x(cols: dict[str, np.ndarray], sim: BatchSimulator) -> np.ndarray:
    return np.array([cols[f"x.{n}"][-1] for n in sim.state_names])


def test_every_state_feedback_model_has_a_batch() -> None:
    assert {"ball_beam", "acrobot"} <= set(MODELS)


@pytest.mark.parametrize("model", MODELS)
def test_batch_rk4_equals_the_driver_bit_for_bit(model: str, built: _Built, tmp_path: Path) -> None:
    sim, exe = built[model]
    plants = ["full", "reduced"] if sim.constrained else ["reduced"]
    cases = [(law, v, pl) for law in sim.laws for v in sim.variants for pl in plants]
    runs = sim.defaults(len(cases))
    runs = runs.replace(law=[sim.laws[c[0]] for c in cases], variant=[sim.variants.index(c[1]) for c in cases],
                        plant=[1 if c[2] == "full" else 0 for c in cases])
    res = sim.run(runs)
    for i, (law, variant, plant) in enumerate(cases):
        status, cols = _driver(exe, tmp_path / f"{i}.csv", sim, law, variant, plant)
        what = f"{model} law {law} {variant} {plant}"
        assert RunStatus(int(res.status[i])).name.lower() == status["status"], what
        assert res.t_end[i] == status["t_end"], what
        assert np.array_equal(res.x_final[i], _final_x(cols, sim)), what
        assert res.steps[i] == status["steps"], what
        peak = np.maximum(np.abs(status["u_min"]), np.abs(status["u_max"]))
        assert np.array_equal(res.u_peak[i], peak), what
        if sim.contact:
            assert res.fn_min[i] == status["fn_min"] and res.mu_max[i] == status["mu_required"], what


def test_sample_time_and_disturbance_as_the_driver(built: _Built, tmp_path: Path) -> None:
    """The continuous gains sampled at 10 ms under a constant disturbance: the driver's SAMPLE_TIME and
    DISTURBANCE arguments and the batch's Ts and dist give the same run."""
    sim, exe = built["ball_beam"]
    d = (0.05, -0.1, 0.01)
    res = sim.run(sim.defaults(1, law="46", variant="continuous").replace(Ts=0.01, dist=[d]))
    status, cols = _driver(exe, tmp_path / "s.csv", sim, "46", "continuous", "full", sample_time=0.01,
                           disturbance=d)
    assert status["status"] == "ok" and res.status[0] == RunStatus.OK
    assert np.array_equal(res.x_final[0], _final_x(cols, sim))


@pytest.mark.parametrize("integrator", ["dopri5", "dop853"])
@pytest.mark.parametrize(("variant", "plant"), [("continuous", "full"), ("Ts0.02", "full"), ("continuous", "reduced")])
def test_driver_adaptive_mode_is_the_batch_run(integrator: str, variant: str, plant: str, built: _Built,
                                               tmp_path: Path) -> None:
    sim, exe = built["ball_beam"]
    status, cols = _driver(exe, tmp_path / "a.csv", sim, "46", variant, plant, integrator=f"{integrator}:1e-9:1e-12")
    runs = sim.defaults(1, law="46", variant=variant, plant=plant, integrator=integrator, rtol=1e-9, atol=1e-12)
    res = sim.run(runs)
    assert status["status"] == "ok" and status["integrator"] == integrator
    assert np.array_equal(res.x_final[0], _final_x(cols, sim))
    assert (res.steps[0], res.rejected_steps[0], res.rhs_evals[0]) == \
        (status["steps"], status["rejected_steps"], status["rhs_evals"])
    assert res.fn_min[0] == status["fn_min"]


def test_driver_refuses_a_bad_integrator(built: _Built, tmp_path: Path) -> None:
    sim, exe = built["ball_beam"]
    for bad in ("dopri5:0", "dopri5:-1e-9", "euler", "dopri5:1e-9:x", "dop853:0", "dop853:1e-9:-1", "dop853:",
                "dop8533", "dop85"):
        with pytest.raises(RuntimeError, match=r"INTEGRATOR must be rk4, dopri5\[:RTOL\[:ATOL\]\] or dop853"):
            _driver(exe, tmp_path / "b.csv", sim, "46", "continuous", "full", integrator=bad)


def _mixed(sim: BatchSimulator, n: int) -> Any:
    rng = np.random.default_rng(7)
    runs = sim.defaults(n, law="46" if sim.servo else None)
    runs = runs.replace(duration=2.0, window=1.0)
    scale = rng.uniform(0.8, 1.2, (n, runs.params.shape[1]))
    integ = np.array([int(Integrator.RK4), int(Integrator.DOPRI5), int(Integrator.DOP853)])[np.arange(n) % 3]
    variant = np.arange(n) % len(sim.variants)
    own_ts = np.array(sim.variant_Ts)[variant]
    noise = np.where((own_ts > 0)[:, None], 1e-4, 0.0) * np.ones((n, sim.nx))
    gains = np.array([sim.default_gains(int(v), runs.law[0]) for v in variant]) * rng.uniform(0.9, 1.1, (n, 1))
    return runs.replace(params=runs.params * scale, integrator=integ, variant=variant, noise_std=noise,
                        seed=np.arange(n, dtype=np.uint64) * 1000 + 3, gains=gains, rtol=1e-8, atol=1e-11)


@pytest.mark.parametrize("model", ["ball_beam", "acrobot"])
def test_n_runs_in_one_call_equal_n_single_calls(model: str, built: _Built) -> None:
    sim, _ = built[model]
    runs = _mixed(sim, 6)
    together = sim.run(runs, traj_rows=50)
    assert (together.status != RunStatus.REJECTED).all()
    for i in range(runs.n):
        alone = sim.run(runs.take(slice(i, i + 1)), traj_rows=50)
        for f in ("status", "t_end", "x_final", "err_rms", "err_max", "fn_min", "u_peak", "steps", "rhs_evals"):
            a, b = getattr(together, f)[i], getattr(alone, f)[0]
            assert np.array_equal(a, b, equal_nan=True), f"{model} run {i}: {f} {a} != {b}"
        assert together.traj is not None and alone.traj is not None
        assert np.array_equal(together.traj[i], alone.traj[0])


def test_noise_is_seeded_and_applied(built: _Built) -> None:
    sim, _ = built["ball_beam"]
    runs = sim.defaults(3, law="46", variant="Ts0.02").replace(duration=2.0, noise_std=1e-3,
                                                               seed=np.array([5, 5, 6], dtype=np.uint64))
    res = sim.run(runs)
    assert np.array_equal(res.x_final[0], res.x_final[1])
    assert not np.array_equal(res.x_final[0], res.x_final[2])
    clean = sim.run(runs.replace(noise_std=0.0))
    assert 0 < np.abs(res.x_final[0] - clean.x_final[0]).max() < 0.1
    # In the linear regime the spread over seeds is proportional to the noise's std (the generator's scale).
    many = sim.defaults(64, law="46", variant="Ts0.02").replace(duration=2.0)
    spread = [np.std(sim.run(many.replace(noise_std=sd)).x_final, axis=0) for sd in (1e-6, 2e-6)]
    assert np.allclose(spread[1] / spread[0], 2.0, rtol=0.02)


def test_metrics_equal_the_trajectory_sums(built: _Built) -> None:
    """err_rms (trapezoidal) and err_max over the window from the C accumulation and from the recorded rows."""
    sim, _ = built["ball_beam"]
    lib = Library(sim.path, sim.model)
    runs = sim.defaults(1, law="46").replace(duration=3.0, window=1.5, traj_dt=0.001)
    res = sim.run(runs, traj_rows=4000)
    assert res.traj is not None and res.traj_rows is not None
    rows = res.traj[0, : int(res.traj_rows[0])]
    nz = 2 * len(sim.model.q)
    t, x = rows[:, 0], rows[:, 1 + nz: 1 + nz + sim.nx]
    cfg = lib.ctrl_config(0, 46)
    e = np.array([lib.ctrl_integrand(cfg, float(tt), xx) for tt, xx in zip(t, x, strict=True)])
    w = t >= 3.0 - 1.5
    rms = np.sqrt(np.trapezoid(e[w] ** 2, t[w], axis=0) / (t[w][-1] - t[w][0]))
    assert np.allclose(res.err_rms[0], rms, rtol=1e-12, atol=0)
    assert np.array_equal(res.err_max[0], np.abs(e[w]).max(axis=0))
    assert np.array_equal(rows[-1, 1 + nz: 1 + nz + sim.nx], res.x_final[0])
    assert np.allclose(np.diff(t), 0.001, rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", ["ball_beam", "acrobot"])
def test_flat_gains_round_trip_and_act(model: str, built: _Built) -> None:
    sim, _ = built[model]
    g = sim.default_gains(0)
    assert g.shape == (sim.n_gains,) and np.all(np.isfinite(g)) and np.any(g != 0)
    runs = sim.defaults(2).replace(duration=1.0)
    same = sim.run(runs.replace(gains=np.array([g, g])))
    base = sim.run(runs)
    assert np.array_equal(same.x_final, base.x_final)
    other = sim.run(runs.replace(gains=np.array([g, 0.5 * g])))
    assert np.array_equal(other.x_final[0], base.x_final[0]) and not np.array_equal(other.x_final[1],
                                                                                   base.x_final[1])


def test_derived_parameters_follow_their_sources(built: _Built) -> None:
    sim, _ = built["ball_beam"]
    runs = sim.defaults(1).replace(duration=0.5)
    heavier = sim.with_params(runs, m_O=1.3 * sim.param_defaults["m_O"])
    a, b = sim.run(heavier), sim.run(heavier.replace(keep_derived=True))
    assert not np.array_equal(a.x_final, b.x_final), "J_O = m_O r_O^2 / 2 was not recomputed"


@pytest.mark.parametrize(("change", "message"), [
    ({"x0": np.nan}, "run 0 .*x0 = .* must be finite"),
    ({"rtol": 0.0, "integrator": 1}, "rtol = .* must be finite and > 0"),
    ({"atol": -1.0, "integrator": 1}, "atol = .* must be finite and > 0"),
    ({"rtol": -1e-9, "integrator": 2}, "rtol = .* must be finite and > 0"),
    ({"atol": np.nan, "integrator": 2}, "atol = .* must be finite and > 0"),
    ({"rtol": 1e-16, "integrator": 2}, "rtol = .* must be at least 10 eps"),
    ({"integrator": 3}, r"integrator = 3 must be 0 \(rk4\), 1 \(dopri5\) or 2 \(dop853\)"),
    ({"duration": -1.0}, "duration = .* must be > 0"),
    ({"noise_std": 1e-3}, "noise_std .* 0 for a continuous run"),
    ({"Ts": 0.0015}, "Ts = .* multiple of h for an RK4 run"),
    ({"plant": 7}, "plant = 7 must be one of"),
    ({"law": 45}, "law = 45 must be a law number"),
])
def test_bad_rows_are_refused_in_one_line(change: dict[str, Any], message: str, built: _Built) -> None:
    sim, _ = built["ball_beam"]
    with pytest.raises(BatchInputError, match=message) as e:
        sim.run(sim.defaults(2).replace(**change))
    assert "\n" not in str(e.value)


def test_non_physical_parameter_is_refused_with_its_name(built: _Built) -> None:
    sim, _ = built["ball_beam"]
    runs = sim.with_params(sim.defaults(3), m_F=np.array([1.0, -0.2, 1.0]))
    with pytest.raises(BatchInputError, match="run 1: parameter m_F = -0.2 is not physical"):
        sim.run(runs)


def test_shape_mismatch_is_refused(built: _Built) -> None:
    sim, _ = built["ball_beam"]
    with pytest.raises(BatchInputError, match=r"x0 has shape \(2, 3\), expected \(2, 8\)"):
        sim.run(sim.defaults(2).replace(x0=np.zeros((2, 3))))


def test_c_refuses_what_python_would(built: _Built) -> None:
    """Handed to C unchecked, each bad row comes back REJECTED with the code that names it (no NaN run)."""
    from underact.sim.batch import REJECT_REASONS

    sim, _ = built["ball_beam"]
    runs = sim.defaults(6).replace(duration=0.1)
    runs = runs.replace(rtol=np.array([1e-9, 0.0, 1e-9, 1e-9, 1e-9, 1e-9]), integrator=np.array([1, 2, 1, 2, 1, 2]),
                        x0=np.where(np.arange(6)[:, None] == 2, np.nan, runs.x0),
                        noise_std=np.where(np.arange(6)[:, None] == 3, 1e-3, 0.0),
                        params=sim.with_params(runs, m_O=np.array([1, 1, 1, 1, -1, 1.0])).params)
    res = sim.run(runs, validate=False)
    assert res.status.tolist() == [0, 3, 3, 3, 3, 0]
    codes = res.reject_code.tolist()
    assert codes[1] == 1003 and codes[2] == 1000 and codes[3] == 1007
    assert sim.param_names[codes[4] - 1] in ("J_O", "m_O")  # J_O = m_O r_O^2 / 2 comes first in the struct
    assert all(c in REJECT_REASONS for c in codes[1:4])
    assert np.all(np.isfinite(np.delete(res.x_final, 2, axis=0)))  # a rejected run's x_final is its x0



@pytest.mark.parametrize("integrator", ["rk4", "dopri5", "dop853"])
def test_unmonitored_runs_integrate_the_same(integrator: str, built: _Built) -> None:
    """monitor_dt < 0 checks the end only (status UNMONITORED): the same final state, fewer evaluations."""
    sim, _ = built["ball_beam"]
    runs = sim.defaults(1, law="46", integrator=integrator).replace(duration=5.0)
    a, b = sim.run(runs), sim.run(runs.replace(monitor_dt=-1.0))
    assert a.status[0] == RunStatus.OK and b.status[0] == RunStatus.UNMONITORED
    assert np.array_equal(a.x_final, b.x_final) and b.rhs_evals[0] < a.rhs_evals[0]
    lost = sim.run(runs.replace(monitor_dt=-1.0, dist=[(0.0, -10.0, 0.0)], duration=0.5))
    assert lost.status[0] != RunStatus.OK  # what the end shows is still reported
