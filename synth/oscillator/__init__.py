"""The oscillator kind's analysis: the van der Pol observer's harmonic balance and the Runge–Kutta–Gill coefficients.

:mod:`underact.synth.oscillator.harmonic` (locking, amplitude and phase), used by the kind's designer
(``kinds/oscillator/design.py``) and by a model's own studies; the oscillator design records its own source hash.
"""
