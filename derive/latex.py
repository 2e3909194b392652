r"""LaTeX of engine expressions, with velocity symbols printed as dots (``phi_F_dot`` → \\dot{\\phi}_{F})."""

from __future__ import annotations

import sympy as sp


def _symbol_names(e: sp.Basic) -> dict[sp.Symbol, str]:
    names: dict[sp.Symbol, str] = {}
    for s in e.free_symbols:
        if not isinstance(s, sp.Symbol):
            continue
        for suffix, accent in (("_ddot", "\\ddot"), ("_dot", "\\dot")):
            if s.name.endswith(suffix):
                base = sp.latex(sp.Symbol(s.name[: -len(suffix)]))
                head, _, sub = base.partition("_")
                names[s] = f"{accent}{{{head}}}" + (f"_{sub}" if sub else "")
                break
    return names


def tex(e: sp.Basic) -> str:
    """LaTeX of an expression or matrix (square-bracket matrices)."""
    return sp.latex(e, mat_delim="[", mat_str="matrix", symbol_names=_symbol_names(sp.sympify(e)))
