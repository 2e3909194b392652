"""The sim part of the ``lqr`` kind: the state-feedback closed loops (:mod:`underact.sim.kinds.state_feedback`)."""

from __future__ import annotations

from underact.sim.kinds.state_feedback import run

__all__ = ["run"]
