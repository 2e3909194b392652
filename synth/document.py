"""The state-feedback designer's documents: :func:`underact.synth.design.design`, serialised and rendered.

The design part of the ``lq_servo`` and ``lqr`` kinds (``kinds/lq_servo/design.py``, ``kinds/lqr/design.py``).
"""

from __future__ import annotations

from typing import Any

from underact.synth import report, serialise
from underact.synth.design import design
from underact.synth.load import PlantModel


def document(plant: PlantModel) -> tuple[dict[str, Any], str]:
    """design.json (as a dict) and design.md."""
    doc = serialise.to_json(design(plant))
    return doc, report.render(doc)
