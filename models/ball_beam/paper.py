"""Seed 001's own figures of merit and figures for the ball–beam, as plug-ins of the sim stage.

``sim_metrics`` turns one run into §4.2's claims as numbers (|p_O| held near the origin, α_F tracking, the
phase lag of law 44); ``sim_figures`` numbers the generic time histories as the paper's Figs 10–17 and draws
the snapshot strip (Fig. 18), a GIF, and the α_F/|p_O| comparison of every run. Found by derive.registry.hook.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from underact import (  # noqa: E402  (a plug-in of the sim stage: sim calls it)
    fmt,  # noqa: E402
    golden,
    run_styles,  # noqa: E402
    sinusoid_fit,
    wrap_deg,
)

from . import three_laws  # noqa: E402

Cols = Mapping[str, np.ndarray]

#: |p_O| below this counts as held at the origin.
PO_BAND_M = 5e-3
#: The window of the steady-state figures, s (the last half of §4.1's 20 s).
LAST_WINDOW_S = 10.0
#: Paper figure numbers of the continuous runs (§4.2): coordinates, control variables, inputs, contact forces.
PAPER_FIGS = {"law44_continuous": (10, 11, 12, 13), "law46_continuous": (14, 15, 16, 17)}


def sim_metrics(run: str, cols: Cols, status: Mapping[str, Any], parameters: Mapping[str, float]) -> dict[str, Any]:
    """§4.2's figures of one run: |p_O| final and over the last 10 s, when it stays below 5 mm, α_F tracking."""
    del run
    out: dict[str, Any] = dict.fromkeys(("pO_final_mm", "pO_max_last10_mm", "t_pO_below_5mm_s", "alphaF_rms_last10_m",
                                         "alphaF_max_last10_m", "alphaF_amp_ratio", "alphaF_phase_lag_deg"))
    if status.get("status") != "ok":
        return out
    t = cols["t"]
    pO = np.hypot(cols["x.p_Ox"], cols["x.p_Oy"])
    af, ref = cols["x.alpha_F"], cols["ref.alpha_F"]
    last = t >= t[-1] - LAST_WINDOW_S
    out["pO_final_mm"] = float(pO[-1] * 1e3)
    out["pO_max_last10_mm"] = float(pO[last].max() * 1e3)
    outside = np.nonzero(pO >= PO_BAND_M)[0]
    if outside.size == 0:
        out["t_pO_below_5mm_s"] = 0.0
    elif outside[-1] + 1 < t.size:
        out["t_pO_below_5mm_s"] = float(t[outside[-1] + 1])
    err = (af - ref)[last]
    out["alphaF_rms_last10_m"] = float(np.sqrt(np.mean(err**2)))
    out["alphaF_max_last10_m"] = float(np.abs(err).max())
    freq = parameters["ref_frequency"]
    _, amp_y, th_y = sinusoid_fit(t[last], af[last], freq)
    _, amp_r, th_r = sinusoid_fit(t[last], ref[last], freq)
    out["alphaF_amp_ratio"] = amp_y / amp_r
    out["alphaF_phase_lag_deg"] = wrap_deg(math.degrees(th_y - th_r))
    return out


def sim_figures(runs: Mapping[str, Cols], out: Path, parameters: Mapping[str, float]) -> list[Path]:
    """Copies of the generic time histories under the paper's figure numbers, the comparison, Fig. 18, a GIF."""
    paths = []
    for run, figs in PAPER_FIGS.items():
        if run not in runs:
            continue
        for kind, fig in zip(("coordinates", "state", "inputs", "contact_forces"), figs, strict=True):
            src = out / f"{run}_{kind}.png"
            if src.is_file():
                paths.append(Path(shutil.copyfile(src, out / f"fig{fig}_{run}_{kind}.png")))
    paths.append(tracking_comparison(runs, x_name="alpha_F", out=out))
    three = three_laws.figure(runs, out)  # issue 15: laws 44, 46, 46+FF
    if three is not None:
        paths.append(three)
    best = "law46_continuous"
    if best in runs and "q.p_Fx" in runs[best]:
        l_F, r_O = parameters["l_F"], parameters["r_O"]
        paths.append(snapshot_strip(runs[best], times=[0, 2, 4, 6, 8, 10, 12, 14, 16, 18], l_F=l_F, r_O=r_O,
                                    path=out / f"{best}_snapshots.png",
                                    title=f"{best}: snapshots (cf. seed 001 Fig. 18)"))
        paths.append(animation(runs[best], l_F=l_F, r_O=r_O, path=out / f"{best}.gif", title=best))
    return paths


