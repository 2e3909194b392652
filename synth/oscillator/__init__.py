"""Oscillator controllers (seed 000): the swing's eq. 15 check, the entrainment analysis and the design.

A subpackage so that its sources do not enter ``synth.serialise.synth_sha256`` (which hashes ``synth/*.py`` only)
and so leave the ball–beam design.json untouched.
"""
