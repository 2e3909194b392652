"""The sweep stage's refusals: one line with the cause and the fix (exit 2, :mod:`underact.cli`)."""

from __future__ import annotations


class SweepError(ValueError):
    """A sweep that cannot run as asked: no such sweep, a scheduler that does not answer, a bad option."""
