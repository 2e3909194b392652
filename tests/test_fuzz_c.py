"""The generated C of every model, fuzzed under sanitizers and valgrind (issue 12, "In CI").

Not a test of values (the numeric tests do that): it asserts that nothing the sanitizers watch happens and that
nothing crashes. Every model with generated C (the folders generated/<m>/c) is copied to a scratch folder when the
first test here needs it, and tests/fuzz_harness.py writes its harness from the headers as they are then.

- **sanitizers**: the harness and the library (plant and controller) built with gcc and clang, double and float,
  ``-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -g -O1``, make CALLS calls
  (default 10⁵ per model, compiler and build) of every public function over seeded random and edge inputs: no
  ASan/UBSan/LSan report, exit 0, the calls all made, every public function called, every variant and law of
  the header accepted by ``<p>_ctrl_config_init``, the ``*_size`` functions agreeing with sizeof;
- **valgrind** memcheck (``--error-exitcode=1``, leaks included) over 5,000 calls per model and build (gcc, -O1
  -g, no sanitizers), where valgrind is installed (``make test`` installs it);
- **the simulation driver** ``<p>_sim``, built with the sanitizers (gcc and clang, double and float), on bad command
  lines read from its header comment (non-numeric, 0, negative, NaN, infinite, 1e300 values of each numeric
  argument; unknown plant, law, variant, scenario, key; an unwritable CSV) and a few good ones: the exit code is
  0, 1, 2 or 3; a run that ran (0, 3) prints exactly one line of strict JSON (no NaN or Infinity); a refusal (1,
  2) says why on stderr; no sanitizer report.

Environment: UNDERACT_FUZZ_CALLS (calls per model, compiler and build), UNDERACT_FUZZ_SEED (base seed; each run's
seed is derived from it and printed in a failure with the command that reproduces it).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import threading
import zlib
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from tests import fuzz_harness as fh
from underact.codegen.emit import runtime_sources

ROOT = Path(__file__).resolve().parent.parent
MODELS = fh.discover_models(ROOT)
COMPILERS = ("gcc", "clang")
BUILDS = ("double", "float")
CALLS = int(os.environ.get("UNDERACT_FUZZ_CALLS", "100000"))
VALGRIND_CALLS = 5000
SEED = int(os.environ.get("UNDERACT_FUZZ_SEED", "20261213"))
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all", "-g", "-O1",
            "-fno-omit-frame-pointer")
WARN = ("-std=c99", "-Wall", "-Wextra")
SAN_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1:"
                    "strict_string_checks=1:check_initialization_order=1:allocator_may_return_null=0",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:report_error_type=1",
}
VALGRIND = ("valgrind", "-q", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
            "--track-origins=yes")
REPORT = re.compile(r"runtime error:|ERROR: \w*Sanitizer|SUMMARY: \w*Sanitizer|Sanitizer:DEADLYSIGNAL|"
                    r"WARNING: \w*Sanitizer")
SIM_TIMEOUT_S = 60

#: (model, case label) -> the finding that makes that single command line fail, for an xfail (strict=False: a
#: fixed driver shows as XPASS). Findings of the fuzz run of 2026-12-15 against the generated C as it was then; the
#: line numbers are those of generated/<model>/c/<model>_sim.c at that time.
KNOWN_SIM_FINDINGS: dict[tuple[str, str], str] = {
}
#: model -> why its driver's refusals say nothing on stderr, for an xfail of test_sim_refusals_say_why.
KNOWN_SILENT_REFUSALS: dict[str, str] = {
}


def sanitizer_report(stderr: str) -> list[str]:
    """The lines of a sanitizer report (file:line and what), at most 12."""
    lines = [ln.strip() for ln in stderr.splitlines() if REPORT.search(ln)]
    return lines[:12]


def seed_for(*parts: str) -> int:
    return SEED + zlib.crc32("/".join(parts).encode())


class BuildFailed(Exception):
    """A compile or link that failed, with the command and the compiler's output."""


