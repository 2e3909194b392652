"""The FMU part of the ``lqr`` kind: the controller reads the plant state and commands the plant input."""

LOOP = "state_feedback"
INTEGRATORS = False
