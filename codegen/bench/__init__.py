"""``make bench`` (issue 7): underact against the tools a user would use instead, measured in one run.

:mod:`~codegen.bench.kernels` (generated-code speed and op counts, every variant checked against NumPy),
:mod:`~codegen.bench.closed_loop` (the 20 s §4.1 loop, compiled C against SciPy), :mod:`~codegen.bench.derivation`
(``derive`` and ``codegen`` times, and :mod:`~codegen.bench.lagranges`, sympy.physics.mechanics' LagrangesMethod
on the same ball–beam). ``python -m codegen.bench`` prints the table and writes ``build/bench/bench.json``.
"""
