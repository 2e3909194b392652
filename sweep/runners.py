"""One chunk of a sweep's runs, in a worker: simulate each case and turn it into a row of the results table.

A :class:`Chunk` is plain data (it travels to the workers). Per controller kind:

* ``lq_servo``, ``lqr``: :func:`underact.sweep.backend.run` (the adapter: status, contact extremes, output errors);
* ``oscillator``: the compiled driver ``<p>_sim SCENARIO - KEY=VALUE…`` with the case as overrides
  (``param.``, ``opt.``, ``x0.``, ``noise.``, ``seed``, ``law``), then
  :func:`~underact.kinds.oscillator.sim.run_metrics`.

A row is the case, the status and ``diverged``/``contact_lost`` flags, the scalar metrics flattened with dotted
names (``outputs.alpha_F.max_error_last_10pct``), ``success`` (finished, and every output named in the sweep's
``success`` within its tolerance over the last 10 % of the run) and the model's ``sweep_metrics`` plug-in's
columns. A run that diverges or loses contact is a row like any other.
"""

from __future__ import annotations

import functools
import json
import subprocess
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import fmt, kinds
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.derive import registry
from underact.sim import metrics as sim_metrics
from underact.sweep import backend


@dataclass(frozen=True)
class Chunk:
    """A batch of runs of one sweep: the cases and what running them needs."""

    model: str
    model_json: str
    design_json: str
    kind: str
    cases: tuple[dict[str, float], ...]
    success: tuple[tuple[str, float], ...]
    job: backend.StateFeedbackJob | None = None
    driver: str = ""
    scenario: str = ""
    law: str = ""
    overridable: tuple[str, ...] = ()
    duration: float = 0.0


@functools.lru_cache(maxsize=8)
def _artefacts(model_json: str, design_json: str) -> tuple[ModelArtefact, DesignArtefact]:
    m = load_model(Path(model_json))
    return m, load_design_for(Path(design_json), m)


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts to dotted keys; scalars (numbers, strings, bools, None) only, lists dropped."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out |= flatten(v, key + ".")
        elif v is None or isinstance(v, (bool, int, float, str)):
            out[key] = float(v) if isinstance(v, int) and not isinstance(v, bool) else v
    return out


def _row(chunk: Chunk, case: dict[str, float], status: str, metrics: dict[str, Any],
         cols: dict[str, np.ndarray], design: DesignArtefact) -> dict[str, Any]:
    row: dict[str, Any] = dict(case) | {"run": int(case["run"])}
    row |= {f"m.{k}": v for k, v in flatten(metrics).items() if k != "status"}
    row["status"] = status
    row["diverged"] = status == "diverged"
    row["contact_lost"] = status == "contact_lost"
    ok = status == "ok"
    for name, tol in chunk.success:
        e = metrics.get("outputs", {}).get(name, {}).get("max_error_last_10pct")
        ok = ok and e is not None and abs(float(e)) <= tol
    row["success"] = bool(ok)
    hook = registry.hook(chunk.model, "sweep_metrics") if chunk.model in registry.available() else None
    if hook is not None:
        row |= {f"model.{k}": v for k, v in hook(cols, case, design.doc).items()}
    return row


def _state_feedback(chunk: Chunk) -> list[dict[str, Any]]:
    _, d = _artefacts(chunk.model_json, chunk.design_json)
    if chunk.job is None:
        raise ValueError("a state-feedback chunk needs its job")
    rows = []
    for case, res in zip(chunk.cases, backend.run(chunk.job, chunk.cases), strict=True):
        met = {"t_end_s": res.status["t_end"], "fn_min_N": res.status["fn_min"],
               "mu_required": res.status["mu_required"], "outputs": res.outputs}
        rows.append(_row(chunk, case, str(res.status["status"]), met, res.columns or {}, d))
    return rows


def _oscillator(chunk: Chunk) -> list[dict[str, Any]]:
    m, d = _artefacts(chunk.model_json, chunk.design_json)
    oscillator = kinds.part(d.kind, "sim")  # the kind's sim part: its driver's runs and metrics
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "run.csv"
        for case in chunk.cases:
            settings = [f"{k}={v!r}" for k, v in case.items() if k.split(".")[0] in ("param", "opt", "x0", "noise")
                        and k in chunk.overridable]
            settings += [f"seed={int(case['seed'])}"] + ([f"law={chunk.law}"] if chunk.law else [])
            settings += [f"duration={chunk.duration!r}"] if chunk.duration > 0 else []
            res = subprocess.run([chunk.driver, chunk.scenario, str(csv), *settings], capture_output=True, text=True,
                                 check=False)
            if res.returncode not in (0, 3):
                raise RuntimeError(f"{Path(chunk.driver).name} {chunk.scenario} {' '.join(settings)} "
                                   f"{fmt.exit_status(res.returncode)}: {res.stderr.strip()}")
            status = json.loads(res.stdout.strip().splitlines()[-1])
            cols = sim_metrics.load_csv(csv)
            met = oscillator.run_metrics(cols, status, d.doc)
            rows.append(_row(chunk, case, str(status["status"]), met, cols, d))
    return rows


def prepare(chunk: Chunk) -> None:
    """Load what every chunk of this sweep uses (modules, artefacts, the shared library) into a worker's caches.

    The stage runs it once on every worker before it starts the clock (:func:`underact.sweep.cluster.run`): a worker's
    first import of SymPy, the artefacts and the library would otherwise be timed as compute.
    """
    _artefacts(chunk.model_json, chunk.design_json)
    if chunk.model in registry.available():
        registry.hook(chunk.model, "sweep_metrics")
    if chunk.job is not None:
        backend.prepare(chunk.job)


def run_chunk(chunk: Chunk) -> list[dict[str, Any]]:
    """The rows of one chunk (in case order)."""
    return _oscillator(chunk) if chunk.kind == "oscillator" else _state_feedback(chunk)
