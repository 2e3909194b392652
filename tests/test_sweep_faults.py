"""Faults survived on the distributed engine (issue 19, item 6), and ``--workers`` bounded by the machine.

A Dask scheduler and two worker processes on the loopback address (no nanny: the PID started is the worker); a
short cart-pole sweep against ``--scheduler``; one worker killed (SIGKILL, by its PID) as soon as the first chunk
has come back. The sweep must complete with every run exactly once in the Parquet result, and equal to the same
sweep on a local cluster without a fault. Bounded in time (every wait has a deadline); every process started is
ended in ``finally``. :func:`underact.sweep.cluster.collect` is shown refusing a run that comes back different and the
run collection refusing a lost run.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from underact.codegen.artefacts import load_model
from underact.derive.spec import Sweep, Uniform
from underact.sweep import cluster, results, stage

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
DASK = [sys.executable, "-m", "distributed.cli"]
RUNS, CHUNK = 24, 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _answers(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    deadline = time.monotonic() + 10
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


@pytest.fixture()
def dask_cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler and two single-threaded worker processes on 127.0.0.1: (address, [worker, worker])."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    log = (tmp_path / "dask.log").open("wb")
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                       "--port", str(port), "--no-dashboard"], cwd=ROOT, env=env, stdout=log,
                                      stderr=log))
        deadline = time.monotonic() + 60
        while not _answers(port):
            assert procs[0].poll() is None and time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.2)
        workers = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                                     "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                                     "--local-directory", str(tmp_path / f"w{i}")], cwd=ROOT, env=env, stdout=log,
                                    stderr=log) for i in range(2)]
        procs += workers
        client = cluster.connect(address)
        try:
            client.wait_for_workers(2, timeout=90)
        finally:
            client.close()
        yield address, workers
    finally:
        _stop(procs)
        log.close()


def _sweep() -> Sweep:
    """Cart-pole runs from initial angles drawn in ±0.2 rad, 3 s each."""
    m = load_model(GENERATED / "cart_pole" / "model.json")
    theta = next(s for s in m.x if s.name == "theta")
    return Sweep(name="faults", initial={theta: Uniform(-0.2, 0.2)}, runs=RUNS, seed=7, duration=3.0)


def _killer(victim: subprocess.Popen[bytes], done: list[int], address: str,
            in_flight: list[int]) -> Callable[[int, int], Callable[[int], None]]:
    """A progress factory whose tick kills ``victim`` after the first chunk has come back (the sweep mid-run).

    Just before the kill it asks the scheduler how many tasks the victim is processing (``in_flight``): the test
    then knows that the kill took work with it, not an idle worker.
    """
    from distributed import Client

    lock = threading.Lock()

    def make(total: int, workers: int) -> Callable[[int], None]:
        def tick(n: int) -> None:
            with lock:
                done.append(n)
                if len(done) == 1:
                    with Client(address, timeout=10) as client:
                        addr = next(a for a, pid in client.run(os.getpid).items() if pid == victim.pid)
                        in_flight.append(len(client.processing(workers=[addr])[addr]))
                    os.kill(victim.pid, signal.SIGKILL)
        return tick

    return make


@pytest.mark.slow
def test_a_killed_worker_loses_no_run_and_duplicates_none(dask_cluster: tuple[str, list[subprocess.Popen[bytes]]],
                                                           tmp_path: Path) -> None:
    address, workers = dask_cluster
    sw = _sweep()
    done: list[int] = []
    in_flight: list[int] = []
    settings = stage.Settings(generated=GENERATED, out_root=tmp_path / "faulty", scheduler=address, chunk=CHUNK)
    t0 = time.monotonic()
    stage.run_sweep("cart_pole", sw, settings, progress=_killer(workers[0], done, address, in_flight))
    assert time.monotonic() - t0 < 300
    assert workers[0].wait(timeout=10) == -signal.SIGKILL, "the worker was not killed"
    assert workers[1].poll() is None, "the surviving worker died too"
    assert in_flight and in_flight[0] > 0, f"the killed worker was processing no task ({in_flight}): no fault shown"
    print(f"killed a worker processing {in_flight[0]} task(s); {len(done)} chunks came back, {sum(done)} runs")
    assert len(done) >= 2 and sum(done) == RUNS, done  # the kill came with runs still to do; each counted once
    table, meta = results.read(tmp_path / "faulty" / "cart_pole" / "sweep" / f"{sw.name}.parquet")
    rows = table.to_pylist()
    assert [r["run"] for r in rows] == list(range(RUNS)), "a run is missing or appears twice"
    # the same runs, without a fault, on a local cluster: identical rows
    calm = stage.Settings(generated=GENERATED, out_root=tmp_path / "calm", workers=1, processes=False, chunk=RUNS)
    stage.run_sweep("cart_pole", sw, calm)
    ref, ref_meta = results.read(tmp_path / "calm" / "cart_pole" / "sweep" / f"{sw.name}.parquet")
    assert rows == ref.to_pylist()
    assert meta == ref_meta


def test_a_repeated_chunk_is_kept_once_and_a_different_repeat_refused() -> None:
    by_run: dict[int, dict[str, object]] = {}
    rows = [{"run": 0, "x": 1.0}, {"run": 1, "x": float("nan")}]
    assert cluster.collect(by_run, rows) == 2
    assert cluster.collect(by_run, [dict(r) for r in rows]) == 0  # a retried chunk: the same runs, kept once
    assert sorted(by_run) == [0, 1]
    with pytest.raises(RuntimeError, match="run 0 came back twice with different results"):
        cluster.collect(by_run, [{"run": 0, "x": 2.0}])


def test_a_lost_run_is_an_error_not_a_short_table(monkeypatch: pytest.MonkeyPatch) -> None:
    chunk = type("C", (), {"cases": ({"run": 0.0}, {"run": 1.0})})()

    class Client:
        def __init__(self, *a: object, **k: object) -> None:
            self.loop = None

        def run(self, *a: object) -> None:
            return None

        def map(self, fn: object, chunks: list[object], pure: bool) -> list[object]:
            return ["f"]

        def close(self) -> None:
            return None

    class Future:
        def result(self) -> list[dict[str, float]]:
            return [{"run": 0}]  # run 1 lost on the way

    import distributed

    monkeypatch.setattr(distributed, "Client", Client)
    monkeypatch.setattr(distributed, "LocalCluster", lambda **k: type("L", (), {"close": lambda self: None})())
    monkeypatch.setattr(distributed, "as_completed", lambda futures, loop: iter([Future()]))
    with pytest.raises(RuntimeError, match=r"returned 1 of 2 runs \(lost: \[1\]\)"):
        cluster.run([chunk], workers=1)  # type: ignore[list-item]


@pytest.mark.parametrize("workers", [0, cluster.max_workers() + 1, 100000])
def test_workers_beyond_the_machine_are_refused_in_one_line(workers: int, tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "underact.sweep", "--workers", str(workers), "--out", str(tmp_path),
                        "--no-progress", "cart_pole"], capture_output=True, text=True, cwd=ROOT, check=False,
                       timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    if workers == 0:
        assert "--workers must be a whole number >= 1, not 0" in lines[0]
    else:
        top = cluster.max_workers()
        assert lines[0].startswith(f"error: sweep: --workers {workers} is not in 1..{top} "), lines[0]
        assert "give at most" in lines[0]
    assert not any(tmp_path.iterdir())