def _run_cc(cmd: list[str]) -> None:
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise BuildFailed(f"{' '.join(cmd)}\n{res.stdout}{res.stderr}")


_probe_lock = threading.Lock()
_probes: dict[str, str] = {}


def sanitizer_missing(cc: str, tmp: Path) -> str:
    """Why ``cc`` cannot build with the sanitizers here ("" when it can)."""
    with _probe_lock:
        if cc not in _probes:
            if shutil.which(cc) is None:
                _probes[cc] = f"{cc} is not installed (`make test` installs clang with apt-get; needs root)"
            else:
                src = tmp / f"probe_{cc}.c"
                src.write_text("int main(void) { return 0; }\n", encoding="utf-8")
                try:
                    _run_cc([cc, *SANITIZE, str(src), "-o", str(tmp / f"probe_{cc}")])
                    _probes[cc] = ""
                except BuildFailed as e:
                    _probes[cc] = f"{cc} cannot link with -fsanitize=address,undefined here: {e}"[:500]
        return _probes[cc]


@dataclass
class Snapshot:
    """One model's generated C as it was when first needed, with its harness written next to it."""

    model: str
    src: Path
    api: fh.Api | None
    error: str = ""


@dataclass
class Builds:
    """Every build this module needs, compiled on a thread pool in the background as the tests are collected."""

    scratch: Path
    pool: ThreadPoolExecutor  # compiles
    runner: ThreadPoolExecutor  # runs of the simulation drivers (they wait for the compiles)
    lock: threading.Lock = field(default_factory=threading.Lock)
    snaps: dict[str, Snapshot] = field(default_factory=dict)
    jobs: dict[tuple[str, ...], Future[Any]] = field(default_factory=dict)
    sim_lock: threading.Lock = field(default_factory=threading.Lock)
    sim_started: set[tuple[str, str]] = field(default_factory=set)
    sim_results: dict[tuple[str, str, str], Future[Any]] = field(default_factory=dict)

    def snapshot(self, model: str) -> Snapshot:
        with self.lock:
            if model not in self.snaps:
                src = self.scratch / model / "src"
                shutil.copytree(ROOT / "generated" / model / "c", src)
                try:
                    api = fh.load_api(src, model)
                    (src / f"fuzz_{model}.c").write_text(fh.harness_source(api), encoding="utf-8")
                    self.snaps[model] = Snapshot(model, src, api)
                except (fh.HarnessError, OSError) as e:
                    self.snaps[model] = Snapshot(model, src, None, str(e))
            return self.snaps[model]

    def _submit(self, key: tuple[str, ...], fn: Callable[[], Any]) -> Future[Any]:
        with self.lock:
            if key not in self.jobs:
                self.jobs[key] = self.pool.submit(fn)
            return self.jobs[key]

    def sanitized(self, model: str, cc: str, build: str) -> Future[Any]:
        """{"fuzz": harness, "sim": driver}, both with the sanitizers."""
        return self._submit(("san", model, cc, build), lambda: self._sanitized(model, cc, build))

    def plain(self, model: str, build: str) -> Future[Any]:
        """The harness without sanitizers (gcc -O1 -g), for valgrind."""
        return self._submit(("plain", model, build), lambda: self._plain(model, build))

    def _flags(self, snap: Snapshot, build: str) -> list[str]:
        return [*WARN, *([f"-D{snap.model.upper()}_FLOAT"] if build == "float" else []), f"-I{snap.src}"]

    def _sanitized(self, model: str, cc: str, build: str) -> dict[str, Path]:
        snap = self.snapshot(model)
        if snap.error:
            raise fh.HarnessError(snap.error)
        out = self.scratch / model / f"san-{cc}-{build}"
        out.mkdir(parents=True, exist_ok=True)
        flags = [*self._flags(snap, build), *SANITIZE]
        objs = {}
        # the state-feedback driver links the closed-loop runner of <p>_batch.c (its INTEGRATOR argument); the
        # drivers and the runner integrate with the C runtime (ua_*.c)
        batch = [f"{model}_batch"] if (snap.src / f"{model}_batch.c").is_file() else []
        batch += _runtime_units(snap.src)
        for name in (f"{model}_plant", f"{model}_ctrl", *batch, f"fuzz_{model}", f"{model}_sim"):
            objs[name] = out / f"{name}.o"
            _run_cc([cc, *flags, "-c", str(snap.src / f"{name}.c"), "-o", str(objs[name])])
        lib = [str(objs[f"{model}_plant"]), str(objs[f"{model}_ctrl"])]
        exes = {"fuzz": out / f"fuzz_{model}", "sim": out / f"{model}_sim"}
        _run_cc([cc, *SANITIZE, *lib, str(objs[f"fuzz_{model}"]), "-o", str(exes["fuzz"]), "-lm"])
        _run_cc([cc, *SANITIZE, *lib, *(str(objs[b]) for b in batch), str(objs[f"{model}_sim"]), "-o",
                 str(exes["sim"]), "-lm"])
        return exes

    def _plain(self, model: str, build: str) -> Path:
        snap = self.snapshot(model)
        if snap.error:
            raise fh.HarnessError(snap.error)
        out = self.scratch / model / f"plain-gcc-{build}"
        out.mkdir(parents=True, exist_ok=True)
        exe = out / f"fuzz_{model}"
        _run_cc(["gcc", *self._flags(snap, build), "-g", "-O1",
                 *(str(snap.src / f"{n}.c") for n in (f"{model}_plant", f"{model}_ctrl", f"fuzz_{model}")),
                 "-o", str(exe), "-lm"])
        return exe


