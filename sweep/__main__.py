"""``underact sweep [--scheduler ADDRESS] [--workers N] [--runs N] [--sweep NAME] MODEL…``: run the model's sweeps.

For each model and each sweep it declares (derive.spec.Sweep): draw the runs from the sweep's seed, design the
controller at each distinct sample time, run them in chunks as Dask tasks (a LocalCluster of one worker per core,
or the cluster at --scheduler), and write build/<model>/sweep/<sweep>.parquet (with the model and design hashes
in its metadata), <sweep>.json and <sweep>.md (the summary) and the figures. A model that declares no sweep is
skipped with a line saying so. Bad input (no such sweep, an unreachable scheduler, a bad option): one line, exit 2.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from underact.base import cli, project
from underact.sweep.stage import Settings, run_sweep, sweeps_to_run


def _progress(enabled: bool) -> Callable[[int, int], Callable[[int], None]] | None:
    if not enabled:
        return None

    def make(total: int, workers: int) -> Callable[[int], None]:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="run", desc=f"sweep ({workers} workers)", file=sys.stderr, mininterval=0.5,
                   smoothing=0.1)

        def tick(n: int) -> None:
            bar.update(n)
            if bar.n >= total:
                bar.close()

        return tick

    return make


def main(argv: list[str] | None = None) -> int:
    """Run the sweeps of each named model (see the module docstring)."""
    ap = cli.parser("sweep", prog="underact sweep", description=__doc__)
    ap.add_argument("models", nargs="+")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:8786); "
                    "default: a LocalCluster on this machine")
    ap.add_argument("--workers", type=int, default=None, help="local workers (default: one per core)")
    ap.add_argument("--runs", type=int, default=None, help="the first N runs of each sweep (default: as declared)")
    ap.add_argument("--sweep", default=None, help="only the sweep of this name")
    ap.add_argument("--chunk", type=int, default=None, help="runs per Dask task (default: about 8 tasks per worker)")
    ap.add_argument("--threads", action="store_true", help="local workers as threads of this process, not processes")
    ap.add_argument("--generated", type=Path, default=project.generated(),
                    help="artefact root (default <project>/generated)")
    ap.add_argument("--out", type=Path, default=project.build(),
                    help="results under OUT/<model>/sweep/ (default build/)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    for flag in ("workers", "runs", "chunk"):
        v = getattr(args, flag)
        if v is not None and v < 1:
            ap.error(f"--{flag} must be a whole number >= 1, not {v}")
    if args.scheduler is not None and args.workers is not None:
        ap.error("--workers sizes the local cluster; a cluster at --scheduler has its own workers")
    settings = Settings(generated=args.generated, out_root=args.out, runs=args.runs, scheduler=args.scheduler,
                        workers=args.workers, processes=not args.threads, chunk=args.chunk, only=args.sweep)

    def body() -> int:
        if args.workers is not None:  # before any build: a worker count the machine cannot hold is refused at once
            from underact.sweep import cluster

            cluster.check_workers(args.workers)
        if args.scheduler is not None:  # before any build or design: an unreachable scheduler is refused at once
            from underact.sweep import cluster

            cluster.connect(args.scheduler).close()
        for name in args.models:
            sws = sweeps_to_run(name, args.generated, args.sweep)
            if not sws:
                print(f"sweep {name}: declares no sweep; skipped")
                continue
            for sw in sws:
                run_sweep(name, sw, settings, progress=_progress(not args.no_progress))
        return 0

    return cli.run("sweep", body, debug=args.debug, failures=(RuntimeError,))


if __name__ == "__main__":
    sys.exit(main())
