"""Derivation and pipeline time (issue 7, items 3 and 4), each command in a fresh interpreter.

Per model, every stage's CLI into a temporary folder (:func:`pipeline`): ``python -m underact.derive --out T m`` (what
``underact derive`` runs: imports, the derivation with its simplifications, the audit, writing),
``python -m underact.synth
--out T m``, ``python -m underact.codegen --root T m``, the C build of T/m/c (``make all`` through :mod:`codegen.build`)
and ``python -m underact.sim --generated T --out T/build/m m --no-figures`` (its driver already built by the previous
stage; each model's build in T/build/m). Beside the CLI, the engine call alone (``derive.engine.derive`` on
the loaded model, :func:`engine_time`) and the peer, :mod:`underact.bench.lagranges` on the same model, under a timeout;
when it does not finish its figure is the timeout, reported as a lower bound.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from underact.base import project
from underact.codegen.build import BuildConfig, make

STAGES = ("derive", "synth", "codegen", "build", "sim")

_ENGINE = """
import json, sys, time
t0 = time.perf_counter()
from underact.derive import registry
from underact.derive.engine import derive
t1 = time.perf_counter()
model = registry.load(sys.argv[1])
t2 = time.perf_counter()
derive(model)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "load_s": t2 - t1, "engine_s": t3 - t2}))
"""


def _wall(cmd: list[str], *, timeout: float | None = None) -> tuple[float, subprocess.CompletedProcess[str]]:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=project.root(), capture_output=True, text=True, check=False,
                         timeout=timeout)
    if res.returncode != 0:
        tail = (res.stderr or res.stdout).strip().splitlines()[-1:] or ["no output"]
        raise RuntimeError(f"{' '.join(cmd[1:])} failed ({res.returncode}): {tail[0]}")
    return time.perf_counter() - t0, res


def pipeline(name: str, tmp: Path, *, cc: str, opt: str) -> dict[str, float]:
    """Seconds of each stage for one model, run in order into ``tmp`` (see the module docstring)."""
    py = sys.executable
    out: dict[str, float] = {}
    out["derive"], _ = _wall([py, "-m", "underact.derive", "--out", str(tmp), name])
    out["synth"], _ = _wall([py, "-m", "underact.synth", "--out", str(tmp), name])
    out["codegen"], _ = _wall([py, "-m", "underact.codegen", "--root", str(tmp), name])
    t0 = time.perf_counter()
    make(tmp / name / "c", tmp / "build" / name / "c", BuildConfig(cc=cc, opt=opt), "all")
    out["build"] = time.perf_counter() - t0
    out["sim"], _ = _wall([py, "-m", "underact.sim", "--generated", str(tmp), "--out", str(tmp / "build" / name), name,
                           "--no-figures"])
    return out


@dataclass(frozen=True)
class EngineTime:
    """In one interpreter: importing derive (and SymPy), building the model declaration, the engine call."""

    import_s: float
    load_s: float
    engine_s: float


def engine_time(name: str) -> EngineTime:
    """Time the engine alone for one model, in its own interpreter."""
    _, res = _wall([sys.executable, "-c", _ENGINE, name])
    doc = json.loads(res.stdout.strip().splitlines()[-1])
    return EngineTime(float(doc["import_s"]), float(doc["load_s"]), float(doc["engine_s"]))


@dataclass(frozen=True)
class PeerTime:
    """LagrangesMethod's seconds (whole process), or the timeout as a lower bound when it did not finish."""

    total_s: float
    finished: bool
    phases: dict[str, float]


def lagranges_time(name: str, *, timeout: float) -> PeerTime:
    """Run :mod:`underact.bench.lagranges` on one model in its own interpreter, bounded by ``timeout`` seconds."""
    try:
        wall, res = _wall([sys.executable, "-m", "underact.bench.lagranges", name], timeout=timeout)
    except subprocess.TimeoutExpired:
        return PeerTime(timeout, False, {})
    doc = json.loads(res.stdout.strip().splitlines()[-1])
    return PeerTime(wall, True, {k: float(v) for k, v in doc.items()} | {"wall_s": wall})
