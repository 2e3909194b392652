"""The firmware part of the ``lq_servo`` kind: the state-feedback driver's command line; the closed loop runs law 46.

Law 46 (seed 001 eq. 46) tracks the reference directly: the law the paper's results use.
"""

from __future__ import annotations

from underact.firmware.kinds import Recipe, state_feedback_argv

RECIPE = Recipe(argv=state_feedback_argv, primary_law="46")
