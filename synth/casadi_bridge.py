"""SymPy → CasADi SX translation, node by node, sharing repeated subexpressions.

Only the operations an explicit mechanical ODE uses are translated; anything else is refused by name rather than
approximated. Numbers become doubles (a Rational p/q becomes float(p/q), correctly rounded).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import casadi as ca
import sympy as sp

from underact.synth.errors import ModelFileError

Leaf = ca.SX | float

_FUNCTIONS: dict[type, Callable[[Leaf], Leaf]] = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
    sp.Abs: ca.fabs, sp.sign: ca.sign, sp.asin: ca.asin, sp.acos: ca.acos, sp.atan: ca.atan,
    sp.sinh: ca.sinh, sp.cosh: ca.cosh, sp.tanh: ca.tanh,
}


class Translator:
    """Translate expressions over a fixed binding of SymPy symbols to CasADi SX entries or numbers."""

    def __init__(self, binding: Mapping[sp.Symbol, Leaf]) -> None:
        self._binding = dict(binding)
        self._cache: dict[sp.Basic, Leaf] = {}

    def __call__(self, e: sp.Basic) -> Leaf:
        """The CasADi value of ``e``."""
        hit = self._cache.get(e)
        if hit is not None:
            return hit
        out = self._node(e)
        self._cache[e] = out
        return out

    def matrix(self, m: sp.MatrixBase) -> ca.SX:
        """A SymPy matrix as a dense SX matrix of the same shape."""
        rows = [ca.horzcat(*[ca.SX(self(m[i, j])) for j in range(m.cols)]) for i in range(m.rows)]
        return ca.vertcat(*rows)

    def _node(self, e: sp.Basic) -> Leaf:
        if isinstance(e, sp.Symbol):
            if e not in self._binding:
                raise ModelFileError(f"symbol {e.name!r} has no value or CasADi variable; bind it as a parameter, "
                                     "state or input")
            return self._binding[e]
        if e.is_Number or isinstance(e, sp.NumberSymbol):
            return float(e)
        if isinstance(e, sp.Add):
            acc: Leaf = 0.0
            for a in e.args:
                acc = acc + self(a)
            return acc
        if isinstance(e, sp.Mul):
            acc = 1.0
            for a in e.args:
                acc = acc * self(a)
            return acc
        if isinstance(e, sp.Pow):
            base, expo = e.args
            if expo == sp.S.Half:
                return ca.sqrt(self(base))
            if expo.is_Integer:
                return self(base) ** int(expo)
            return self(base) ** self(expo)
        fn = _FUNCTIONS.get(type(e))
        if fn is not None:
            return fn(self(e.args[0]))
        raise ModelFileError(f"cannot translate {type(e).__name__} ({sp.sstr(e)[:60]}) to CasADi; extend "
                             "synth/casadi_bridge.py")
