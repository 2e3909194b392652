"""Controller kinds as plug-ins of synth: a kind name → the function that designs it and renders its report.

Keyed by kind, never by model: a model says which kind it wants (``Controller.kind``) and carries its own
weights and options. ``lq_servo`` and ``lqr`` share :mod:`synth.design`; ``oscillator`` is :mod:`synth.oscillator`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from underact.synth.errors import SynthError
from underact.synth.load import PlantModel
from underact.synth.params import choose_kind

#: kind → "module:function"; the function maps a PlantModel to (design.json document, design.md text).
KINDS: dict[str, str] = {
    "lq_servo": "underact.synth.kinds_lq:document",
    "lqr": "underact.synth.kinds_lq:document",
    "oscillator": "underact.synth.oscillator.kind:document",
}


def designer(kind: str) -> Callable[[PlantModel], tuple[dict[str, Any], str]]:
    """The design function of a controller kind."""
    if kind not in KINDS:
        raise SynthError(f"controller kind {kind!r} is unknown; use one of {', '.join(sorted(KINDS))}")
    module, func = KINDS[kind].split(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as e:
        raise SynthError(f"controller kind {kind!r} is not available in this installation ({e})") from e
    fn: Callable[[PlantModel], tuple[dict[str, Any], str]] = getattr(mod, func)
    return fn


def document(plant: PlantModel) -> tuple[dict[str, Any], str]:
    """design.json and design.md of a plant, by the kind its model asks for (or the default kind)."""
    kind = choose_kind(plant.controller, n_inputs=len(plant.inputs), n_outputs=len(plant.output_names))
    return designer(kind)(plant)
