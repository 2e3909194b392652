"""The swing scenarios (seed 000 Figs 3a–d, 4a–b, robustness) on the compiled C through the generic sim stage:
metrics.json's keys, the paper's qualitative claims, the generic per-run metrics and the start study."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from underact.sim.run import simulate

ROOT = Path(__file__).resolve().parent.parent

KEYS = {"a_open": {"A_max_deg", "t_A_max_s", "A_min_after_max_deg"},
        "b_pump_from_rest": {"t45_s", "t90_s", "t_over_top_s", "revolutions", "window_s"},
        "c_locking": {"phase_x_vs_thetadot_deg", "freq_ratio_l_to_theta"},
        "d_damp": {"A0_deg", "t_below_10deg_s", "residual_deg"},
        "e_disturbance": {"t_resync_s", "A_before_deg", "A_after_deg"}}


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("swing_sim")
    return simulate("swing", out=out, generated=ROOT / "generated", figures=False), out


def test_metrics_keys(result: tuple[dict[str, Any], Path]) -> None:
    metrics, out = result
    assert set(metrics) >= set(KEYS) | {"f_robustness", "eq15", "runs", "inputs"}
    for k, keys in KEYS.items():
        assert set(metrics[k]) == keys
    for v in metrics["f_robustness"].values():
        assert set(v) == {"t90_s", "revolutions"}
    assert all(set(r) == {"theta_max_deg", "phi_rad", "ratio"} for r in metrics["eq15"])
    study = json.loads((out / "start_study.json").read_text(encoding="utf-8"))
    assert set(study) == {"impulse", "locking_window_s", "start_study", "theta0"}
    assert set(study["start_study"]) == {"theta0_rad", "mistuned_from_larger_start", "gyro_noise_only"}
    assert {p.name for p in out.glob("*.csv")} >= {"a_open.csv", "b_pump.csv", "e_disturbance.csv"}


def test_paper_claims(result: tuple[dict[str, Any], Path]) -> None:
    metrics, _ = result
    a, b, c = metrics["a_open"], metrics["b_pump_from_rest"], metrics["c_locking"]
    assert a["A_min_after_max_deg"] < 0.7 * a["A_max_deg"]  # Fig. 3a: growth, then loss of synchronism
    assert b["t45_s"] < b["t90_s"] < b["t_over_top_s"] < 30.0 and b["revolutions"] >= 6  # Fig. 3b
    assert -100.0 < c["phase_x_vs_thetadot_deg"] < -60.0  # Fig. 3c: π/2 (x lags θ̇)
    assert c["freq_ratio_l_to_theta"] == pytest.approx(2.0, abs=0.05)  # Fig. 3d: 1 : 2
    assert metrics["d_damp"]["t_below_10deg_s"] is not None and metrics["d_damp"]["residual_deg"] < 3.0  # Fig. 4a
    e = metrics["e_disturbance"]
    assert e["A_after_deg"] < e["A_before_deg"] and e["t_resync_s"] is not None  # Fig. 4b
    assert metrics["f_robustness"]["gyro_noise"]["t90_s"] is not None  # noise and bias do not stop the pumping


def test_generic_run_metrics(result: tuple[dict[str, Any], Path]) -> None:
    metrics, _ = result
    runs = metrics["runs"]
    assert set(runs) >= {"a_open", "b_pump", "d_damp", "e_disturbance"} and all(r["status"] == "ok"
                                                                                   for r in runs.values())
    th = runs["b_pump"]["coordinates"]["theta"]
    b = metrics["b_pump_from_rest"]
    assert list(th["t_reach"].values()) == [b["t45_s"], b["t90_s"], b["t_over_top_s"]]
    assert th["frequency_ratio_command_to_coordinate"] == pytest.approx(2.0, abs=0.05)
    assert 0.0 < runs["b_pump"]["command_at_limit_fraction"] < 1.0
    assert runs["d_damp"]["energy_end"] < runs["d_damp"]["energy_start"]
