"""The root of every error a stage raises for an input it refuses: :class:`UnderactError`.

Each stage's errors subclass it (``ModelError`` of derive, ``SynthError``, ``CodegenError`` with the simulator's,
firmware's and the FMU's, ``SweepError``, and ``ArtefactParseError`` of an artefact that does not parse), so the
command line tells a refused input (one line, exit 2) from a fault of the tool with one ``isinstance``. A message
names the cause and the fix; it is one line.
"""

from __future__ import annotations


class UnderactError(ValueError):
    """An input a stage refuses: the message says what is wrong and how to fix it."""


class ArtefactParseError(UnderactError):
    """Text that is not srepr of whitelisted SymPy nodes: a damaged artefact or one not written by underact."""
