"""The ``lq_servo`` controller kind: state feedback with one integrator per output (seed 001, eqs. 40-46)."""
