"""Generic figures of the closed-loop runs of any model: time histories of one run, and every run's outputs.

Per run: the generalised coordinates (constrained models), the reduced state with the desired state dotted, the
inputs, and the contact force of a model that declares a contact frame. Across runs: each output against its
reference. A model's paper figures are its own plug-in (derive.registry.hook ``sim_figures``).

Every axis names its quantity and unit (the units synth infers, :mod:`underact.derive.units`); legends sit outside the
axes; runs that differ only in the design variant (and may lie on top of each other) share the law's colour but
differ in line style and in markers placed at staggered times (:func:`run_styles`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from underact.base import golden

Cols = Mapping[str, np.ndarray]

#: Colours of the laws, line styles and markers of the design variants (in order of first appearance).
LAW_COLOURS = ("C0", "C3", "C2", "C4", "C1", "C5", "C6", "C8")
VARIANT_STYLES = (("-", None), ("--", "o"), (":", "s"), ("-.", "^"), ((0, (5, 1, 1, 1)), "v"), ((0, (1, 3)), "D"))
MARKERS_PER_CURVE = 12


def _law_and_variant(run: str) -> tuple[str, str]:
    """``law44_Ts0.02`` → (``law44``, ``Ts0.02``); a run name without a variant is its own law."""
    for sep in ("_continuous", "_Ts"):
        i = run.rfind(sep)
        if i > 0:
            return run[:i], run[i + 1:]
    return run, ""


def run_styles(runs: Sequence[str], *, points: int = 1000) -> dict[str, dict[str, object]]:
    """Matplotlib keyword arguments per run: colour by law, line style and staggered markers by design variant."""
    laws: list[str] = []
    variants: list[str] = []
    for r in runs:
        law, var = _law_and_variant(r)
        laws += [law] if law not in laws else []
        variants += [var] if var not in variants else []
    every = max(1, points // MARKERS_PER_CURVE)
    out: dict[str, dict[str, object]] = {}
    for r in runs:
        law, var = _law_and_variant(r)
        j = variants.index(var)
        ls, marker = VARIANT_STYLES[j % len(VARIANT_STYLES)]
        style: dict[str, object] = {"color": LAW_COLOURS[laws.index(law) % len(LAW_COLOURS)], "ls": ls,
                                    "lw": 1.6 if j == 0 else 1.1}
        if marker is not None:
            style |= {"marker": marker, "ms": 4, "mfc": "none",
                      "markevery": (int(every * j / max(1, len(variants))), every)}
        out[r] = style
    return out


def label(name: str, unit: str) -> str:
    """An axis label: the name and its unit in brackets (``[1]`` for a pure number, nothing if unknown)."""
    return f"{name} [{unit}]" if unit and unit != "?" else name


def _grid(cols: Cols, names: Sequence[str], prefix: str, title: str, path: Path, *, units: Mapping[str, str],
          ref_prefix: str | None = None) -> Path:
    t = cols["t"]
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.5 * n + 0.7), sharex=True, squeeze=False)
    desired = False
    for ax, name in zip(axes[:, 0], names, strict=True):
        ax.plot(t, cols[f"{prefix}.{name}"], lw=1.2, color="C0", label="simulated")
        if ref_prefix is not None and f"{ref_prefix}.{name}" in cols:
            ax.plot(t, cols[f"{ref_prefix}.{name}"], "r:", lw=1.2, label="desired")
            desired = True
        ax.set_ylabel(label(name, units.get(name, "")), fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title + (" (desired state dotted)" if desired else ""), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / fig.get_figheight()))
    if desired:
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="upper right", fontsize=7, ncol=2, frameon=False)
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def run_figures(cols: Cols, *, run: str, q_names: Sequence[str] | None, x_names: Sequence[str],
                u_names: Sequence[str], frame: str | None, out: Path,
                units: Mapping[str, str] | None = None) -> list[Path]:
    """The time-history figures of one run.

    ``<run>_coordinates`` (if ``q_names``), ``_state``, ``_inputs``, ``_contact_forces`` (if ``frame``).
    """
    units = units or {}
    paths = []
    if q_names:
        paths.append(_grid(cols, q_names, "q", f"{run}: generalised coordinates", out / f"{run}_coordinates.png",
                           units=units))
    paths.append(_grid(cols, x_names, "x", f"{run}: reduced state", out / f"{run}_state.png",
                       units=units, ref_prefix="ref"))
    paths.append(_grid(cols, u_names, "u", f"{run}: inputs", out / f"{run}_inputs.png", units=units))
    if frame is not None:
        t = cols["t"]
        fig, axes = plt.subplots(2, 1, figsize=(7, 3.8), sharex=True)
        for ax, i, lab in zip(axes, (0, 1), ("tangential force [N]", "normal force [N]"), strict=True):
            ax.plot(t, cols[f"f.{frame}.{i}"], lw=1.2)
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_ylabel(lab)
            ax.grid(True, lw=0.3)
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"{run}: constraint force in frame '{frame}'", fontsize=10)
        fig.tight_layout()
        path = out / f"{run}_contact_forces.png"
        golden.save_figure(fig, path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def outputs_figure(runs: Mapping[str, Mapping[str, np.ndarray]], refs: Mapping[str, Mapping[str, np.ndarray]],
                   times: Mapping[str, np.ndarray], out: Path, *, units: Mapping[str, str]) -> Path:
    """Every output of every run against its reference (first run's, dotted): ``outputs.png``."""
    names = list(next(iter(runs.values())))
    fig, axes = plt.subplots(len(names), 1, figsize=(9.5, 1.9 * len(names) + 0.8), sharex=True, squeeze=False)
    first = next(iter(runs))
    styles = run_styles(list(runs), points=len(times[first]))
    for ax, name in zip(axes[:, 0], names, strict=True):
        for run, ys in runs.items():
            ax.plot(times[run], ys[name], label=run, **styles[run])
        ax.plot(times[first], refs[first][name], color="k", ls=(0, (1, 1)), lw=1.0, label="reference")
        ax.set_ylabel(label(name, units.get(name, "")), fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout(rect=(0, 0, 0.76, 1))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(0.765, 0.5), fontsize=7, frameon=False)
    path = out / "outputs.png"
    golden.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