def _wanted(items: list[pytest.Item]) -> Iterator[tuple[str, ...]]:
    """The builds the selected tests of this module need, in test order."""
    for item in items:
        if not isinstance(item, pytest.Function) or item.module is None or item.module.__name__ != __name__:
            continue
        params = getattr(item, "callspec", None)
        if params is None:
            continue
        p = params.params
        if item.originalname in ("test_fuzz_under_sanitizers", "test_batch_fuzz_under_sanitizers"):
            yield ("san", p["model"], p["cc"], p["build"])
        elif item.originalname == "test_valgrind_memcheck":
            yield ("plain", p["model"], p["build"])
        elif item.originalname in ("test_sim_command_line", "test_sim_refusals_say_why"):
            for cc in COMPILERS:
                for build in BUILDS:
                    yield ("san", p["model"], cc, build)


@pytest.fixture(scope="module")
def builds(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Builds]:
    scratch = tmp_path_factory.mktemp("fuzz_c")
    workers = max(1, os.cpu_count() or 1)
    pool, runner = ThreadPoolExecutor(max_workers=workers), ThreadPoolExecutor(max_workers=workers)
    b = Builds(scratch, pool, runner)
    for key in dict.fromkeys(_wanted(request.session.items)):
        if key[0] == "san" and not sanitizer_missing(key[2], scratch):
            b.sanitized(*key[1:])
        elif key[0] == "plain" and shutil.which("valgrind") and shutil.which("gcc"):
            b.plain(*key[1:])
    yield b
    runner.shutdown(wait=True, cancel_futures=True)
    pool.shutdown(wait=True, cancel_futures=True)


def _result(fut: Future[Any]) -> Any:
    try:
        return fut.result()
    except (BuildFailed, fh.HarnessError) as e:
        pytest.fail(f"{type(e).__name__}: {e}", pytrace=False)


def _run(cmd: list[str], timeout: float, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    full_env = {**os.environ, **(env or {})}
    return subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=timeout, env=full_env,
                          stdin=subprocess.DEVNULL)


# --------------------------------------------------------------------------------------------------------------



