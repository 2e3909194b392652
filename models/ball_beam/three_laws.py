"""Beyond seed 001 (issue 15): laws 44, 46 and 46+FF side by side, continuous and at the slowest sample time.

A figure of the sim stage's ball–beam plug-in (``paper.sim_figures`` calls :func:`figure`): the α_F tracking error,
|p_O| (log scale) and φ_F against the consistent φ_F,d of the periodic stable inversion, for each law. Drawn
from the runs ``make sim`` made; a run that is missing is left out.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from underact import golden

Cols = Mapping[str, np.ndarray]

#: The laws compared, by run-name stem, with their labels.
LAWS = (("law44", "law 44"), ("law46", "law 46"), ("law46ff", "law 46+FF"))


def figure(runs: Mapping[str, Cols], out: Path) -> Path | None:
    """``three_laws.png``: per law (continuous solid, slowest sampled design dashed) α_F − r, |p_O| and φ_F."""
    variants = sorted((m.group(1) for m in map(re.compile(r"law46ff_(Ts[0-9.]+)").fullmatch, runs) if m),
                      key=lambda v: float(v[2:]))
    shown = ["continuous"] + variants[-1:]
    if not any(f"{stem}_{v}" in runs for stem, _ in LAWS for v in shown):
        return None
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for i, (stem, label) in enumerate(LAWS):
        for v, ls in zip(shown, ("-", "--"), strict=False):
            c = runs.get(f"{stem}_{v}")
            if c is None:
                continue
            kw = {"color": f"C{i}", "ls": ls, "lw": 1.0, "label": f"{label}, {v}"}
            a1.plot(c["t"], (c["x.alpha_F"] - c["ref.alpha_F"]) * 1e3, **kw)
            a2.semilogy(c["t"], np.maximum(np.hypot(c["x.p_Ox"], c["x.p_Oy"]) * 1e3, 1e-4), **kw)
            a3.plot(c["t"], np.degrees(c["x.phi_F"]), **kw)
    a1.set_ylabel(r"$\alpha_F - r$ [mm]")
    a1.set_ylim(-30, 30)
    a2.set_ylabel(r"$|p_O|$ [mm] (floor $10^{-4}$)")
    a2.axhline(0.05, color="k", lw=0.5, ls=":")
    a3.set_ylabel(r"$\phi_F$ [deg]")
    a3.set_xlabel("t [s]")
    a1.legend(fontsize=7, ncol=3, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    for a in (a1, a2, a3):
        a.grid(True, lw=0.3)
    fig.suptitle("laws 44, 46, 46+FF on the full plant (dotted: the 0.05 mm target)", fontsize=9)
    fig.tight_layout()
    path = out / "three_laws.png"
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
