"""The sweep stage's refusals: one line with the cause and the fix (exit 2, :mod:`underact.base.cli`)."""

from __future__ import annotations

from underact.base.errors import UnderactError


class SweepError(UnderactError):
    """A sweep that cannot run as asked: no such sweep, a scheduler that does not answer, a bad option."""
