"""Simulation of the ``oscillator`` kind: the model's scenarios on the compiled driver, and the model's studies.

Every scenario runs on the driver; the model's ``sim_studies`` plug-in (:data:`underact.derive.registry.HOOKS`) adds its
own runs, metrics, documents and figures.

The driver (``<p>_sim SCENARIO OUT.csv [KEY=VALUE ...]``, :mod:`underact.kinds.oscillator.emit`) logs one row per
control sample. Per scenario the generic metrics are: the status; for each coordinate no actuator drives, the
amplitude envelope at its turning points (largest, when, and the last one), the first times it reaches the
levels of :data:`REACH` (rad: 45°, 90°, over the top for an angle), and its full turns after the last of them;
the mean phase of the observer's x against the observed velocity and the ratio of the command's dominant
frequency to the coordinate's; the fraction of samples with the command at a limit; the energy at the start and
the end. ``simulate(name, scenario, overrides)`` — a scenario with further ``KEY=VALUE`` settings — is what the
model's plug-in receives to run its own variants.
"""

from __future__ import annotations

import json
import math
import subprocess
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import fmt, golden
from underact.derive import registry
from underact.sim import oscillation
from underact.sim.kinds import SimContext
from underact.sim.metrics import load_csv

#: Levels of |x| whose first crossing is reported (45°, 90°, 180° for an angle in rad).
REACH = (math.pi / 4, math.pi / 2, math.pi)


def _rnd(x: float | None, digits: int = 6) -> float | None:
    return None if x is None or not math.isfinite(x) else float(f"{x:.{digits}g}")


