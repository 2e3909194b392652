"""The summary of a sweep's results: outcome counts, output errors, outcomes against each swept quantity.

Every run is counted: finished (``ok``), ``contact_lost``, ``diverged`` or another status; success is a finished
run within the sweep's tolerances. Output errors are over the finished runs: the median, 95th percentile and
worst of max |y − r| over the last 10 % of each run. Each swept quantity is split into bins (one per value of a
Choice, otherwise :data:`BINS` equal-width bins over the drawn range) with the outcome rates in each; the
quantity whose bins' contact-loss (or divergence) rates differ most is named in the findings. Numbers are
printed to 4 significant digits with their units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from underact.base import text

#: Equal-width bins of a continuously drawn quantity.
BINS = 4


@dataclass(frozen=True)
class Swept:
    """A column the sweep draws: its name, axis label, unit, and the nominal it is shown relative to (or None)."""

    column: str
    label: str
    unit: str
    nominal: float | None
    discrete: bool


def g4(v: float | None, unit: str = "") -> str:
    """4 significant digits with the unit; a dash for nothing."""
    if v is None or not math.isfinite(v):
        return "—"
    return f"{v:.4g}{' ' + unit if unit else ''}"


def pct(n: int, total: int) -> str:
    """A share in per cent, 4 significant digits."""
    return "—" if total == 0 else f"{100.0 * n / total:.4g} %"


def _bins(values: np.ndarray, s: Swept) -> list[tuple[str, np.ndarray]]:
    scale = s.nominal if s.nominal else 1.0
    show = values / scale
    what = " × nominal" if s.nominal else (f" {s.unit}" if s.unit else "")
    if s.discrete:
        return [(f"{v:.4g}{what}", show == v) for v in sorted(set(show.tolist()))]
    lo, hi = float(show.min()), float(show.max())
    edges = np.linspace(lo, hi, BINS + 1)
    out = []
    for i in range(BINS):
        m = (show >= edges[i]) & ((show < edges[i + 1]) if i < BINS - 1 else (show <= edges[i + 1]))
        out.append((f"[{edges[i]:.4g}, {edges[i + 1]:.4g}]{what}", m))
    return out


def summarise(rows: Sequence[Mapping[str, Any]], *, swept: Sequence[Swept], outputs: Sequence[str],
              units: Mapping[str, str], success: Mapping[str, float]) -> dict[str, Any]:
    """The summary document (JSON-able)."""
    n = len(rows)
    status = [str(r["status"]) for r in rows]
    counts = {s: status.count(s) for s in sorted(set(status))}
    ok = np.array([s == "ok" for s in status])
    succ = np.array([bool(r["success"]) for r in rows])
    lost = np.array([bool(r["contact_lost"]) for r in rows])
    div = np.array([bool(r["diverged"]) for r in rows])
    doc: dict[str, Any] = {"runs": n, "status": counts, "success": int(succ.sum()), "contact_lost": int(lost.sum()),
                           "diverged": int(div.sum()), "finished": int(ok.sum())}
    errs: dict[str, Any] = {}
    for o in outputs:
        vals = np.array([abs(float(r[k])) for r in rows
                         if (k := f"m.outputs.{o}.max_error_last_10pct") in r and r[k] is not None])
        rms = np.array([float(r[k]) for r in rows
                        if (k := f"m.outputs.{o}.rms_error_last_10pct") in r and r[k] is not None])
        errs[o] = {"unit": units.get(o, ""), "finished_runs": int(vals.size), "tolerance": success.get(o),
                   "max_error_last_10pct": {"median": float(np.median(vals)) if vals.size else None,
                                            "p95": float(np.percentile(vals, 95)) if vals.size else None,
                                            "worst": float(vals.max()) if vals.size else None},
                   "rms_error_last_10pct_median": float(np.median(rms)) if rms.size else None}
    doc["outputs"] = errs
    by: dict[str, Any] = {}
    for s in swept:
        v = np.array([float(r[s.column]) for r in rows])
        bins = []
        for label, m in _bins(v, s):
            cnt = int(m.sum())
            bins.append({"bin": label, "runs": cnt, "success_rate": float(succ[m].mean()) if cnt else None,
                         "contact_lost_rate": float(lost[m].mean()) if cnt else None,
                         "diverged_rate": float(div[m].mean()) if cnt else None})
        by[s.column] = {"label": s.label, "unit": s.unit, "relative_to_nominal": s.nominal, "bins": bins}
    doc["by_quantity"] = by
    doc["findings"] = _findings(by)
    return doc


def _findings(by: Mapping[str, Any]) -> list[str]:
    out = []
    for what, key in (("contact loss", "contact_lost_rate"), ("divergence", "diverged_rate"),
                      ("failure", "success_rate")):
        spread = []
        for col, d in by.items():
            rates = [(b[key], b["bin"]) for b in d["bins"] if b[key] is not None]
            if len(rates) > 1:
                lo, hi = min(rates), max(rates)
                spread.append((hi[0] - lo[0], col, d["label"], lo, hi))
        if not spread:
            continue
        top = max(spread)
        if top[0] <= 0:
            out.append(f"no swept quantity changes the {what} rate")
            continue
        _, _, label, lo, hi = top
        if key == "success_rate":
            out.append(f"success depends most on {label}: {100 * lo[0]:.4g} % at {lo[1]}, {100 * hi[0]:.4g} % at "
                       f"{hi[1]}")
        else:
            out.append(f"{what} depends most on {label}: {100 * hi[0]:.4g} % of the runs at {hi[1]}, "
                       f"{100 * lo[0]:.4g} % at {lo[1]}")
    return out


def markdown(title: str, description: str, doc: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """The summary as markdown."""
    n = doc["runs"]
    w = meta.get("workers", "?")
    on = w if isinstance(w, str) else f"{w} workers"
    lines = [f"# Sweep {text.markdown(title)}", "", text.markdown(description), "",
             f"model.json sha256 `{meta['model_sha256']}`, design.json sha256 `{meta['design_sha256']}`, "
             f"sampled designs sha256 `{meta.get('designs_sha256', '—')}`; {n} runs, seed {meta['seed']}; "
             f"{meta.get('wall_s', 0):.4g} s wall on {on} "
             f"({meta.get('runs_per_s', 0):.4g} runs/s, backend {meta.get('backend', '?')}).", "",
             "| outcome | runs | share |", "|---|---|---|",
             f"| success | {doc['success']} | {pct(doc['success'], n)} |",
             f"| finished | {doc['finished']} | {pct(doc['finished'], n)} |",
             f"| contact lost | {doc['contact_lost']} | {pct(doc['contact_lost'], n)} |",
             f"| diverged | {doc['diverged']} | {pct(doc['diverged'], n)} |"]
    others = {k: v for k, v in doc["status"].items() if k not in ("ok", "contact_lost", "diverged")}
    lines += [f"| {k} | {v} | {pct(v, n)} |" for k, v in others.items()]
    if doc["outputs"]:
        lines += ["", "Output errors over the finished runs, max |y − r| over the last 10 % of each run:", "",
                  "| output | median | 95th percentile | worst | success tolerance | median RMS (last 10 %) |",
                  "|---|---|---|---|---|---|"]
        for o, e in doc["outputs"].items():
            u, m = e["unit"], e["max_error_last_10pct"]
            lines.append(f"| {o} | {g4(m['median'], u)} | {g4(m['p95'], u)} | {g4(m['worst'], u)} | "
                         f"{g4(e['tolerance'], u)} | {g4(e['rms_error_last_10pct_median'], u)} |")
    if doc["by_quantity"]:
        lines += ["", "| swept quantity | bin | runs | success | contact lost | diverged |",
                  "|---|---|---|---|---|---|"]
        for d in doc["by_quantity"].values():
            for b in d["bins"]:
                r = [g4(None if b[k] is None else 100 * b[k], "%") for k in
                     ("success_rate", "contact_lost_rate", "diverged_rate")]
                lines.append(f"| {d['label']} | {b['bin']} | {b['runs']} | {' | '.join(r)} |")
    if doc["findings"]:
        lines += ["", "Findings:", "", *(f"- {f}" for f in doc["findings"])]
    return "\n".join(lines) + "\n"


def console(title: str, doc: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """A few lines for the terminal."""
    n = doc["runs"]
    on = meta["workers"] if isinstance(meta["workers"], str) else f"{meta['workers']} workers"
    head = (f"sweep {title}: {n} runs in {meta['wall_s']:.4g} s ({meta['runs_per_s']:.4g} runs/s, "
            f"{on}): success {pct(doc['success'], n)}, contact lost {doc['contact_lost']}, "
            f"diverged {doc['diverged']}, finished {doc['finished']}")
    lines = [head]
    for o, e in doc["outputs"].items():
        m = e["max_error_last_10pct"]
        if not e["finished_runs"]:
            continue
        lines.append(f"  {o}: max |error| last 10 %: median {g4(m['median'], e['unit'])}, 95 % "
                     f"{g4(m['p95'], e['unit'])}, worst {g4(m['worst'], e['unit'])}")
    lines += [f"  {f}" for f in doc["findings"]]
    return "\n".join(lines)