def _run_sanitized(exe: Path, seed: int, calls: int, timeout: float, where: str) -> dict[str, Any]:
    """Run a sanitized fuzz executable; its JSON summary, after asserting no sanitizer report and exit 0."""
    res = _run([str(exe), str(seed), str(calls)], timeout=timeout, env=SAN_ENV)
    report = sanitizer_report(res.stderr)
    assert not report, f"sanitizer report ({where}):\n" + "\n".join(report)
    assert res.returncode == 0, f"exit {res.returncode} ({where}); stderr:\n{res.stderr[-3000:]}"
    summary: dict[str, Any] = json.loads(res.stdout)
    return summary

@pytest.mark.parametrize("model", MODELS)
def test_harness_reads_every_public_function(model: str) -> None:
    """The generator's parse against a plain scan: every <p>_name( outside comments is a function it read."""
    src = ROOT / "generated" / model / "c"
    api = fh.load_api(src, model)
    scanned = set()
    for h in (f"{model}_plant.h", f"{model}_ctrl.h"):
        text = re.sub(r"/\*.*?\*/", " ", (src / h).read_text(encoding="utf-8"), flags=re.S)
        scanned |= set(re.findall(rf"\b({model}_\w+)\s*\(", text))
    assert {f.name for f in api.functions} == scanned
    assert api.laws, f"{model}_ctrl.h defines no {model.upper()}_LAW* macro"


FUZZ_PARAMS = [(m, cc, b) for m in MODELS for cc in COMPILERS for b in BUILDS]


@pytest.mark.parametrize(("model", "cc", "build"), FUZZ_PARAMS, ids=["-".join(p) for p in FUZZ_PARAMS])
def test_fuzz_under_sanitizers(model: str, cc: str, build: str, builds: Builds) -> None:
    why = sanitizer_missing(cc, builds.scratch)
    if why:
        pytest.skip(why)
    exe = _result(builds.sanitized(model, cc, build))["fuzz"]
    seed = seed_for(model, cc, build)
    where = (f"{model}, {cc}, {build}, seed {seed}, {CALLS} calls; reproduce: UNDERACT_FUZZ_SEED={SEED} "
             f"UNDERACT_FUZZ_CALLS={CALLS} pytest tests/test_fuzz_c.py -k '{model}-{cc}-{build}' (or {exe} {seed} "
             f"{CALLS} with ASAN_OPTIONS/UBSAN_OPTIONS of this file)")
    summary = _run_sanitized(exe, seed, CALLS, max(120.0, CALLS / 2000), where)
    api = builds.snapshot(model).api
    assert api is not None
    assert summary["calls"] == CALLS, where
    assert set(summary["functions"]) == {f.name for f in api.functions}
    never = sorted(f for f, n in summary["functions"].items() if n == 0)
    assert not never, f"never called ({where}): {never}"
    assert summary["config_init_refused"] == 0, f"{model}_ctrl_config_init refused a variant/law of its header"
    assert summary["abi_errors"] == 0, f"a *_size function disagrees with sizeof ({where})"
    assert summary["real_bytes"] == (4 if build == "float" else 8)


VALGRIND_PARAMS = [(m, b) for m in MODELS for b in BUILDS]


@pytest.mark.parametrize(("model", "build"), VALGRIND_PARAMS, ids=["-".join(p) for p in VALGRIND_PARAMS])
def test_valgrind_memcheck(model: str, build: str, builds: Builds) -> None:
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed: `make test` installs it with apt-get (needs root and network)")
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    exe = _result(builds.plain(model, build))
    seed = seed_for(model, "valgrind", build)
    res = _run([*VALGRIND, str(exe), str(seed), str(VALGRIND_CALLS)], timeout=300)
    assert res.returncode == 0, (f"valgrind memcheck ({model}, gcc, {build}, seed {seed}, {VALGRIND_CALLS} calls) "
                                 f"exit {res.returncode}:\n{res.stderr[-4000:]}")
    assert json.loads(res.stdout)["calls"] == VALGRIND_CALLS


