"""Metrics on closed-form signals, and `make sim` end to end: metrics.json keys, the paper's claims, figures."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy as sp

from underact.codegen import testing
from underact.codegen.artefacts import load_design
from underact.derive import registry
from underact.sim import metrics as sim_metrics
from underact.sim import plots as sim_plots
from underact.sim import run as sim

STATUS_OK = {"status": "ok", "fn_min": 1.0, "mu_required": 0.1, "u_min": [0, 1, 2], "u_max": [1, 2, 3],
             "residual_max": 1e-12}


def _signals(t: np.ndarray, *, amp: float, lag_deg: float, p_O: np.ndarray) -> dict[str, np.ndarray]:
    w = 2 * math.pi * 0.2
    ref = -0.1 * np.cos(w * t)
    af = -0.1 * amp * np.cos(w * t - math.radians(lag_deg)) + 0.01
    return {"t": t, "x.p_Ox": p_O, "x.p_Oy": np.zeros_like(t), "x.alpha_F": af, "ref.alpha_F": ref}


def test_sinusoid_fit_recovers_amplitude_and_phase() -> None:
    t = np.linspace(10, 20, 2001)
    c, r, th = sim_metrics.sinusoid_fit(t, 0.3 + 2.0 * np.cos(2 * math.pi * 0.2 * t - 0.7), 0.2)
    assert (c, r, th) == pytest.approx((0.3, 2.0, 0.7), abs=1e-12)


def test_generic_metrics_of_closed_form_signals() -> None:
    t = np.linspace(0, 20, 4001)
    x, xd = sp.symbols("x x_dot", real=True)
    w = 2 * math.pi * 0.2
    cols = {"t": t, "x.x": 0.6 * np.sin(w * t - math.radians(30.0)) + 1e-3, "x.x_dot": np.zeros_like(t),
            "ref.x": np.sin(w * t), "ref.x_dot": np.zeros_like(t)}
    m = sim_metrics.run_metrics(cols, STATUS_OK, outputs=[("y", x)], state=[x, xd], x_eq=[0.0, 0.0],
                                reference_frequency=0.2)
    y = m["outputs"]["y"]
    assert y["amplitude_ratio"] == pytest.approx(0.6, abs=1e-9)
    assert y["phase_lag_deg"] == pytest.approx(30.0, abs=1e-7)  # positive: y lags r
    err = cols["x.x"] - cols["ref.x"]
    assert y["final_error"] == pytest.approx(err[-1])
    assert y["rms_error_last_half"] == pytest.approx(float(np.sqrt(np.mean(err[t >= 10.0] ** 2))))
    assert y["max_error_last_10pct"] == pytest.approx(float(np.abs(err[t >= 18.0]).max()))
    assert m["fn_min_N"] == 1.0 and m["u_max"] == [1, 2, 3]
    bad = sim_metrics.run_metrics(cols, STATUS_OK | {"status": "diverged", "fn_min": None}, outputs=[("y", x)],
                                  state=[x, xd], x_eq=[0.0, 0.0], reference_frequency=0.2)
    assert bad["outputs"]["y"]["rms_error_last_half"] is None and bad["final_state_deviation_max"] is None


def test_paper_metrics_of_closed_form_signals() -> None:
    paper = registry.hook("ball_beam", "sim_metrics")
    assert paper is not None
    t = np.linspace(0, 20, 4001)
    p = np.where(t < 3.0, 0.05, 0.001)
    params = {"ref_frequency": 0.2}
    m = paper("r", _signals(t, amp=0.6, lag_deg=80.0, p_O=p), STATUS_OK, params)
    assert m["alphaF_amp_ratio"] == pytest.approx(0.6, abs=1e-9)
    assert m["alphaF_phase_lag_deg"] == pytest.approx(80.0, abs=1e-7)
    assert m["t_pO_below_5mm_s"] == pytest.approx(3.0)
    assert m["pO_final_mm"] == pytest.approx(1.0)
    never = paper("r", _signals(t, amp=1, lag_deg=0, p_O=np.full_like(t, 0.01)), STATUS_OK, params)
    assert never["t_pO_below_5mm_s"] is None
    assert never["alphaF_rms_last10_m"] == pytest.approx(0.01, rel=1e-3)


@pytest.fixture(scope="module")
def sim_out(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("makesim")
    src = testing.sources("ball_beam", tmp / "src")
    out = tmp / "out"
    assert sim.main(["ball_beam", "--out", str(out), "--no-figures"]) == 0
    return {"out": out, "doc": json.loads((out / "metrics.json").read_text(encoding="utf-8")), "src": src}


def test_metrics_file_has_every_run_with_the_agreed_keys(sim_out: dict[str, Any]) -> None:
    design = load_design(sim_out["src"].design_path, n_x=8, n_u=3, n_y=3)
    runs = sim_out["doc"]["runs"]
    want = {f"law{law}_{g.label}" for law in (44, 46, "46ff") for g in design.variants}
    want |= {f"law46ff_{hold}_{g.label}" for hold in ("tk", "mid") for g in design.discrete}  # the other holds
    assert set(runs) == want
    assert {"law44_continuous", "law46_continuous", "law44_Ts0.02"} <= want
    for name, m in runs.items():
        assert m["status"] == "ok", name
        assert set(m["outputs"]) == {"p_Ox", "p_Oy", "alpha_F"}, name
        assert set(m["paper"]) >= {"pO_final_mm", "alphaF_rms_last10_m", "alphaF_phase_lag_deg"}, name
        assert len(m["u_min"]) == len(m["u_max"]) == 3


def test_the_papers_claims_as_measured(sim_out: dict[str, Any]) -> None:
    runs = sim_out["doc"]["runs"]
    for name, m in runs.items():
        assert m["fn_min_N"] > 0, f"{name}: normal force not positive"  # §4.2: contact is kept
        assert m["constraint_residual_max"] < 1e-8, name
    l44, l46 = runs["law44_continuous"]["paper"], runs["law46_continuous"]["paper"]
    assert l46["alphaF_rms_last10_m"] < l44["alphaF_rms_last10_m"] / 5  # law 46 tracks α_F far better
    assert abs(l46["alphaF_phase_lag_deg"]) < 5 < l44["alphaF_phase_lag_deg"]
    assert l44["pO_max_last10_mm"] < 5.0  # p_O held near the origin by law 44
    # Not reproduced: the paper says law 46 also shrinks p_O's oscillation; with the exact model it grows (the exact
    # linear closed loop predicts the same: 2.42 mm under law 44, 8.06 mm under law 46, per 0.1 m of α_F reference).
    assert l46["pO_max_last10_mm"] > l44["pO_max_last10_mm"]


def test_figures_gif_and_snapshots(sim_out: dict[str, Any], tmp_path: Path) -> None:
    cols = sim_metrics.load_csv(sim_out["out"] / "law46_continuous.csv")
    short = {k: v[::20] for k, v in cols.items()}
    paths = sim_plots.run_figures(short, run="law46_continuous", q_names=["p_Fx", "p_Fy", "phi_F", "p_Ox", "p_Oy",
                                                                          "phi_O"],
                                  x_names=["p_Ox", "p_Oy", "alpha_F", "phi_F"], u_names=["f_Fx", "f_Fy", "tau_F"],
                                  frame="contact_F", out=tmp_path)
    figures = registry.hook("ball_beam", "sim_figures")
    assert figures is not None
    half = {k: v[v.size // 2:] for k, v in short.items()}
    paths += figures({"law46_continuous": half, "law44_continuous": half}, tmp_path,
                     {"l_F": 0.5, "r_O": 0.05, "ref_frequency": 0.2})
    assert any(p.suffix == ".gif" for p in paths) and any("snapshots" in p.name for p in paths)
    for p in paths:
        assert p.is_file() and p.stat().st_size > 1000, p
