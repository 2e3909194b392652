"""Figures of the swing (seed 000): Figs 3a–d and 4a–b from the C runs, robustness, and the Arnold tongue.

The scenario figures take the runs of :mod:`.runs`; the Arnold tongue (the simulated locking
region of eq. 18 with the boundaries of eq. 27 under eq. 24's and eq. 28's amplitude drawn over it) takes
design.json's ``studies.entrainment``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from underact import Oscillator, golden, harmonic

from . import entrainment


def scenario_figures(runs: dict[str, dict[str, np.ndarray]], extra: dict[str, Any], out: Path) -> None:
    """fig3a.png … fig4b.png and robustness.png in ``out`` (``runs`` under the paper's names, see runs._view)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def theta_plot(a: dict[str, np.ndarray], name: str, title: str, mark: tuple[float, str] | None = None) -> None:
        fig, ax = plt.subplots(figsize=(8, 3))
        ax.plot(a["t"], np.degrees(np.angle(np.exp(1j * a["theta"]))), ".", ms=1.2)
        if mark is not None:
            ax.axvline(mark[0], color="C3", lw=1.2, ls="--")
            ax.annotate(mark[1], xy=(mark[0], 150.0), xytext=(mark[0] - 1.0, 150.0), color="C3", fontsize=8,
                        ha="right", va="center", arrowprops={"arrowstyle": "->", "color": "C3"},
                        bbox={"boxstyle": "round", "fc": "white", "ec": "C3", "lw": 0.6})
        ax.set_ylim(-195.0, 195.0)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("θ [deg], wrapped to ±180")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        golden.save_figure(fig, out / name, dpi=110)
        plt.close(fig)

    theta_plot(runs["a_open"], "fig3a.png", "(a) open-loop pumping at twice the small-amplitude frequency (Fig. 3a)")
    b = runs["b_pump"]
    theta_plot(b, "fig3b.png", "(b) entrainment pumping from θ(0) = 0.01 rad, s = +1 (Fig. 3b)")
    t20, t90 = extra["locking_window_s"]
    w = (b["t"] >= (t20 or 0)) & (b["t"] <= (t20 or 0) + 3.0)
    def pair_plot(t: np.ndarray, first: tuple[np.ndarray, str], second: tuple[np.ndarray, str], name: str,
                  title: str) -> None:
        """Two signals over the same window, each divided by its largest |value| (the first solid, then dashed)."""
        fig, ax = plt.subplots(figsize=(8, 3))
        ax.plot(t, first[0], color="C0", label=first[1])
        ax.plot(t, second[0], color="C1", ls="--", label=second[1])
        ax.set_xlabel("t [s]")
        ax.set_ylabel("signal ÷ its largest |value| [1]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.set_title(title, fontsize=9)
        fig.tight_layout(rect=(0, 0, 0.74, 1))
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
        golden.save_figure(fig, out / name, dpi=110)
        plt.close(fig)

    gyro, x = b["theta_dot"][w], b["x"][w]
    pair_plot(b["t"][w], (gyro / np.abs(gyro).max(), f"dθ/dt, gyro ÷ {np.abs(gyro).max():.3g} rad/s"),
              (x / np.abs(x).max(), f"x of eq. 18 ÷ {np.abs(x).max():.3g}"), "fig3c.png",
              "(c) oscillator output against gyro: phase π/2 (Fig. 3c)")
    th_max = float(np.degrees(np.abs(b["theta"][w])).max())
    lw = b["l"][w] - b["l"][w].mean()
    pair_plot(b["t"][w], (np.degrees(b["theta"][w]) / th_max, f"θ ÷ {th_max:.3g}°"),
              (lw / np.abs(lw).max(), f"(l − mean) ÷ {1e3 * float(np.abs(lw).max()):.3g} mm"), "fig3d.png",
              "(d) weight position against swing: 1 : 2 (Fig. 3d)")
    theta_plot(runs["d_damp"], "fig4a.png", "(d) damping, s = −1, from 120° (Fig. 4a)")
    imp = extra["impulse"]
    theta_plot(runs["e_disturbance"], "fig4b.png",
               f"(e) impulse Δ(dθ/dt) = {imp['delta_theta_dot']:.2f} rad/s at t = {imp['t_s']:.2f} s during "
               "pump-up (Fig. 4b)", mark=(float(imp["t_s"]), f"impulse Δθ̇ = {imp['delta_theta_dot']:.2f} rad/s"))
    fig, ax = plt.subplots(figsize=(9.5, 4))
    robust = [k for k in runs if k.startswith("f_") or k == "b_pump"]
    styles = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (3, 1)), (0, (1, 2)))
    markers = (None, "o", "s", "^", "v", "D", "x")
    for i, k in enumerate(robust):
        a = runs[k]
        every = max(1, len(a["t"]) // 10)
        ax.semilogy(a["t"], np.clip(_envelope(np.degrees(np.abs(a["theta"])), a["t"]), 1e-4, 400), color=f"C{i}",
                    ls=styles[i % len(styles)], lw=1.3, marker=markers[i % len(markers)], ms=4, mfc="none",
                    markevery=(every * i // len(robust), every), label=k)
    ax.axhline(180.0, color="k", lw=0.6)
    ax.text(ax.get_xlim()[1], 170.0, "over the top: |θ| ≥ 180° (revolving; clipped at 400°)", fontsize=7,
            va="top", ha="right")
    ax.set_ylim(top=1000.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("swing amplitude: max |θ| over the last 1 s [deg]", fontsize=8)
    ax.grid(alpha=0.3, which="both", lw=0.3)
    ax.set_title("(f) robustness: Ω mistuned, gyro noise and bias, slower servo (from θ(0) = 0.01 rad)", fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.78, 1))
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    golden.save_figure(fig, out / "robustness.png", dpi=110)
    plt.close(fig)


def _envelope(y: np.ndarray, t: np.ndarray, window_s: float = 1.0) -> np.ndarray:
    """The largest value over the preceding ``window_s`` at each sample (the swing amplitude, period < 1 s)."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else window_s
    n = max(1, int(round(window_s / dt)))
    padded = np.concatenate([np.full(n - 1, y[0]), y])
    return np.lib.stride_tricks.sliding_window_view(padded, n).max(axis=1)


def tongue_figure(design: dict[str, Any], path: Path) -> None:
    """Simulated locking region with the harmonic-balance boundaries drawn over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = design["controller"]["observer"]
    osc = Oscillator(K=float(o["K"]), eps=float(o["eps"]), Omega=float(o["Omega"]))
    e = design["studies"]["entrainment"]
    locked = np.array([[c == "1" for c in row] for row in e["locked_map"]])
    ratios, gains = np.array(e["ratios"]), np.array(e["gains"])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.pcolormesh(ratios, gains, locked.astype(float), shading="nearest", cmap="Blues", vmin=0, vmax=1.6)
    rr = np.linspace(ratios[0], ratios[-1], 400)
    ax.plot(rr, [harmonic.k_lock(osc, r * osc.Omega, e["a1_rad"]) for r in rr], "r-",
            label="eq. 27 with β of eq. 24 (α = 0)")
    ax.plot(rr, [entrainment.k_lock_eq28(osc, r * osc.Omega, e["a1_rad"]) for r in rr], "k--",
            label="eq. 27 with β of eq. 28")
    ax.set_ylim(gains[0], gains[-1])
    ax.set_xlabel("ω/Ω [1] (forcing frequency over the observer's Ω)")
    ax.set_ylabel("K [1] (input gain of eq. 18)")
    ax.set_title(f"Arnold tongue of eq. 18 (ε = {osc.eps}, Ω = {osc.Omega} rad/s, a₁ = {e['a1_rad']} rad)",
                 fontsize=9)
    from matplotlib.patches import Patch
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor=plt.get_cmap("Blues")(1 / 1.6), label="simulated: locked"))
    labels.append("simulated: locked")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    golden.save_figure(fig, path, dpi=120)
    plt.close(fig)
