"""``underact bench`` (issue 7): underact against the tools a user would use instead, for every registered model.

:mod:`~underact.bench.kernels` (each model's reduced right-hand side, full constrained dynamics and controller step,
against SymPy cse + C99, CasADi and NumPy, every variant checked against NumPy by :mod:`~bench.check` and timed by
:mod:`~bench.timing`; the controller kinds' explicit steps in :mod:`bench.kinds`), :mod:`~bench.closed_loop` (a
state-feedback model's first scenario, the compiled driver against SciPy), :mod:`~underact.bench.derivation` (every
stage's CLI per model, and :mod:`~underact.bench.lagranges`: sympy.physics.mechanics' LagrangesMethod on the same
declaration). ``python -m underact.bench [MODEL…]`` prints the tables (:mod:`~underact.bench.report`) and writes
``build/bench/bench.json`` and ``bench.md``.
"""
