"""The firmware part of the ``lqr`` kind: the state-feedback driver's command line; the closed loop runs law lqr."""

from __future__ import annotations

from underact.firmware.kinds import Recipe, state_feedback_argv

RECIPE = Recipe(argv=state_feedback_argv, primary_law="lqr")