# --------------------------------------------------------------------------------------------------------------
# The simulation drivers' command lines


def _sim_params() -> list[Any]:
    out: list[Any] = []
    for model in MODELS:
        src = ROOT / "generated" / model / "c"
        try:
            cases = fh.sim_cases(src / f"{model}_sim.c", fh.load_api(src, model))
        except (fh.HarnessError, OSError) as e:
            out.append(pytest.param(model, None, str(e), id=f"{model}-unreadable"))
            continue
        seen: set[str] = set()
        for case in cases:
            cid = re.sub(r"\s+", "_", case.label.replace("'", ""))
            while cid in seen:
                cid += "+"
            seen.add(cid)
            marks = []
            known = KNOWN_SIM_FINDINGS.get((model, case.label))
            if known:
                marks.append(pytest.mark.xfail(reason=known, strict=False))
            out.append(pytest.param(model, case, "", id=f"{model}-{cid}", marks=marks))
    return out


@dataclass
class SimOutcome:
    """One command line under one build."""

    build: str
    argv: list[str]
    returncode: int | None
    stdout: str
    stderr: str


def _strict_json_line(text: str) -> tuple[int, str]:
    """(the number of non-empty lines, "" or why the only one is not strict JSON)."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if len(lines) != 1:
        return len(lines), ""

    def no_constant(name: str) -> Any:
        raise ValueError(f"non-finite JSON number {name}")

    try:
        json.loads(lines[0], parse_constant=no_constant)
    except ValueError as e:
        return 1, f"{e}: {lines[0][:300]}"
    return 1, ""


def _check_outcome(o: SimOutcome) -> list[str]:
    """What is wrong with one run: a sanitizer report, a hang, an undocumented exit code, stdout not one strict JSON
    line when it ran (0, 3) or when it refused (1, 2; then with a status that is not ok)."""
    head = f"[{o.build}] {' '.join(o.argv)[:300]}"
    if o.returncode is None:
        return [f"{head}: did not finish within {SIM_TIMEOUT_S} s"]
    problems = []
    report = sanitizer_report(o.stderr)
    if report:
        problems.append(f"{head}: sanitizer report:\n    " + "\n    ".join(report))
    if o.returncode not in (0, 1, 2, 3):
        problems.append(f"{head}: exit {o.returncode} (documented: 0, 1, 2, 3); stderr: {o.stderr[-1500:]}")
        return problems
    n, bad = _strict_json_line(o.stdout)
    if bad:
        problems.append(f"{head}: exit {o.returncode}, stdout is not strict JSON: {bad}")
    if o.returncode in (0, 3) and n != 1:
        problems.append(f"{head}: exit {o.returncode} (ran) but {n} non-empty stdout lines, not one:"
                        f" {o.stdout[:500]!r}")
    if o.returncode in (1, 2) and n != 1:
        problems.append(f"{head}: exit {o.returncode} (refused) with {n} stdout lines, not its one JSON status object:"
                        f" {o.stdout[:500]!r}")
    elif o.returncode in (1, 2) and not bad and json.loads(o.stdout).get("status", "ok") == "ok":
        problems.append(f"{head}: exit {o.returncode} but its JSON status says ok: {o.stdout[:300]!r}")
    return problems


def _sim_outcomes(builds: Builds, model: str, case: fh.SimCase) -> list[Future[SimOutcome]]:
    """Each case's run under each build, submitted for every case of the model at once (so they overlap)."""
    cases = [p.values[1] for p in SIM_PARAMS if p.values[0] == model and p.values[1] is not None]
    futs = []
    with builds.sim_lock:
        for cc in COMPILERS:
            for build in BUILDS:
                if sanitizer_missing(cc, builds.scratch):
                    continue
                tag = f"{cc}-{build}"
                if (model, tag) not in builds.sim_started:
                    builds.sim_started.add((model, tag))
                    exes = builds.sanitized(model, cc, build)
                    tmp = builds.scratch / model / f"sim-{tag}"
                    tmp.mkdir(parents=True, exist_ok=True)
                    for c in cases:
                        builds.sim_results[(model, tag, c.label)] = builds.runner.submit(_run_sim, exes, tag, tmp, c)
                futs.append(builds.sim_results[(model, tag, case.label)])
    return futs


