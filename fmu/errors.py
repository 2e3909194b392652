"""Domain exception of the fmu stage: a request the FMU builder refuses, with cause and fix."""

from __future__ import annotations

from underact.codegen.errors import CodegenError


class FmuError(CodegenError):
    """An FMU that cannot be built from the artefacts given (unknown model, missing or stale C, unsupported kind).

    A :class:`underact.codegen.errors.CodegenError`, so every stage's command line reports it as bad input (exit 2).
    """
