"""Which integrator a sweep should use: RK4 (the sweep's loop) against DOPRI5 and DOP853 on the same runs.

``python -m underact.bench.sweep_integrators [--runs N] [--sweep NAME] MODEL`` draws the first N runs (default 60) of
the
model's first state-feedback sweep (or the one named), builds them as ``make sweep`` does (the same cases, the
per-Ts designs, one :class:`underact.sweep.backend.StateFeedbackJob`) and runs them in this process through
:func:`sweep.backend.run`: once with the job's RK4 at the scenario's step, then with each adaptive integrator at
each tolerance of :data:`TOLERANCES` (atol = rtol · 1e-3), the check points every step by dense output. Per
setting it prints the time (best of two), whether every run ends with the RK4 run's status, the largest
difference of the output-error metrics (final, max and RMS of r − y over the last tenth) over the runs that
finish, the largest difference of the contact extremes (least normal force, friction ratio), and the largest
difference of the stop time of the runs that lose contact or diverge. Prints one JSON document.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import kinds, project
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.errors import CodegenError
from underact.codegen.spec import spec_of
from underact.derive import spec_json
from underact.sweep import backend, sample, stage
from underact.sweep.errors import SweepError

TOLERANCES = (1e-5, 1e-6, 1e-8)


def _metrics(o: backend.Outcome) -> np.ndarray:
    return np.array([v if v is not None else np.nan for d in o.outputs.values() for v in d.values()], dtype=float)


def _contact(o: backend.Outcome) -> np.ndarray:
    return np.array([o.status.get("fn_min") or np.nan, o.status.get("mu_required") or np.nan], dtype=float)


def _dev(a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> float:
    d = [float(np.nanmax(np.abs(x - y))) for x, y in zip(a, b, strict=True) if np.isfinite(x - y).any()]
    return max(d, default=0.0)


def compare(name: str, *, runs: int, only: str | None, generated: Path, work: Path) -> dict[str, Any]:
    """The comparison document for the model's sweep (see the module docstring)."""
    folder = generated / name
    model = load_model(folder / "model.json")
    design = load_design_for(folder / "design.json", model)
    if not kinds.get(design.kind).state_feedback:
        raise SweepError(f"{name}'s controller kind {design.kind!r} does not run on the batch backend; name a "
                         "state-feedback model")
    spec = spec_of(model)
    sw = stage.sweeps_to_run(name, generated, only)[0]
    sc = {s.name: s for s in spec.scenarios}[sw.scenario] if sw.scenario else spec.scenarios[0]
    if sw.duration is not None:
        sc = dataclasses.replace(sc, duration=float(sw.duration))
    ctl = spec_json.read_controller(model.doc, {s.name: s for s in (*model.x, *model.xd)})
    plan = sample.SweepPlan(sweep=sw, model=model, scenario=sc.name, x0=sc.x0,
                            options=dict(ctl.options) if ctl is not None else {})
    cases = sample.cases(plan, runs)
    bdir = stage._build(name, folder / "c", work)
    job, _ = stage._state_feedback_job(sw, model, design, spec, sc, cases, bdir / f"lib{name}.so",
                                       folder / "model.json")

    def timed(j: backend.StateFeedbackJob) -> tuple[list[backend.Outcome], float]:
        best, out = float("inf"), []
        for _ in range(2):
            t0 = time.perf_counter()
            out = backend.run(j, cases)
            best = min(best, time.perf_counter() - t0)
        return out, best

    base, t_rk4 = timed(job)
    ok = [o.status["status"] == "ok" for o in base]
    rows: list[dict[str, Any]] = [{"integrator": "rk4", "setting": f"h={job.step:g}", "seconds": t_rk4}]
    for integ in ("dopri5", "dop853"):
        for rtol in TOLERANCES:
            out, t = timed(dataclasses.replace(job, integrator=integ, rtol=rtol, atol=rtol * 1e-3))
            keep = [i for i, f in enumerate(ok) if f]
            stopped = [i for i, f in enumerate(ok) if not f]
            rows.append({
                "integrator": integ, "setting": f"rtol={rtol:g}", "seconds": t, "vs_rk4": t / t_rk4,
                "same_status": all(a.status["status"] == b.status["status"] for a, b in zip(base, out, strict=True)),
                "output_metrics_max_dev": _dev([_metrics(base[i]) for i in keep], [_metrics(out[i]) for i in keep]),
                "contact_extremes_max_dev": _dev([_contact(base[i]) for i in keep], [_contact(out[i]) for i in keep]),
                "stop_time_max_dev": max((abs(base[i].status["t_end"] - out[i].status["t_end"]) for i in stopped),
                                         default=0.0)})
    return {"model": name, "sweep": sw.name, "runs": runs, "step_s": job.step, "rows": rows,
            "statuses": sorted({o.status["status"] for o in base})}


def main(argv: list[str] | None = None) -> int:
    """Print the comparison as JSON."""
    ap = argparse.ArgumentParser(prog="python -m underact.bench.sweep_integrators", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("--runs", type=int, default=60)
    ap.add_argument("--sweep", default=None)
    args = ap.parse_args(argv)
    if args.runs < 1:
        print(f"error: --runs must be at least 1, not {args.runs}", file=sys.stderr)
        return 2
    try:
        with tempfile.TemporaryDirectory() as tmp:
            doc = compare(args.model, runs=args.runs, only=args.sweep, generated=project.generated(), work=Path(tmp))
    except (SweepError, CodegenError, FileNotFoundError) as e:
        print(f"error: bench.sweep_integrators: {e}", file=sys.stderr)
        return 2
    print(json.dumps(doc, indent=1, sort_keys=True, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
