"""Controller kinds as plug-ins of the sim stage: each runs its closed loops and returns metrics.json's runs.

``run(ctx: SimContext) -> dict`` in each kind's sim part (``kinds/<kind>/sim.py``); keyed by kind, never by
model. A kind whose model studies add entries of their own to metrics.json (the oscillator kind) also defines
``run_document(ctx) -> dict``, which returns ``{"runs": …}`` and those entries; sim.run prefers it. The
state-feedback kinds share :mod:`underact.sim.kinds.state_feedback`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from underact.base import kinds
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.spec import CodegenSpec


@dataclass(frozen=True, eq=False)
class SimContext:
    """One model's simulation: its artefacts, declarations, the compiled driver and where results go."""

    model: ModelArtefact
    design: DesignArtefact
    spec: CodegenSpec
    exe: Path
    out: Path
    plant: str
    log_every: int
    figures: bool


def module(kind: str) -> ModuleType:
    """The sim part of a controller kind (``kinds/<kind>/sim.py``, :func:`underact.base.kinds.part`)."""
    return kinds.part(kind, "sim")
