"""The firmware part of the ``oscillator`` kind: its driver's command line, law PUMP; replay only.

The driver runs the servo-actuated plant; a closed loop on the target is not built for this kind yet.
"""

from __future__ import annotations

from underact.firmware.kinds import Recipe, oscillator_argv

RECIPE = Recipe(argv=oscillator_argv, primary_law="PUMP", closed_loop=False)