def execute(exe: Path, scenario: str, csv: Path | None, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run the driver once; its JSON status line (exit 0 ok, 3 diverged or a controller error; else it fails).

    ``overrides`` are further ``KEY=VALUE`` settings (a list value repeats the key: several impulses).
    """
    tokens = []
    for k, v in (overrides or {}).items():
        for item in (v if isinstance(v, (list, tuple)) else [v]):
            tokens.append(f"{k}={item!r}" if isinstance(item, float) else f"{k}={item}")
    args = [str(exe), scenario, str(csv) if csv else "-", *tokens]
    res = subprocess.run(args, capture_output=True, text=True, check=False)
    if res.returncode not in (0, 3):
        raise RuntimeError(f"{exe.name} {' '.join(args[1:])} {fmt.exit_status(res.returncode)}: "
                           f"{res.stdout.strip()} {res.stderr.strip()}")
    status: dict[str, Any] = json.loads(res.stdout.strip().splitlines()[-1])
    return status


def scenario_names(exe: Path) -> list[str]:
    """The scenarios compiled into the driver."""
    res = subprocess.run([str(exe), "list"], capture_output=True, text=True, check=True)
    names: list[str] = json.loads(res.stdout)["scenarios"]
    return names


def run_metrics(cols: dict[str, np.ndarray], status: dict[str, Any], design: dict[str, Any]) -> dict[str, Any]:
    """The generic figures of merit of one run (see the module docstring)."""
    names = design["names"]
    ctl = design["controller"]
    coord = ctl["command"]["coordinate"]
    n = len(names["state"]) // 2
    pos, vel = names["state"][:n], names["state"][n:]
    t = cols["t"]
    out: dict[str, Any] = {"status": status["status"], "t_end": status["t_end"], "samples": status["samples"]}
    if len(t) < 4:
        return out
    dt = float(t[1] - t[0])
    u = cols[f"u.{coord}"]
    lo, hi = ctl["command"]["limits"]
    out["command_at_limit_fraction"] = _rnd(float(np.mean((u <= lo) | (u >= hi))))
    out["energy_start"], out["energy_end"] = _rnd(float(cols["energy"][0])), _rnd(float(cols["energy"][-1]))
    observed = [k for k in ctl["observer"]["observe"]]
    coords: dict[str, Any] = {}
    for x_name, v_name in zip(pos, vel, strict=True):
        if x_name == coord:
            continue
        x, v = cols[f"x.{x_name}"], cols[f"x.{v_name}"]
        te, ae = oscillation.envelope(t, x, v, below=math.pi)
        reach = [oscillation.first_time(t, x, level) for level in REACH]
        last = next((r for r in reversed(reach) if r is not None), None)
        m: dict[str, Any] = {
            "amplitude_max": _rnd(float(ae.max())) if len(ae) else None,
            "t_amplitude_max": _rnd(float(te[np.argmax(ae)])) if len(ae) else None,
            "amplitude_last": _rnd(float(ae[-1])) if len(ae) else None,
            "t_reach": {f"{level:.6g}": _rnd(r) for level, r in zip(REACH, reach, strict=True)},
            "turns_after_last_reach": oscillation.revolutions(t, x, last, float(t[-1] - last)) if last else 0.0,
        }
        oscillating = t < (reach[-1] if reach[-1] is not None else t[-1] + 1)
        if oscillating.sum() > 16:
            m["frequency_ratio_command_to_coordinate"] = _rnd(
                oscillation.dominant_freq(u[oscillating], dt) / oscillation.dominant_freq(x[oscillating], dt))
            if v_name in observed:
                m["phase_observer_x_vs_velocity_deg"] = _rnd(oscillation.phase_deg(cols["obs.x"][oscillating],
                                                                                   v[oscillating]))
        coords[x_name] = m
    out["coordinates"] = coords
    return out


def _simulate(ctx: SimContext) -> Any:
    def simulate(name: str | None, scenario: str, overrides: Mapping[str, Any] | None = None) -> dict[str, np.ndarray]:
        """Run ``scenario`` with ``overrides``; its columns (kept as ``<name>.csv`` when a name is given)."""
        if name is not None:
            csv = ctx.out / f"{name}.csv"
            execute(ctx.exe, scenario, csv, overrides)
            return load_csv(csv)
        with tempfile.TemporaryDirectory() as tmp:
            csv = Path(tmp) / "run.csv"
            execute(ctx.exe, scenario, csv, overrides)
            return load_csv(csv)

    return simulate


def run_document(ctx: SimContext) -> dict[str, Any]:
    """metrics.json's part from this kind: ``runs`` (generic, per run) and the model's study entries."""
    design = ctx.design.doc
    data: dict[str, dict[str, np.ndarray]] = {}
    runs: dict[str, Any] = {}
    for name in scenario_names(ctx.exe):
        csv = ctx.out / f"{name}.csv"
        status = execute(ctx.exe, name, csv)
        data[name] = load_csv(csv)
        runs[name] = run_metrics(data[name], status, design) | {"scenario": name}
        print(f"  {name:24s} {status['status']:10s} t_end = {fmt.seconds(status['t_end'])}", flush=True)
    doc: dict[str, Any] = {}
    studies = registry.hook(ctx.model.name, "sim_studies") if ctx.model.name in registry.available() else None
    if studies is not None:
        res = studies(simulate=_simulate(ctx), runs=data, design=design, out=ctx.out, figures=ctx.figures)
        for name, cols in res.get("runs", {}).items():
            dt = float(cols["t"][1] - cols["t"][0]) if len(cols["t"]) > 1 else 0.0
            end = {"status": "ok", "t_end": _rnd(float(cols["t"][-1]) + dt, 12), "samples": len(cols["t"])}
            runs[name] = run_metrics(cols, end, design) | {"scenario": "model study"}
        for fname, d in res.get("documents", {}).items():
            golden.write_atomic(ctx.out / fname, json.dumps(d, indent=1, sort_keys=True, allow_nan=False) + "\n")
        doc |= res.get("metrics", {})
    return {"runs": runs} | doc


def run(ctx: SimContext) -> dict[str, Any]:
    """metrics.json's ``runs`` (see :func:`run_document` for the whole part this kind writes)."""
    runs: dict[str, Any] = run_document(ctx)["runs"]
    return runs
