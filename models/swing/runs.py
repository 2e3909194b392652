"""The swing paper's scenario metrics (seed 000 Figs 3a–d, 4a–b), robustness and start study, on the compiled C.

:func:`underact.sim_studies` is the model's ``sim_studies`` plug-in (called by the oscillator kind's simulation with the
runs of the declared scenarios): it measures what each figure of the paper claims,

* (a) Fig. 3a, open-loop pumping at twice the small-amplitude frequency: the envelope's maximum and the minimum
  after it (loss of synchronism as the period lengthens with the amplitude, eq. 12);
* (b) Fig. 3b, entrainment pumping (eq. 31, s = +1) from rest: times to 45°, 90°, over the top, revolutions;
* (c) Figs 3c–d, locking: the phase of x (eq. 18) against θ̇, π/2 by eq. 30, and the 1 : 2 frequency ratio of l
  and θ (eq. 32), while the swing grows from 20° to 90°;
* (d) Fig. 4a, damping (s = −1) from 120°: when the envelope stays below 10°, and the residual;
* (e) Fig. 4b, an impulse reversing θ̇ (×1.5) at a bottom crossing after 30° (a further run, ``e_disturbance``):
  the time until x is back within 30° of (c)'s phase for 2 s, the amplitudes before and after;
* (f) robustness (not in the paper): the ``f_*`` scenarios' time to 90° and revolutions;

and the start study (``start_study.json``): the start from θ(0) = 0, 1e-4 … 5e-2 rad, the mistuned and slow
variants from larger starts, gyro noise alone. The model has no tilt of the weight's track (§5.1): on a massless
rod it cannot exert a torque, so the swing needs a stated initial angle (:data:`.THETA0`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import hilbert

from underact import fmt, oscillation

from . import THETA0

#: revolutions are counted over this window after the first pass over the top [s].
REV_WINDOW = 10.0
#: the robustness variants (the model's f_* scenarios) and the start-study settings.
ROBUST = ("Omega_minus20", "Omega_minus10", "Omega_plus10", "Omega_plus20", "gyro_noise", "slow_servo")

Columns = dict[str, np.ndarray]


def _round(x: float | None, nd: int = 4) -> float | None:
    return None if x is None else float(round(float(x), nd))


def _view(c: Columns) -> Columns:
    """The driver's columns under the paper's names."""
    return {"t": c["t"], "theta": c["x.theta"], "theta_dot": c["x.theta_dot"], "l": c["x.l"], "x": c["obs.x"]}


def first_time(a: Columns, deg: float) -> float | None:
    """First sample time with |θ| ≥ deg."""
    return oscillation.first_time(a["t"], np.degrees(a["theta"]), deg)


def envelope(a: Columns) -> tuple[np.ndarray, np.ndarray]:
    """(times, |θ| in degrees at each turning point θ̇ = 0) while |θ| < π (swinging, not revolving)."""
    te, ae = oscillation.envelope(a["t"], a["theta"], a["theta_dot"], below=math.pi)
    return te, np.degrees(ae)


def revolutions(a: Columns, t0: float | None) -> float:
    """Full turns of θ in [t0, t0 + REV_WINDOW]."""
    return oscillation.revolutions(a["t"], a["theta"], t0, REV_WINDOW)


def impulse_of(b: Columns) -> tuple[float, float]:
    """(t, Δθ̇) of scenario (e): reverse θ̇ ×1.5 at the bottom crossing after the pumped swing reaches 30°."""
    t30 = first_time(b, 30.0) or 0.0
    k = int(np.searchsorted(b["t"], t30))
    k += int(np.argmax(np.abs(b["theta_dot"][k:k + 40])))
    return float(b["t"][k]), float(-1.5 * b["theta_dot"][k])


def _paper(runs: dict[str, Columns], simulate: Callable[..., Columns], h: float) -> tuple[dict[str, Any],
                                                                                            dict[str, Any],
                                                                                            Columns]:
    a = _view(runs["a_open"])
    te, ae = envelope(a)
    i = int(np.argmax(ae))
    a_open = {"A_max_deg": _round(ae[i]), "t_A_max_s": _round(te[i]), "A_min_after_max_deg": _round(ae[i:].min())}
    b = _view(runs["b_pump"])
    t_top = first_time(b, 180.0)
    b_pump = {"t45_s": _round(first_time(b, 45.0)), "t90_s": _round(first_time(b, 90.0)),
              "t_over_top_s": _round(t_top), "revolutions": revolutions(b, t_top), "window_s": REV_WINDOW}
    t20, t90 = first_time(b, 20.0), first_time(b, 90.0)
    mask = (b["t"] >= (t20 or 0.0)) & (b["t"] <= (t90 or b["t"][-1]))
    c_locking = {"phase_x_vs_thetadot_deg": _round(oscillation.phase_deg(b["x"][mask], b["theta_dot"][mask]), 2),
                 "freq_ratio_l_to_theta": _round(oscillation.dominant_freq(b["l"][mask], h)
                                                 / oscillation.dominant_freq(b["theta"][mask], h), 3)}
    d = _view(runs["d_damp"])
    te, ae = envelope(d)
    above = np.nonzero(ae >= 10.0)[0]
    t_below = float(te[above[-1] + 1]) if len(above) and above[-1] + 1 < len(te) else None
    d_damp = {"A0_deg": 120.0, "t_below_10deg_s": _round(t_below),
              "residual_deg": _round(float(np.degrees(np.abs(d["theta"][d["t"] >= d["t"][-1] - 5.0]).max())))}
    t_imp, dv = impulse_of(b)
    e_cols = simulate("e_disturbance", "b_pump", {"impulse": f"{t_imp!r}:theta_dot:{dv!r}"})
    e = _view(e_cols)
    te, ae = envelope(e)
    before = ae[te < t_imp - 2 * h]  # the reversal itself makes a turning point at t_imp: not an amplitude
    after = ae[te > t_imp + 2 * h]
    t_top_e = first_time(e, 180.0) or e["t"][-1]
    swing = e["t"] < t_top_e  # before the revolutions (θ̇ then has a large mean that the analytic signal smears)
    ph = np.full(len(e["t"]), np.nan)
    ph[swing] = np.degrees(np.angle(hilbert(e["x"][swing]) * np.conj(hilbert(e["theta_dot"][swing]))))
    locked_ph = c_locking["phase_x_vs_thetadot_deg"] or -90.0
    err = np.abs((ph - locked_ph + 180.0) % 360.0 - 180.0)
    ok = np.nan_to_num(err, nan=0.0) < 30.0
    t_resync = None
    n_hold = int(round(2.0 / h))
    ki = int(np.searchsorted(e["t"], t_imp))
    for j in range(ki + 1, len(e["t"]) - n_hold):
        if ok[j:j + n_hold].all():
            t_resync = float(e["t"][j] - t_imp)
            break
    e_dist = {"t_resync_s": _round(t_resync), "A_before_deg": _round(before[-1] if len(before) else None),
              "A_after_deg": _round(after[0] if len(after) else None)}
    f_rob = {}
    for name in ROBUST:
        r = _view(runs[f"f_{name}"])
        f_rob[name] = {"t90_s": _round(first_time(r, 90.0)), "revolutions": revolutions(r, first_time(r, 180.0))}
    regain = te[(te > t_imp) & (ae >= (before[-1] if len(before) else 0.0))]
    extra = {"theta0": THETA0, "locking_window_s": [t20, t90],
             "impulse": {"t_s": t_imp, "delta_theta_dot": dv,
                         "t_regain_A_before_s": float(regain[0] - t_imp) if len(regain) else None}}
    metrics = {"a_open": a_open, "b_pump_from_rest": b_pump, "c_locking": c_locking, "d_damp": d_damp,
               "e_disturbance": e_dist, "f_robustness": f_rob}
    return metrics, extra, e_cols


def start_study(simulate: Callable[..., Columns]) -> dict[str, Any]:
    """What starts the swing from rest: the initial angle, mistuned variants from larger starts, noise alone."""
    study: dict[str, Any] = {"theta0_rad": {}, "mistuned_from_larger_start": {}}
    starts = (0.0, 1e-4, 1e-3, 1e-2, 5e-2)
    mistuned = [(name, th0) for name in ROBUST for th0 in (0.1, 0.35)]
    runs = fmt.progress([*((None, th0) for th0 in starts), *mistuned], desc="start study swing", unit="run")
    for name, th0 in runs:
        if name is None:
            r = _view(simulate(None, "b_pump", {"duration": 60.0, "x0.theta": th0}))
            study["theta0_rad"][f"{th0:g}"] = {"t45_s": first_time(r, 45.0), "t_over_top_s": first_time(r, 180.0)}
            continue
        r = _view(simulate(None, f"f_{name}", {"x0.theta": th0}))
        study["mistuned_from_larger_start"][f"{name}@theta0={th0}"] = {
            "t90_s": first_time(r, 90.0), "revolutions": revolutions(r, first_time(r, 180.0)),
            "max_abs_theta_deg_if_swinging": _round(float(np.degrees(np.abs(r["theta"]).max())), 2)}
    r = _view(simulate(None, "b_pump", {"duration": 60.0, "x0.theta": 0.0, "noise.theta_dot": 0.05}))
    study["gyro_noise_only"] = {"max_abs_theta_deg": float(np.degrees(np.abs(r["theta"]).max()))}
    return study


def sim_studies(*, simulate: Callable[..., Columns], runs: dict[str, Columns], design: dict[str, Any], out: Path,
                figures: bool) -> dict[str, Any]:
    """The ``sim_studies`` plug-in: metrics (today's metrics.json keys), start_study.json, the (e) run, figures."""
    h = float(design["controller"]["sample_times"][0])
    metrics, extra, e_cols = _paper(runs, simulate, h)
    metrics["eq15"] = [{"theta_max_deg": row["theta_max_deg"], "phi_rad": row["phi_rad"], "ratio": row["ratio"]}
                       for row in design["studies"]["eq15"]["rows"]]
    extra["start_study"] = start_study(simulate)
    if figures:
        from . import figures as figs

        views = {k: _view(v) for k, v in runs.items()} | {"e_disturbance": _view(e_cols)}
        figs.scenario_figures(views, extra, out)
        figs.tongue_figure(design, out / "arnold_tongue.png")
    return {"metrics": metrics, "documents": {"start_study.json": extra}, "runs": {"e_disturbance": e_cols}}