def _run_sim(exes: Future[Any], tag: str, tmp: Path, case: fh.SimCase) -> SimOutcome:
    exe = exes.result()["sim"]
    argv = [a.replace(fh.TMP, str(tmp)) for a in case.argv]
    try:
        res = _run([str(exe), *argv], timeout=SIM_TIMEOUT_S, env=SAN_ENV)
    except subprocess.TimeoutExpired as e:
        return SimOutcome(tag, argv, None, str(e.stdout or ""), str(e.stderr or ""))
    return SimOutcome(tag, argv, res.returncode, res.stdout, res.stderr)


SIM_PARAMS = _sim_params()


@pytest.mark.parametrize(("model", "case", "error"), SIM_PARAMS)
def test_sim_command_line(model: str, case: fh.SimCase | None, error: str, builds: Builds) -> None:
    if case is None:
        pytest.fail(f"{model}_sim's command line cannot be read: {error}", pytrace=False)
    futs = _sim_outcomes(builds, model, case)
    if not futs:
        pytest.skip("; ".join(sanitizer_missing(cc, builds.scratch) for cc in COMPILERS))
    problems = []
    for f in futs:
        try:
            problems += _check_outcome(f.result())
        except (BuildFailed, fh.HarnessError) as e:
            problems.append(f"{type(e).__name__}: {e}")
    assert not problems, f"{model}_sim, {case.label}:\n" + "\n".join(problems)


@pytest.mark.parametrize("model", [
    pytest.param(m, marks=[pytest.mark.xfail(reason=KNOWN_SILENT_REFUSALS[m], strict=False)]
                 if m in KNOWN_SILENT_REFUSALS else []) for m in MODELS])
def test_sim_refusals_say_why(model: str, builds: Builds) -> None:
    """Every command line that a driver refuses (exit 1 or 2) under any build puts a message on stderr."""
    cases = [p.values[1] for p in SIM_PARAMS if p.values[0] == model and p.values[1] is not None]
    if not cases:
        pytest.skip(f"{model}_sim's command line cannot be read")
    if all(sanitizer_missing(cc, builds.scratch) for cc in COMPILERS):
        pytest.skip("; ".join(sanitizer_missing(cc, builds.scratch) for cc in COMPILERS))
    silent = []
    for case in cases:
        for f in _sim_outcomes(builds, model, case):
            try:
                o = f.result()
            except (BuildFailed, fh.HarnessError) as e:
                pytest.fail(f"{type(e).__name__}: {e}", pytrace=False)
            if o.returncode in (1, 2) and not o.stderr.strip():
                silent.append(f"[{o.build}] {' '.join(o.argv)[:200]} -> exit {o.returncode}, stdout {o.stdout[:200]!r}")
    assert not silent, f"{len(silent)} refusals of {model}_sim with nothing on stderr:\n" + "\n".join(silent[:20])


# --------------------------------------------------------------------------------------------------------------
# The closed-loop runner <p>_batch.h (issue 19): sim_run, sim_run_stream, sim_batch and the small functions

BATCH_MODELS = [m for m in MODELS if (ROOT / "generated" / m / "c" / f"{m}_batch.h").is_file()]
BATCH_CALLS = int(os.environ.get("UNDERACT_FUZZ_BATCH_CALLS", "20000"))
BATCH_VALGRIND_CALLS = 1500
_batch_lock = threading.Lock()
_batch_exes: dict[tuple[str, str, str], Path] = {}