def tracking_comparison(runs: Mapping[str, Cols], *, x_name: str, out: Path) -> Path:
    """α_F against its reference for every run, |p_O|, and each run's α_F minus its law's continuous run.

    The sampled runs of one law lie within a millimetre of its continuous run, so the third panel shows that
    difference; colour is the law, line style and markers the design variant (:func:`underact.sim.plots.run_styles`).
    """
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True,
                                     gridspec_kw={"height_ratios": (1.2, 1.0, 0.8)})
    first = next(iter(runs.values()))
    styles = run_styles(list(runs), points=len(first["t"]))
    a1.plot(first["t"], first[f"ref.{x_name}"], color="k", ls=(0, (1, 1)), lw=1.2, label="reference")
    for name, c in runs.items():
        st = styles[name]
        a1.plot(c["t"], c[f"x.{x_name}"], label=name, **st)
        a2.semilogy(c["t"], np.maximum(np.hypot(c["x.p_Ox"], c["x.p_Oy"]) * 1e3, 1e-3), **st)
        base = runs.get(name.rsplit("_", 1)[0] + "_continuous")
        if base is not None and not name.endswith("_continuous") and len(base["t"]) == len(c["t"]):
            a3.plot(c["t"], (c[f"x.{x_name}"] - base[f"x.{x_name}"]) * 1e3, **st)
    a2.axhline(PO_BAND_M * 1e3, color="k", lw=0.6, ls="--", label=f"{PO_BAND_M * 1e3:g} mm band")
    a1.set_ylabel(r"$\alpha_F$ [m]")
    a2.set_ylabel(r"$|p_O|$ [mm]")
    a3.set_ylabel(r"$\alpha_F$ − same law's continuous run [mm]", fontsize=8)
    a3.set_xlabel("t [s]")
    for a in (a1, a2, a3):
        a.grid(True, lw=0.3)
    a3.axhline(0.0, color="k", lw=0.5)
    fig.tight_layout(rect=(0, 0, 0.8, 1))
    h1, l1 = a1.get_legend_handles_labels()
    h2, l2 = a2.get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, loc="center left", bbox_to_anchor=(0.805, 0.55), fontsize=8, frameon=False)
    path = out / "tracking_comparison.png"
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _draw(ax: Axes, c: Cols, k: int, *, l_F: float, r_O: float) -> None:
    pFx, pFy, phF = c["q.p_Fx"][k], c["q.p_Fy"][k], c["q.phi_F"][k]
    pOx, pOy, phO = c["q.p_Ox"][k], c["q.p_Oy"][k], c["q.phi_O"][k]
    d = 0.5 * l_F * np.array([np.cos(phF), np.sin(phF)])
    ax.plot([pFx - d[0], pFx + d[0]], [pFy - d[1], pFy + d[1]], color="C0", lw=3, solid_capstyle="butt")
    ax.add_patch(plt.Circle((pOx, pOy), r_O, fill=False, color="C3", lw=1.5))
    ax.plot([pOx, pOx + r_O * np.cos(phO)], [pOy, pOy + r_O * np.sin(phO)], color="C3", lw=1)
    ax.plot(0.0, 0.0, "k+", ms=8)


def snapshot_strip(c: Cols, *, times: Sequence[float], l_F: float, r_O: float, path: Path, title: str,
                   per_row: int = 5) -> Path:
    """Beam and ball at several instants, in rows of ``per_row`` (cf. seed 001 Fig. 18); + marks the origin."""
    rows = -(-len(times) // per_row)
    fig, axes = plt.subplots(rows, per_row, figsize=(2.2 * per_row, 1.9 * rows + 0.4), sharex=True, sharey=True,
                             squeeze=False)
    t = c["t"]
    for ax in axes.flat[len(times):]:
        ax.set_visible(False)
    for ax, tk in zip(axes.flat, times, strict=False):
        k = int(np.argmin(np.abs(t - tk)))
        _draw(ax, c, k, l_F=l_F, r_O=r_O)
        ax.set_xlim(-0.32, 0.32)
        ax.set_ylim(-0.16, 0.14)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t[k]:.0f} s", fontsize=8)
        ax.tick_params(labelsize=6)
    for ax in axes[-1, :]:
        ax.set_xlabel("x [m]", fontsize=7)
    for ax in axes[:, 0]:
        ax.set_ylabel("y [m]", fontsize=7)
    fig.suptitle(title + "; + marks the origin", fontsize=9)
    fig.tight_layout()
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def animation(c: Cols, *, l_F: float, r_O: float, path: Path, fps: int = 10, title: str = "") -> Path:
    """A GIF of beam and ball (PillowWriter), ``fps`` frames per simulated second; + marks the origin."""
    t = c["t"]
    frames = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-9, 1.0 / fps))
    frames = frames[frames < t.size]
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.set_xlim(-0.4, 0.4)
    ax.set_ylim(-0.3, 0.25)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.plot(0.0, 0.0, "k+", ms=8)
    (beam,) = ax.plot([], [], color="C0", lw=3, solid_capstyle="butt")
    ball = plt.Circle((0.0, 0.0), r_O, fill=False, color="C3", lw=1.5)
    ax.add_patch(ball)
    (spoke,) = ax.plot([], [], color="C3", lw=1)
    label = ax.set_title("", fontsize=8)

    def draw(k: int) -> list[Artist]:
        pFx, pFy, phF = c["q.p_Fx"][k], c["q.p_Fy"][k], c["q.phi_F"][k]
        pOx, pOy, phO = c["q.p_Ox"][k], c["q.p_Oy"][k], c["q.phi_O"][k]
        d = 0.5 * l_F * np.array([np.cos(phF), np.sin(phF)])
        beam.set_data([pFx - d[0], pFx + d[0]], [pFy - d[1], pFy + d[1]])
        ball.center = (pOx, pOy)
        spoke.set_data([pOx, pOx + r_O * np.cos(phO)], [pOy, pOy + r_O * np.sin(phO)])
        label.set_text(f"{title}  t = {t[k]:5.1f} s")
        return [beam, ball, spoke, label]

    anim = FuncAnimation(fig, draw, frames=[int(k) for k in frames], blit=False)
    with fmt.bar(desc=f"GIF {path.name}", total=len(frames), unit="frame") as advance, \
            golden.atomic_path(path) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=70, progress_callback=lambda i, n: advance(1))
    plt.close(fig)
    return path
