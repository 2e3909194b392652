"""The C closed-loop simulation against itself and against SciPy.

- the full 6-DOF constrained plant (multipliers, Baumgarte) and the reduced plant (eq. 30) agree:
  max |Δx_c| < 1e-6 m over the 20 s §4.1 scenario, continuous and sampled;
- the C simulation (RK4, 1 ms, the continuous law integrated with the plant) ends within 1e-8 of a DOP853
  solve_ivp reference (rtol 1e-12) on model.json's explicit reduced ODE;
- contact loss stops a run with its status.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from underact.codegen import testing
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.reference import SymbolicModel, closed_loop_reference
from underact.codegen.spec import spec_of
from underact.sim import metrics as sim_metrics
from underact.sim import run as sim
from underact.sim.kinds.state_feedback import Run, execute


@pytest.fixture(scope="module")
def env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("sim")
    src = testing.sources("ball_beam", tmp / "src")
    exe = sim.build_driver("ball_beam", tmp, src=src.folder)
    model = load_model(src.model_path)
    design = load_design_for(src.design_path, model)
    return {"exe": exe, "tmp": tmp, "model": model, "design": design, "spec": spec_of(model)}


def _run(env: dict[str, Any], plant: str, law: int, variant: str, **kw: Any) -> tuple[dict[str, Any], Any]:
    r = Run(f"{plant}{law}{variant}", str(law), variant, plant, "paper41")
    csv = env["tmp"] / f"{r.name}.csv"
    status = execute(env["exe"], r, csv, **kw)
    return status, sim_metrics.load_csv(csv)


@pytest.mark.parametrize(("law", "variant"), [(44, "continuous"), (46, "continuous"), (46, "Ts0.02")])
def test_full_and_reduced_plants_agree(env: dict[str, Any], law: int, variant: str) -> None:
    s_full, full = _run(env, "full", law, variant)
    s_red, red = _run(env, "reduced", law, variant)
    assert s_full["status"] == s_red["status"] == "ok"
    names = [f"x.{s.name}" for s in env["model"].x]
    dx = max(np.abs(full[n] - red[n]).max() for n in names)
    assert dx < 1e-6, f"max |x_c(full) - x_c(reduced)| = {dx:.3g}"
    assert s_full["residual_max"] < 1e-8, "the Baumgarte-stabilised constraints drift"


@pytest.mark.parametrize("plant", ["reduced", "full"])
@pytest.mark.parametrize("law", [44, 46])
def test_c_simulation_matches_solve_ivp(env: dict[str, Any], law: int, plant: str) -> None:
    key = f"ivp{law}"
    if key not in env:
        ref = SymbolicModel(env["model"], env["spec"])
        x0 = np.array(env["spec"].scenarios[0].x0)
        sol = closed_loop_reference(ref, env["design"], law, x0, env["spec"].scenarios[0].duration)
        assert sol.success, sol.message
        env[key] = sol.y[:, -1]
    status, cols = _run(env, plant, law, "continuous", log_every=100000)
    assert status["status"] == "ok"
    m = env["model"]
    final = np.array([cols[f"x.{s.name}"][-1] for s in (*m.x, *m.xd)]
                     + [cols[f"w.{k}"][-1] for k, _ in m.outputs])
    err = np.abs(final - env[key]).max()
    assert err < 1e-8, f"final state differs from solve_ivp by {err:.3g}"


def test_contact_loss_stops_the_run(env: dict[str, Any]) -> None:
    status, cols = _run(env, "full", 46, "continuous", disturbance=(0.0, -10.0, 0.0))
    assert status["status"] == "contact_lost"
    assert status["t_end"] < 1.0
    assert cols["f.contact_F.1"][-1] <= 0.0 < cols["f.contact_F.1"][:-1].min()
    mod = env["model"]
    m = sim_metrics.run_metrics(cols, status, outputs=mod.outputs, state=[*mod.x, *mod.xd],
                                x_eq=list(env["design"].x_op), reference_frequency=0.2)
    assert m["status"] == "contact_lost" and m["final_state_deviation_max"] is None
    assert all(v["rms_error_last_half"] is None for v in m["outputs"].values())


def test_continuous_gains_sampled_at_20_ms_fail(env: dict[str, Any]) -> None:
    # synth: the continuous gains under a 20 ms sample-and-hold are unstable (spectral radius 1.14); the
    # nonlinear plant loses contact at the first held sample.
    r = Run("sampled", "44", "continuous", "full", "paper41")
    assert execute(env["exe"], r, None, sample_time=0.01)["status"] == "ok"
    assert execute(env["exe"], r, None, sample_time=0.02)["status"] == "contact_lost"


def test_a_run_with_monitoring_off_is_not_called_ok(env: dict[str, Any]) -> None:
    # MONITOR_EVERY = 0 checks the contact and the residuals only at the logged rows and the last step: a
    # contact lost in between would go unseen, so a finished run says "unmonitored" (exit 0), not "ok".
    r = Run("lean", "46", "continuous", "reduced", "paper41")
    assert execute(env["exe"], r, None, log_every=10**9, monitor_every=0)["status"] == "unmonitored"
    assert execute(env["exe"], r, None, log_every=10**9, monitor_every=1)["status"] == "ok"