def _runtime_units(src: Path) -> list[str]:
    """The C runtime's sources in a generated folder (ua_*.c), by stem: the drivers and the runner link them."""
    return [f.stem for f in runtime_sources(src) if f.is_file()]


def _batch_exe(builds: Builds, model: str, cc: str, build: str) -> Path:
    """The batch harness of ``model`` built with ``cc`` (``plain``: gcc -O1 -g, for valgrind) and the real type;
    the sanitized ones link the objects of the module's sanitized builds (compiled once for every test here)."""
    key = (model, cc, build)
    units = (f"{model}_plant", f"{model}_ctrl", f"{model}_batch", *_runtime_units(builds.snapshot(model).src))
    objs = [] if cc == "plain" else [str(builds.scratch / model / f"san-{cc}-{build}" / f"{n}.o") for n in units]
    if objs:
        _result(builds.sanitized(model, cc, build))
    with _batch_lock:
        if key not in _batch_exes:
            snap = builds.snapshot(model)
            src = snap.src
            harness = src / f"fuzz_batch_{model}.c"
            if not harness.is_file():
                harness.write_text(fh.batch_harness_source(fh.load_api(src, model)), encoding="utf-8")
            exe = builds.scratch / model / f"fuzz-batch-{cc}-{build}"
            flags = [*WARN, *([f"-D{model.upper()}_FLOAT"] if build == "float" else []), f"-I{src}",
                     *(("-g", "-O1") if cc == "plain" else SANITIZE)]
            sources = [str(harness)] + (objs or [str(src / f"{n}.c") for n in units])
            _run_cc(["gcc" if cc == "plain" else cc, *flags, *sources, "-o", str(exe), "-lm"])
            _batch_exes[key] = exe
        return _batch_exes[key]


def _check_batch_summary(summary: dict[str, Any], model: str, calls: int, where: str) -> None:
    assert summary["calls"] >= calls, where
    assert set(summary["functions"]) == fh.batch_functions(ROOT / "generated" / model / "c", model), \
        f"<p>_batch.h declares other functions than the harness calls ({where})"
    never = sorted(f for f, n in summary["functions"].items() if n == 0)
    assert not never, f"never called ({where}): {never}"
    assert summary["abi_errors"] == 0, f"a *_size function disagrees with sizeof ({where})"
    assert summary["contract_errors"] == 0, f"contract broken ({where}): {summary['contract_first']}"
    ok, rejected = summary["status"][0], summary["status"][3]
    assert ok > 0 and rejected > 0, f"the fuzz reached no accepted or no refused run ({where}): {summary['status']}"
    for code in ("1012", "1013"):  # the counts past MAX_COUNT and the rows past the capacity were reached
        assert summary["reject_codes"][code] > 0, f"reject code {code} never reached ({where})"


BATCH_PARAMS = [(m, cc, b) for m in BATCH_MODELS for cc in COMPILERS for b in BUILDS]


@pytest.mark.parametrize(("model", "cc", "build"), BATCH_PARAMS, ids=["-".join(p) for p in BATCH_PARAMS])
def test_batch_fuzz_under_sanitizers(model: str, cc: str, build: str, builds: Builds,
                                     record_property: Callable[[str, object], None]) -> None:
    """Every function of <p>_batch.h, BATCH_CALLS calls over random and extreme settings, ASan + UBSan: no report,
    exit 0, no contract error (status, reject code, traj_rows <= capacity, stream rows, t_end, the batch count)."""
    why = sanitizer_missing(cc, builds.scratch)
    if why:
        pytest.skip(why)
    try:
        exe = _batch_exe(builds, model, cc, build)
    except BuildFailed as e:
        pytest.fail(f"BuildFailed: {e}", pytrace=False)
    seed = seed_for(model, "batch", cc, build)
    where = (f"{model}_batch, {cc}, {build}, seed {seed}, {BATCH_CALLS} calls; reproduce: {exe} {seed} "
             f"{BATCH_CALLS} with ASAN_OPTIONS/UBSAN_OPTIONS of this file")
    summary = _run_sanitized(exe, seed, BATCH_CALLS, max(120.0, BATCH_CALLS / 200), where)
    _check_batch_summary(summary, model, BATCH_CALLS, where)
    assert summary["real_bytes"] == (4 if build == "float" else 8)
    record_property("batch_fuzz_calls", summary["calls"])
    print(f"{model} {cc} {build}: {summary['calls']} calls, {summary['episodes']} episodes, status {summary['status']}")


