"""Sweep throughput: ``sweep_runs_per_s`` and ``sweep_scaling_2_workers`` into build/bench/bench.json.

``underact bench`` measures it (``--sweep-runs N``, default 2000) beside the other sections;
``python -m underact.bench.sweep
[--runs N] [MODEL…]`` alone (default: every model that declares a sweep; N = 40) runs the
model's first declared sweep, its first N runs at their declared length, on a local Dask cluster of one and of
two worker processes, through the same stage code as ``make sweep``. Throughput is runs per second of compute
(first task submitted to last result; the cluster's start-up, a few seconds, is reported beside it as the wall
time). Beside it, for the state-feedback kinds, ``c_loop_s_per_run``: the compiled driver's own stepping loop
(``loop_cpu_s`` of ``<p>_sim`` on the sweep's scenario with its largest designed sample time, monitoring every
step, no CSV): the cost per run of a closed loop that stays in C, which a batched backend approaches, and the
10⁴-run time it implies on two workers. The results are merged into an existing bench.json (its other keys are
kept): ``sweep`` (the details per model) and ``ratios["<model>.sweep_runs_per_s"]``,
``ratios["<model>.sweep_scaling_2_workers"]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from underact.base import artefact, golden, project
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.build import BuildConfig, make
from underact.codegen.spec import spec_of
from underact.derive import registry
from underact.sweep import sample, stage

#: Runs per measurement (per worker count).
DEFAULT_RUNS = 40


def c_loop_seconds(name: str, generated: Path, work: Path, scenario: str) -> float | None:
    """``loop_cpu_s`` of one run of the compiled state-feedback driver (sampled, monitored every step)."""
    m = load_model(generated / name / "model.json")
    d = load_design_for(generated / name / "design.json", m)
    if d.kind == "oscillator" or not d.discrete:
        return None
    make(generated / name / "c", work, BuildConfig())
    spec = spec_of(m)
    law = "46" if d.kind == "lq_servo" else "lqr"
    args = [str(work / f"{name}_sim"), "full" if spec.constrained else "reduced", law, d.discrete[-1].label, "-",
            "1", "0", "0", "1", scenario]
    res = subprocess.run(args, capture_output=True, text=True, check=False)
    if res.returncode not in (0, 3):
        raise RuntimeError(f"{' '.join(args)} failed: {res.stderr.strip()}")
    return float(json.loads(res.stdout.strip().splitlines()[-1])["loop_cpu_s"])


def measure(name: str, *, runs: int, generated: Path, work: Path) -> dict[str, Any] | None:
    """One model's sweep throughput with 1 and 2 workers (None when it declares no sweep)."""
    m = load_model(generated / name / "model.json")
    sws = sample.sweeps_of(m)
    if not sws:
        return None
    sw = dataclasses.replace(sws[0], runs=min(runs, sample.run_count(sws[0])))  # a grid's Choices drawn at random
    n = sample.run_count(sw)
    out: dict[str, Any] = {"sweep": sw.name, "runs": n}
    for workers in (1, 2):
        settings = stage.Settings(generated=generated, out_root=work / f"w{workers}", workers=workers, processes=True)
        doc = stage.run_sweep(name, sw, settings, progress=None)
        meta = doc["meta"]
        out[f"workers_{workers}"] = {"compute_s": meta["compute_s"], "wall_s": meta["wall_s"],
                                     "runs_per_s": n / meta["compute_s"], "chunk_runs": meta["chunk_runs"]}
        out["backend"] = meta["backend"]
    out["sweep_runs_per_s"] = out["workers_2"]["runs_per_s"]
    out["sweep_scaling_2_workers"] = out["workers_2"]["runs_per_s"] / out["workers_1"]["runs_per_s"]
    out["runs_1e4_s_at_this_rate"] = 1e4 / out["sweep_runs_per_s"]
    scen = sw.scenario or spec_of(m).scenarios[0].name
    c = c_loop_seconds(name, generated, work / "c", scen)
    if c is not None:
        out["c_loop_s_per_run"] = c
        out["runs_1e4_s_in_c_on_2_workers"] = 1e4 * c / 2
    return out


def main(argv: list[str] | None = None) -> int:
    """Measure and merge into bench.json (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m underact.bench.sweep", description=__doc__)
    ap.add_argument("models", nargs="*")
    ap.add_argument("--runs", type=int, default=DEFAULT_RUNS)
    ap.add_argument("--generated", type=Path, default=project.generated())
    ap.add_argument("--out", type=Path, default=project.build() / "bench")
    args = ap.parse_args(argv)
    if args.runs < 2:
        ap.error("--runs must be at least 2")
    names = args.models or registry.available()
    found: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            r = measure(name, runs=args.runs, generated=args.generated, work=Path(tmp) / name)
            if r is not None:
                found[name] = r
                print(f"bench sweep {name}: {r['sweep_runs_per_s']:.4g} runs/s on 2 workers, scaling "
                      f"{r['sweep_scaling_2_workers']:.4g}× over 1", file=sys.stderr, flush=True)
    path = args.out / "bench.json"
    doc: dict[str, Any] = artefact.read(path, stage="bench") if path.is_file() else {}
    doc["sweep"] = found
    ratios = doc.setdefault("ratios", {})
    for name, r in found.items():
        ratios[f"{name}.sweep_runs_per_s"] = r["sweep_runs_per_s"]
        ratios[f"{name}.sweep_scaling_2_workers"] = r["sweep_scaling_2_workers"]
    args.out.mkdir(parents=True, exist_ok=True)
    golden.write_atomic(path, json.dumps(doc, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
