"""The FMU part of the ``lq_servo`` kind: state feedback, with the servo integrators w exposed as outputs."""

LOOP = "state_feedback"
INTEGRATORS = True
