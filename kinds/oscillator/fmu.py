"""The FMU part of the ``oscillator`` kind: its commands are set points of the model's servo actuators."""

LOOP = "servo"
INTEGRATORS = False
