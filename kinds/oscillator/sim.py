"""The sim part of the ``oscillator`` kind: its driver's runs and the model's studies (``sim/kinds/oscillator.py``)."""

from __future__ import annotations

from underact.sim.kinds.oscillator import run, run_document

__all__ = ["run", "run_document"]
