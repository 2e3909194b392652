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

from sweep.errors import SweepError
from sweep.runners import Chunk, prepare, run_chunk

#: Seconds to wait for a scheduler given with --scheduler.
CONNECT_TIMEOUT_S = 3.0


def default_workers() -> int:
    """One worker per core this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def connect(scheduler: str) -> Any:
    """A client of the scheduler at ``scheduler``, or a one-line refusal naming it and what to start."""
    from distributed import Client

    try:
        return Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise SweepError(f"no Dask scheduler answers at {scheduler} within {CONNECT_TIMEOUT_S:g} s "
                         f"({type(e).__name__}); start one with `dask scheduler` and workers with `dask worker "
                         f"{scheduler}` (from this checkout's .venv), or drop --scheduler for a local cluster") from e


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
        n = workers or default_workers()
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                               silence_logs=40)
        client = Client(cluster, set_as_default=False)
    try:
        if chunks:  # every worker imports and loads what the chunks use before the clock starts
            client.run(prepare, chunks[0])
        t0 = time.perf_counter()
        futures = client.map(run_chunk, list(chunks), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[list[dict[str, Any]] | None] = [None] * len(futures)
        for fut in as_completed(futures, loop=client.loop):
            rows = fut.result()
            results[index[fut.key]] = rows
            if progress is not None:
                progress(len(rows))
        if timing is not None:
            timing["compute_s"] = time.perf_counter() - t0
        return [r for rows in results for r in (rows or [])]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
