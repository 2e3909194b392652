"""The ``oscillator`` controller kind: entrainment through a van der Pol frequency observer (seed 000)."""
