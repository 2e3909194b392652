"""Simulation of the state-feedback kinds (``lq_servo``, ``lqr``): every law × design × scenario on the C driver.

Run names: ``<law>_<variant>`` (``law44_continuous``, ``lqr_Ts0.01``), prefixed by the scenario's name when the
model declares more than one. Each run writes ``<run>.csv``; the metrics are :mod:`underact.sim.metrics`' generic ones
plus the model's own (its ``sim_metrics`` plug-in), the figures the generic ones plus its ``sim_figures``.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import fmt, kinds
from underact.derive import registry
from underact.derive import units as synth_units
from underact.sim import metrics as sim_metrics
from underact.sim import plots
from underact.sim.kinds import SimContext


@dataclass(frozen=True)
class Run:
    """One closed-loop run of the driver."""

    name: str
    law: str
    variant: str
    plant: str
    scenario: str


#: lq_servo's law 46+FF (a design with ``feedforward``), and the two other holds of u_ff measured beside it on the
#: sampled designs (the continuous design has no hold: they would repeat 46+FF).
FF_LAWS = ("46+FF",)
FF_HOLD_LAWS = ("46+FF:tk", "46+FF:mid")


def run_name(law: str) -> str:
    """``44`` → ``law44``, ``46+FF:tk`` → ``law46ff_tk``, ``lqr`` → ``lqr``."""
    return f"law{law.lower().replace('+', '').replace(':', '_')}" if law[:1].isdigit() else law


def plan(kind: str, variants: list[str], scenarios: list[str], *, plant: str,
         feedforward: bool = False) -> list[Run]:
    """Every law of the kind with every design, for every scenario."""
    runs = []
    for sc in scenarios:
        stem = f"{sc}_" if len(scenarios) > 1 else ""
        for law in tuple(n for n, _ in kinds.get(kind).laws) + (FF_LAWS if feedforward else ()):
            runs += [Run(f"{stem}{run_name(law)}_{v}", law, v, plant, sc) for v in variants]
        for law in FF_HOLD_LAWS if feedforward else ():
            runs += [Run(f"{stem}{run_name(law)}_{v}", law, v, plant, sc) for v in variants if v != "continuous"]
    return runs


def execute(exe: Path, run: Run, csv: Path | None, *, log_every: int = 1, disturbance: tuple[float, ...] = (),
            sample_time: float = 0.0, monitor_every: int = 1, integrator: str = "rk4") -> dict[str, Any]:
    """Run the driver once; its JSON status line (exit 0 ok, 3 contact lost or diverged; anything else fails).

    ``integrator`` is the driver's INTEGRATOR argument: "rk4" (the scenario's fixed step),
    "dopri5[:RTOL[:ATOL]]" or "dop853[:RTOL[:ATOL]]" (adaptive, ``<p>_sim_run_stream``).
    """
    args = [str(exe), run.plant, run.law, run.variant, str(csv) if csv else "-", str(log_every),
            ",".join(repr(float(d)) for d in disturbance) or "0", repr(float(sample_time)), str(int(monitor_every)),
            run.scenario, integrator]
    res = subprocess.run(args, capture_output=True, text=True, check=False)
    if res.returncode not in (0, 3):
        raise RuntimeError(f"{exe.name} {' '.join(args[1:])} {fmt.exit_status(res.returncode)}: "
                           f"{res.stderr.strip() or res.stdout.strip()}")
    status: dict[str, Any] = json.loads(res.stdout.strip().splitlines()[-1])
    return status


def run(ctx: SimContext) -> dict[str, Any]:
    """All runs of one model; the ``runs`` part of metrics.json (and the figures, unless disabled)."""
    m, d, spec = ctx.model, ctx.design, ctx.spec
    state = [*m.x, *m.xd]
    runs = plan(d.kind, [g.label for g in d.variants], [s.name for s in spec.scenarios], plant=ctx.plant,
                feedforward="feedforward" in d.doc)
    params = {p.name: p.numeric for p in m.parameters} | {s.name: v for s, v, *_ in spec.reference_parameters}
    extra_metrics = registry.hook(m.name, "sim_metrics")
    out: dict[str, Any] = {}
    data: dict[str, dict[str, np.ndarray]] = {}
    for r in runs:
        csv = ctx.out / f"{r.name}.csv"
        status = execute(ctx.exe, r, csv, log_every=ctx.log_every)
        cols = sim_metrics.load_csv(csv)
        data[r.name] = cols
        met = sim_metrics.run_metrics(cols, status, outputs=m.outputs, state=state, x_eq=list(d.x_op),
                                      reference_frequency=spec.reference_frequency_hz, kept=d.kept)
        met |= {"law": r.law, "variant": r.variant, "scenario": r.scenario, "steps": status["steps"]}
        if extra_metrics is not None:
            met["paper"] = extra_metrics(r.name, cols, status, params)
        out[r.name] = met
        dev = met["final_state_deviation_max"]
        print(f"  {r.name:24s} {status['status']:12s} final |x - x_eq|max = {fmt.number(dev)}", flush=True)
    if ctx.figures:
        inferred = synth_units.infer(m.doc)
        units = {n: inferred.of(n) for n in (*inferred.state, *inferred.inputs, *inferred.outputs,
                                              *inferred.coordinates)}
        q_names = [s.name for s in m.q] if spec.constrained else None
        for name, cols in fmt.progress(data.items(), desc=f"figures {m.name}", total=len(data), unit="run"):
            plots.run_figures(cols, run=name, q_names=q_names, x_names=[s.name for s in state],
                              u_names=[s.name for s in m.u], frame=spec.contact_frame if spec.constrained else None,
                              out=ctx.out, units=units)
        ys = {k: sim_metrics.output_values(c, m.outputs, state, {s.name: f"x.{s.name}" for s in state})
              for k, c in data.items()}
        if all(f"ref.{s.name}" in next(iter(data.values())) for s in state):
            refs = {k: sim_metrics.output_values(c, m.outputs, state, {s.name: f"ref.{s.name}" for s in state})
                    for k, c in data.items()}
        else:
            refs = {k: {n: np.full_like(c["t"], float(e.subs(dict(zip(state, d.x_op, strict=True)))))
                        for n, e in m.outputs} for k, c in data.items()}
        if m.outputs:
            plots.outputs_figure(ys, refs, {k: c["t"] for k, c in data.items()}, ctx.out, units=units)
        figs = registry.hook(m.name, "sim_figures")
        if figs is not None:
            figs(data, ctx.out, params)
    return out
