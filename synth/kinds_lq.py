"""The ``lq_servo`` and ``lqr`` kinds: :func:`synth.design.design`, serialised and rendered."""

from __future__ import annotations

from typing import Any

from synth import report, serialise
from synth.design import design
from synth.load import PlantModel


def document(plant: PlantModel) -> tuple[dict[str, Any], str]:
    """design.json (as a dict) and design.md."""
    doc = serialise.to_json(design(plant))
    return doc, report.render(doc)
