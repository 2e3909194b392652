"""The generic figures of a sweep: outcome rates against each swept quantity, and the output errors' spread."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from underact.base import golden
from underact.sweep.report import Swept  # noqa: E402


def outcomes(name: str, doc: Mapping[str, Any], swept: Sequence[Swept], out: Path) -> Path | None:
    """Success, contact-loss and divergence rates per bin of each swept quantity, one panel each."""
    if not swept:
        return None
    n = len(swept)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.8 * rows), squeeze=False, sharey=True)
    for ax, s in zip(axes.flat, swept, strict=False):
        bins = doc["by_quantity"][s.column]["bins"]
        x = np.arange(len(bins))
        for key, label, style in (("success_rate", "success", "o-"), ("contact_lost_rate", "contact lost", "s--"),
                                  ("diverged_rate", "diverged", "^:")):
            y = [np.nan if b[key] is None else 100 * b[key] for b in bins]
            ax.plot(x, y, style, label=label, markersize=4)
        ax.set_xticks(x, [b["bin"].replace(" × nominal", "") for b in bins], rotation=30, fontsize=6, ha="right")
        unit = "× nominal" if s.nominal else s.unit
        ax.set_xlabel(f"{s.label} [{unit}]" if unit else s.label, fontsize=8)
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("runs [%]", fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    top = 1 - 0.45 / fig.get_figheight()  # title and legend in the top 0.45 inch, above every panel
    fig.tight_layout(rect=(0, 0, 1, top))
    fig.suptitle(f"{name}: outcomes per swept quantity", fontsize=9, y=1 - 0.05 / fig.get_figheight(), va="top")
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1 - 0.22 / fig.get_figheight()))
    path = out / f"{name}_outcomes.png"
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def errors(name: str, rows: Sequence[Mapping[str, Any]], outputs: Sequence[str], units: Mapping[str, str],
           success: Mapping[str, float], out: Path) -> Path | None:
    """Histogram of each output's max |y − r| over the last 10 % of the finished runs, with its tolerance."""
    data = {o: np.array([abs(float(r[k])) for r in rows if (k := f"m.outputs.{o}.max_error_last_10pct") in r
                         and r[k] is not None]) for o in outputs}
    data = {o: v[v > 0] for o, v in data.items() if v.size}
    if not data:
        return None
    fig, axes = plt.subplots(1, len(data), figsize=(3.6 * len(data), 2.9), squeeze=False)
    for ax, (o, v) in zip(axes[0], data.items(), strict=True):
        hi = max(float(v.max()), success.get(o, 0.0), float(v.min()) * 1.01)
        wide = hi / float(v.min()) > 30  # more than ~1.5 decades: a log axis
        edges = (np.logspace(math.log10(v.min()), math.log10(hi), 30) if wide
                 else np.linspace(0.0, hi * 1.02, 30))
        counts, _, _ = ax.hist(v, bins=edges, color="tab:blue", alpha=0.8, label=f"{v.size} finished runs")
        ax.set_ylim(0, 1.45 * float(np.max(counts)))  # headroom: the legend sits above the bars
        if o in success:
            ax.axvline(success[o], color="tab:red", ls="--", label=f"tolerance {success[o]:.4g}")
        if wide:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())  # minor labels collide on a short log axis
        unit = units.get(o, "")
        ax.set_xlabel(f"max |{o} − r| last 10 % [{unit}]" if unit else f"max |{o} − r| last 10 %", fontsize=8)
        ax.set_ylabel("runs", fontsize=8)
        ax.legend(fontsize=7, loc="upper left", framealpha=0.9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{name}: output errors", fontsize=9)
    fig.tight_layout()
    path = out / f"{name}_errors.png"
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
