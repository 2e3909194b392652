"""The locking sweep's plug-ins (``make sweep``): is the observer entrained by the swing, and does eq. 27 say so?

Per run (``sweep_metrics``), over the last half of the run: the swing's amplitude a₁ (mean |θ| at its turning
points) and frequency ω (from the spacing of the turning points), the observer's frequency, and the phase drift
of the observer's x against θ (analytic signals, unwrapped; its least-squares trend over the inner 80 % of the
window, times the window): locked when it drifts by less than π (no phase slip) over the window. The
harmonic-balance prediction at the same (ω, a₁) and the run's Ω: locked when
K ≥ K_lock = √(2/3) √(D² + ε²/4)/(ω a₁) (eq. 27 with β of eq. 24, :func:`underact.synth.oscillator.harmonic.k_lock`).
The figure (``sweep_figures``) draws the simulated map over Ω/Ω_declared × a₁ with the predicted boundary.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from underact import golden

#: The window of the locking test: the last half of the run.
WINDOW_FRACTION = 0.5


def sweep_metrics(columns: dict[str, np.ndarray], case: dict[str, float], design: dict[str, Any]) -> dict[str, Any]:
    """Locking of one run, simulated and predicted (see the module docstring)."""
    from scipy.signal import hilbert

    from underact import Oscillator, k_lock, oscillation

    t, th, thd, x = columns["t"], columns["x.theta"], columns["x.theta_dot"], columns["obs.x"]
    w = t >= t[-1] * (1 - WINDOW_FRACTION)
    t, th, thd, x = t[w], th[w], thd[w], x[w]
    idx = oscillation.turning_points(th, thd)
    if len(idx) < 4 or not np.all(np.isfinite(x)):
        return {"locked": False, "predicted_locked": None, "a1_rad": None, "omega_rad_s": None,
                "phase_drift_rad": None, "k_lock": None}
    a1 = float(np.mean(np.abs(th[idx])))
    omega = math.pi / float(np.mean(np.diff(t[idx])))
    drift = np.unwrap(np.angle(hilbert(x - x.mean()))) - np.unwrap(np.angle(hilbert(th - th.mean())))
    inner = slice(len(t) // 10, len(t) - len(t) // 10)  # the analytic signal's phase is unreliable at the ends
    slope = float(np.polyfit(t[inner], drift[inner], 1)[0])
    slip = slope * float(t[-1] - t[0])
    opts = design["controller"]["options"]
    osc = Oscillator(K=float(opts["K"]), eps=float(opts["eps"]), Omega=float(case["opt.Omega"]))
    kl = k_lock(osc, omega, a1)
    return {"locked": bool(abs(slip) < math.pi), "phase_drift_rad": slip, "a1_rad": a1, "omega_rad_s": omega,
            "observer_frequency_hz": oscillation.dominant_freq(x, float(t[1] - t[0])), "k_lock": kl,
            "predicted_locked": bool(osc.K >= kl)}


def sweep_figures(sweep: str, table: Any, out: Path, design: dict[str, Any]) -> list[Path]:
    """The simulated locking map with the harmonic-balance boundary (eq. 27), for a sweep with these columns."""
    cols = set(table.column_names)
    if not {"model.locked", "draw.opt.Omega", "model.a1_rad", "model.omega_rad_s"} <= cols:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from underact import Oscillator, k_lock

    d = {c: table.column(c).to_pylist() for c in ("model.locked", "draw.opt.Omega", "model.a1_rad",
                                                 "model.omega_rad_s", "model.predicted_locked")}
    f = np.array(d["draw.opt.Omega"], dtype=float)
    a = np.array([np.nan if v is None else v for v in d["model.a1_rad"]], dtype=float)
    om = np.array([np.nan if v is None else v for v in d["model.omega_rad_s"]], dtype=float)
    locked = np.array([bool(v) for v in d["model.locked"]])
    opts = design["controller"]["options"]
    K, eps, omega0 = float(opts["K"]), float(opts["eps"]), float(opts["Omega"])
    fig, ax = plt.subplots(figsize=(7.6, 4.2))
    ok = np.isfinite(a)
    ax.scatter(f[ok & locked], a[ok & locked], marker="o", color="tab:green", s=22, label="simulated: locked")
    ax.scatter(f[ok & ~locked], a[ok & ~locked], marker="x", color="tab:red", s=22, label="simulated: not locked")
    # eq. 27 boundary: at each amplitude, the Ω where K_lock = K, with ω the swing's measured frequency there.
    aa = np.geomspace(np.nanmin(a[ok]), np.nanmax(a[ok]), 160)
    om_fit = np.polyfit(a[ok], om[ok], 3)
    ff = np.linspace(float(f.min()) - 0.05, float(f.max()) + 0.05, 400)
    lo, hi = [], []
    for ai in aa:
        wi = float(np.polyval(om_fit, ai))
        inside = [fi for fi in ff if K >= k_lock(Oscillator(K=K, eps=eps, Omega=fi * omega0), wi, ai)]
        # an edge of the searched range is no boundary: drawn only where eq. 27 closes inside it
        lo.append(min(inside) if inside and min(inside) > ff[0] else np.nan)
        hi.append(max(inside) if inside and max(inside) < ff[-1] else np.nan)
    ax.plot(lo, aa, "k-", lw=1.2, label="harmonic balance (eq. 27, β of eq. 24)")
    ax.plot(hi, aa, "k-", lw=1.2)
    ax.set_xlabel("observer Ω / declared Ω [1]")
    ax.set_ylabel("swing amplitude a₁, last half of the run [rad]")
    ax.set_yscale("log")
    agree = [p == s for p, s in zip(d["model.predicted_locked"], d["model.locked"], strict=True) if p is not None]
    ax.set_title(f"{sweep}: observer entrained by the free swing?\nharmonic balance agrees with the simulation "
                 f"on {100 * np.mean(agree):.4g} % of {len(agree)} runs", fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = out / f"{sweep}_locking.png"
    golden.save_figure(fig, path, dpi=120)
    plt.close(fig)
    return [path]
