"""Controller kinds as plug-ins of synth: a kind's design part maps a plant to design.json and design.md.

Keyed by kind, never by model: a model says which kind it wants (``Controller.kind``) and carries its own
weights and options. The design part of each kind is ``kinds/<kind>/design.py`` (:mod:`underact.base.kinds`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from underact.base import kinds
from underact.synth.load import PlantModel
from underact.synth.params import choose_kind


def designer(kind: str) -> Callable[[PlantModel], tuple[dict[str, Any], str]]:
    """The design function of a controller kind."""
    fn: Callable[[PlantModel], tuple[dict[str, Any], str]] = kinds.part(kind, "design").document
    return fn


def document(plant: PlantModel) -> tuple[dict[str, Any], str]:
    """design.json and design.md of a plant, by the kind its model asks for (or the default kind)."""
    kind = choose_kind(plant.controller, n_inputs=len(plant.inputs), n_outputs=len(plant.output_names))
    return designer(kind)(plant)
