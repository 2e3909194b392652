"""Domain exceptions of the codegen stage: each message says what is wrong and how to fix it."""

from __future__ import annotations

from underact.base.errors import UnboundSymbolError, UnderactError

__all__ = ["ArtefactError", "BindingError", "CodegenError", "CompileError", "UnboundSymbolError",
           "UnsupportedOperationError"]


class CodegenError(UnderactError):
    """An artefact or request that the code generator cannot turn into C."""


class UnsupportedOperationError(CodegenError):
    """An expression uses a function the generated C has no macro for (it would bypass the float build)."""

    def __init__(self, name: str, supported: list[str]) -> None:
        super().__init__(f"the function {name} has no C macro in codegen.printer.MATH_MACROS (supported: "
                         f"{', '.join(sorted(supported))}); add one there, or rewrite the model without it")
        self.name = name


class ArtefactError(CodegenError):
    """model.json or design.json is missing, stale or lacks a key the generator needs."""


class CompileError(CodegenError):
    """A C compiler rejected generated code (the compiler's message is attached)."""


class BindingError(CodegenError):
    """A compiled library that is not the one the binding was asked to load (real type, model, design, sizes)."""