@pytest.mark.parametrize("model", BATCH_MODELS)
def test_batch_valgrind_memcheck(model: str, builds: Builds) -> None:
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed: `make test` installs it with apt-get (needs root and network)")
    try:
        exe = _batch_exe(builds, model, "plain", "double")
    except BuildFailed as e:
        pytest.fail(f"BuildFailed: {e}", pytrace=False)
    seed = seed_for(model, "batch-valgrind")
    res = _run([*VALGRIND, str(exe), str(seed), str(BATCH_VALGRIND_CALLS)], timeout=600)
    assert res.returncode == 0, (f"valgrind memcheck ({model}_batch, seed {seed}, {BATCH_VALGRIND_CALLS} calls) "
                                 f"exit {res.returncode}:\n{res.stderr[-3000:]}")
    _check_batch_summary(json.loads(res.stdout), model, BATCH_VALGRIND_CALLS, f"{model} valgrind seed {seed}")


def test_batch_harness_finds_a_broken_capacity(tmp_path: Path) -> None:
    """The harness can fail: a <p>_batch.c that stores a row past traj_cap (and does not refuse a traj_dt the
    capacity cannot hold) is an ASan report, and its traj_rows above the capacity a contract error."""
    model = BATCH_MODELS[0]
    src = tmp_path / "src"
    shutil.copytree(ROOT / "generated" / model / "c", src)
    harness = fh.batch_harness_source(fh.load_api(src, model))  # from the manifest, before the C is broken
    batch_c = src / f"{model}_batch.c"
    text = batch_c.read_text(encoding="utf-8")
    guard = "  if (b->used >= b->cap) return;\n"
    assert guard in text
    check = "  if (code == 0 && s->traj_dt > 0 && row != NULL) code = traj_code(s, cap);\n"
    assert check in text
    batch_c.write_text(text.replace(guard, "  if (b->used >= b->cap + 1) return;\n")
                       .replace(check, "  (void)traj_code;\n")
                       .replace("  res->traj_rows = b.used; /*", "  res->traj_rows = b.used + (b.cap > 0); /*"),
                       encoding="utf-8")
    (src / f"fuzz_batch_{model}.c").write_text(harness, encoding="utf-8")
    exe = tmp_path / "fz"
    units = (f"{model}_plant", f"{model}_ctrl", f"{model}_batch", *_runtime_units(src), f"fuzz_batch_{model}")
    _run_cc(["gcc", *WARN, f"-I{src}", "-g", "-O1", *(str(src / f"{n}.c") for n in units), "-o", str(exe), "-lm"])
    res = _run([str(exe), "1", "3000"], timeout=120)
    # without sanitizers: the contract error, or malloc's own abort on the overrun heap block
    assert res.returncode != 0 or json.loads(res.stdout)["contract_errors"] > 0
    if not sanitizer_missing("gcc", tmp_path):
        _run_cc(["gcc", *WARN, f"-I{src}", *SANITIZE, *(str(src / f"{n}.c") for n in units), "-o", str(exe),
                 "-lm"])
        res = _run([str(exe), "1", "3000"], timeout=120, env=SAN_ENV)
        assert sanitizer_report(res.stderr), "a write past the trajectory went unseen by ASan"
