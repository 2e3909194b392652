"""The design part of the ``lqr`` kind: the state-feedback designer of synth (design.json, design.md)."""

from __future__ import annotations

from underact.synth.document import document

__all__ = ["document"]
