"""The ``oscillator`` controller kind: a van der Pol frequency observer that times a servoed coordinate's motion.

:mod:`underact.synth.oscillator.kind` builds design.json (``document``, registered in :mod:`underact.synth.kinds`),
:mod:`underact.synth.oscillator.harmonic` holds the observer's harmonic balance (locking, amplitude and phase) and the
Runge–Kutta–Gill coefficients, :mod:`synth.oscillator.markdown` the report. A subpackage so that its sources do not
enter ``synth.serialise.synth_sha256`` (which hashes ``synth/*.py`` only) and so leave the state-feedback designs'
design.json untouched; it records its own source hash.
"""
