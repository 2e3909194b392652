"""The FMI 2.0 C API of every shipped FMU fuzzed under ASan+UBSan and valgrind memcheck (issue 19).

tests/fmu_fuzz.py compiles, per FMU (plant, full plant, closed loop), the wrapper as ``fmu.build`` renders it and
the model's generated C with a seeded ``main()`` that calls the FMI functions directly. Each run must end with exit
0, no sanitizer or valgrind report, and the calls made. ``UNDERACT_FMU_FUZZ_CALLS`` raises the sanitizer runs'
length (200,000 calls), ``UNDERACT_FMU_FUZZ_VALGRIND_CALLS`` the valgrind runs' (5,000),
``UNDERACT_FMU_FUZZ_SEED`` changes the seed. Two findings of this fuzzer in the wrapper, fixed in
fmu/templates/fmu_wrapper.c.in: fmi2DoStep converted ``t_end / h`` to ``long`` for a communication point far below 0
(undefined behaviour: -fsanitize=float-cast-overflow), and took any number of solver steps below 10^15 in one call
(a call that does not return for hours); both are refused now (:func:`test_dostep_regressions`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import zlib
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from tests import fmu_fuzz as ff

ROOT = Path(__file__).resolve().parent.parent
TARGETS = {t.name: t for t in ff.targets(ROOT)}
CALLS = int(os.environ.get("UNDERACT_FMU_FUZZ_CALLS", "200000"))  # about 0.15 s per FMU under ASan+UBSan
VALGRIND_CALLS = int(os.environ.get("UNDERACT_FMU_FUZZ_VALGRIND_CALLS", "5000"))  # about 0.8 s per FMU
SEED = int(os.environ.get("UNDERACT_FMU_FUZZ_SEED", "20261222"))
TIMEOUT_S = max(60.0, CALLS / 2000)
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-g", "-O1",
            "-fno-omit-frame-pointer")
SAN_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1:"
                    "strict_string_checks=1:allocator_may_return_null=0",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:report_error_type=1",
}
VALGRIND = ("valgrind", "-q", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
            "--track-origins=yes")
REPORT = re.compile(r"runtime error:|ERROR: \w*Sanitizer|SUMMARY: \w*Sanitizer|Sanitizer:DEADLYSIGNAL|"
                    r"WARNING: \w*Sanitizer")


def _seed(*parts: str) -> int:
    return SEED + zlib.crc32("/".join(parts).encode())


class Builds:
    """The fuzz executables, compiled on two threads in the background, sanitized and plain (-O1 -g)."""

    def __init__(self, scratch: Path) -> None:
        self.scratch = scratch
        self.pool = ThreadPoolExecutor(max_workers=2)
        self.jobs: dict[tuple[str, str], Future[Path]] = {}
        for name in TARGETS:
            self.get(name, "asan")
        if shutil.which("valgrind") is not None:
            for name in TARGETS:
                self.get(name, "plain")

    def get(self, name: str, kind: str) -> Future[Path]:
        """The future executable of FMU ``name`` built ``kind`` (asan or plain)."""
        key = (name, kind)
        if key not in self.jobs:
            flags = SANITIZE if kind == "asan" else ("-g", "-O1")
            self.jobs[key] = self.pool.submit(ff.compile_harness, TARGETS[name], self.scratch / kind / name,
                                              cc="gcc", flags=flags)
        return self.jobs[key]


@pytest.fixture(scope="module")
def builds(tmp_path_factory: pytest.TempPathFactory) -> Any:
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    b = Builds(tmp_path_factory.mktemp("fmu_fuzz"))
    yield b
    b.pool.shutdown(wait=True, cancel_futures=True)


def _exe(builds: Builds, name: str, kind: str) -> Path:
    try:
        return builds.get(name, kind).result()
    except subprocess.CalledProcessError as e:
        pytest.fail(f"the fuzz harness of {name} does not compile: {' '.join(e.cmd)}\n{e.stderr}", pytrace=False)


def _run(cmd: list[str], *, env: dict[str, str] | None = None, timeout: float = TIMEOUT_S) -> Any:
    return subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=timeout,
                          env={**os.environ, **(env or {})}, stdin=subprocess.DEVNULL)


def _report(stderr: str) -> list[str]:
    return [ln.strip() for ln in stderr.splitlines() if REPORT.search(ln)][:12]


def test_every_shipped_model_has_fmus_to_fuzz() -> None:
    models = {t.model for t in TARGETS.values()}
    shipped = {p.name for p in (ROOT / "generated").iterdir() if (p / "model.json").is_file()}
    assert models == shipped
    assert {t.spec.role for t in TARGETS.values()} >= {"plant", "closed_loop"}


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_fmu_fuzz_under_sanitizers(name: str, builds: Builds) -> None:
    exe = _exe(builds, name, "asan")
    seed = _seed(name, "asan")
    where = f"{name}, seed {seed}, {CALLS} calls; reproduce: {exe} {seed} {CALLS}"
    res = _run([str(exe), str(seed), str(CALLS)], env=SAN_ENV)
    report = _report(res.stderr)
    assert not report, f"sanitizer report ({where}):\n" + "\n".join(report)
    assert res.returncode == 0, f"exit {res.returncode} ({where}):\n{res.stderr[-3000:]}"
    summary = json.loads(res.stdout)
    assert summary["calls"] >= CALLS, where
    assert summary["instances"] > 0 and summary["steps_ok"] > 0 and summary["error"] > 0, summary
    assert summary["fatal"] == 0 and summary["other"] == 0, summary


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_fmu_fuzz_under_valgrind(name: str, builds: Builds) -> None:
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed: `make test` installs it with apt-get (needs root and network)")
    exe = _exe(builds, name, "plain")
    seed = _seed(name, "valgrind")
    res = _run([*VALGRIND, str(exe), str(seed), str(VALGRIND_CALLS)], timeout=120)
    assert res.returncode == 0, f"valgrind memcheck ({name}, seed {seed}) exit {res.returncode}:\n{res.stderr[-4000:]}"
    assert json.loads(res.stdout)["calls"] >= VALGRIND_CALLS


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_dostep_regressions(name: str, builds: Builds) -> None:
    """A communication point far below 0 and a step of 10^8 solver steps are refused, without UB, at once."""
    res = _run([str(_exe(builds, name, "asan")), "1", "0", "2"], env=SAN_ENV, timeout=30)
    assert not _report(res.stderr), res.stderr[-3000:]
    assert res.returncode == 0 and json.loads(res.stdout) == {"regression_failures": 0}, res.stdout + res.stderr


def test_the_harness_can_fail(builds: Builds) -> None:
    """A one-element heap overrun in the harness is reported (ASan and valgrind), a run of 0 calls makes none."""
    name = sorted(TARGETS)[0]
    res = _run([str(_exe(builds, name, "asan")), "1", "10", "1"], env=SAN_ENV)
    report = _report(res.stderr)
    hits = ("heap-buffer-overflow", "insufficient space")
    assert res.returncode != 0 and any(w in ln for ln in report for w in hits), res.stderr
    assert json.loads(_run([str(_exe(builds, name, "asan")), "1", "0"], env=SAN_ENV).stdout)["calls"] == 0
    if shutil.which("valgrind") is not None:
        res = _run([*VALGRIND, str(_exe(builds, name, "plain")), "1", "10", "1"], timeout=120)
        assert res.returncode == 1 and "Invalid write" in res.stderr, res.stderr[-3000:]
