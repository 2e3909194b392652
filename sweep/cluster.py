"""Running chunks as Dask tasks: a ``dask.distributed`` LocalCluster by default, or an existing scheduler.

The local cluster has one single-threaded worker process per core (``--workers`` to choose; ``processes=False``
keeps the workers as threads in this process, which the tests use). With ``--scheduler ADDRESS`` the chunks go
to that cluster; its workers must see this machine's build folder (the compiled library and driver) at the same
path and run this checkout's code. A scheduler that does not answer within :data:`CONNECT_TIMEOUT_S` is refused
at once, with the address and what to start.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any

from underact.sweep.errors import SweepError
from underact.sweep.runners import Chunk, prepare, run_chunk

#: Seconds to wait for a scheduler given with --scheduler.
CONNECT_TIMEOUT_S = 3.0


def default_workers() -> int:
    """One worker per core this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


#: Local workers per usable core at most: a driver process per run waits on little I/O, so more gains nothing and
#: thousands of worker processes would only swap (``--workers 100000`` made no progress for minutes).
WORKERS_PER_CORE = 4


def max_workers() -> int:
    """The most local workers :func:`run` starts: :data:`WORKERS_PER_CORE` per core this process may use."""
    return WORKERS_PER_CORE * default_workers()


def check_workers(n: int) -> int:
    """``n`` local workers, refused in one line when it is not a whole number in 1..:func:`max_workers`."""
    top = max_workers()
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
        raise SweepError(f"--workers {n} is not in 1..{top} ({WORKERS_PER_CORE} per core of the {default_workers()} "
                         f"this process may use); give at most {top}, or run on a cluster with --scheduler")
    return n


def connect(scheduler: str) -> Any:
    """A client of the scheduler at ``scheduler``, or a one-line refusal naming it and what to start."""
    from distributed import Client

    try:
        return Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise SweepError(f"no Dask scheduler answers at {scheduler} within {CONNECT_TIMEOUT_S:g} s "
                         f"({type(e).__name__}); start one with `dask scheduler` and workers with `dask worker "
                         f"{scheduler}` (from this checkout's .venv), or drop --scheduler for a local cluster") from e


def collect(by_run: dict[int, dict[str, Any]], rows: Sequence[dict[str, Any]]) -> int:
    """Add a chunk's ``rows`` to ``by_run`` (keyed by run id); the number of runs not seen before.

    A chunk the scheduler ran again (its worker died after sending the result, or a retry raced the first try)
    brings the same runs once more: a run is deterministic for its case, so a repeat equal to the first is dropped,
    and one that differs is an error, never a second row.
    """
    fresh = 0
    for r in rows:
        k = int(r["run"])
        if k not in by_run:
            by_run[k] = r
            fresh += 1
        elif by_run[k] != r and not _same(by_run[k], r):
            raise RuntimeError(f"run {k} came back twice with different results; a run must be deterministic for "
                               "its case (seeded noise): report this as a bug")
    return fresh


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Equal rows, NaN equal to NaN."""
    return a.keys() == b.keys() and all(x == y or (x != x and y != y) for x, y in ((a[k], b[k]) for k in a))


def run(chunks: Sequence[Chunk], *, scheduler: str | None = None, workers: int | None = None,
        processes: bool = True, progress: Callable[[int], None] | None = None,
        timing: dict[str, float] | None = None) -> list[dict[str, Any]]:
    """Every chunk's rows, in run order; ``progress(n)`` is called as each chunk of n runs completes.

    ``timing``, when given, receives ``compute_s``: the seconds from the first task submitted to the last result
    (the cluster's start-up excluded).
    """
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is not None:
        client = connect(scheduler)
    else:
        n = check_workers(workers) if workers is not None else default_workers()
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                               silence_logs=40)
        client = Client(cluster, set_as_default=False)
    try:
        if chunks:  # every worker imports and loads what the chunks use before the clock starts
            client.run(prepare, chunks[0])
        t0 = time.perf_counter()
        futures = client.map(run_chunk, list(chunks), pure=False)
        by_run: dict[int, dict[str, Any]] = {}
        for fut in as_completed(futures, loop=client.loop):
            rows = fut.result()
            fresh = collect(by_run, rows)
            if progress is not None and fresh:
                progress(fresh)
        if timing is not None:
            timing["compute_s"] = time.perf_counter() - t0
        expected = sorted(int(c["run"]) for ch in chunks for c in ch.cases)
        if sorted(by_run) != expected:
            lost = sorted(set(expected) - set(by_run))
            raise RuntimeError(f"the cluster returned {len(by_run)} of {len(expected)} runs (lost: {lost[:10]}); "
                               "run the sweep again")
        return [by_run[k] for k in expected]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
