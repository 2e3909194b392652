"""A generated C function: its signature, its documentation, the program it prints and the C names of its inputs.

:func:`render` prints one through :class:`~underact.codegen.printer.RealCPrinter`; :class:`Names` builds the symbol → C
expression table from the function's arguments (a state vector ``x[i]``, a parameter struct ``p->m_F``, …).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import sympy as sp

from underact.codegen.printer import RealCPrinter
from underact.codegen.program import Program, print_body


@dataclass(frozen=True)
class CFunction:
    """One C function. ``returns`` is the C return type (``void``, or the real type for a scalar output).

    ``body``, when given, is a hand-written body (loops, clipping) printed instead of ``program`` (then empty).
    """

    name: str
    args: tuple[str, ...]
    doc: str
    program: Program
    names: tuple[tuple[sp.Symbol, str], ...]
    returns: str = "void"
    static: bool = False
    body: str = ""

    def signature(self) -> str:
        """``void name(args)``."""
        storage = "static " if self.static else ""
        return f"{storage}{self.returns} {self.name}({', '.join(self.args)})"


class Names:
    """Accumulates the symbol → C expression table of a function's inputs."""

    def __init__(self) -> None:
        self._table: dict[sp.Symbol, str] = {}

    def array(self, c_name: str, symbols: Iterable[sp.Symbol], offset: int = 0) -> Names:
        """``symbols[i]`` is ``c_name[offset + i]``."""
        for i, s in enumerate(symbols):
            self._add(s, f"{c_name}[{offset + i}]")
        return self

    def fields(self, c_ptr: str, symbols: Iterable[sp.Symbol]) -> Names:
        """``s`` is ``c_ptr->s.name``."""
        for s in symbols:
            self._add(s, f"{c_ptr}->{s.name}")
        return self

    def scalar(self, s: sp.Symbol, c_name: str) -> Names:
        """``s`` is the scalar argument ``c_name``."""
        self._add(s, c_name)
        return self

    def _add(self, s: sp.Symbol, c: str) -> None:
        if s in self._table and self._table[s] != c:
            raise ValueError(f"symbol {s.name} bound twice: {self._table[s]} and {c}")
        self._table[s] = c

    def table(self) -> tuple[tuple[sp.Symbol, str], ...]:
        """The table, ordered by C name (so that it is canonical)."""
        return tuple(sorted(self._table.items(), key=lambda kv: kv[1]))

    @property
    def symbols(self) -> set[sp.Symbol]:
        """The bound symbols."""
        return set(self._table)


def render(fn: CFunction, *, macro_prefix: str, real_t: str) -> str:
    """The definition of ``fn``: documentation comment, signature, body."""
    names = dict(fn.names)
    names.update({s: s.name for s in fn.program.temp_symbols})
    printer = RealCPrinter(names=names, macro_prefix=macro_prefix)
    body = fn.body or print_body(fn.program, printer, real_t=real_t)
    unused = [a for a in (_arg_name(x) for x in fn.args) if not re.search(rf"\b{a}\b", body)]
    if unused:  # after the declarations of the temporaries, so that the body stays C89 (no mixed declarations)
        lines = body.split("\n")
        at = max((i + 1 for i, line in enumerate(lines) if line.startswith("  const ")), default=0)
        lines[at:at] = [f"  (void){a};" for a in unused]
        body = "\n".join(lines)
    doc = "\n".join(f" * {line}".rstrip() for line in fn.doc.splitlines())
    return f"/*\n{doc}\n */\n{fn.signature()}\n{{\n{body}\n}}\n"


def _arg_name(decl: str) -> str:
    m = re.search(r"(\w+)\s*(\[[^\]]*\])?\s*$", decl)
    if m is None:
        raise ValueError(f"cannot find the parameter name in {decl!r}")
    return m.group(1)


def prototype(fn: CFunction) -> str:
    """The declaration of ``fn`` for a header, with its documentation."""
    doc = "\n".join(f" * {line}".rstrip() for line in fn.doc.splitlines())
    return f"/*\n{doc}\n */\n{fn.signature()};\n"


def outputs(c_name: str, exprs: Sequence[sp.Expr], offset: int = 0) -> list[tuple[str, sp.Expr]]:
    """``[(c_name[offset + i], e_i)]``."""
    return [(f"{c_name}[{offset + i}]", e) for i, e in enumerate(exprs)]
