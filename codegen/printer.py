"""The C99 printer of underact: a thin subclass of SymPy's, for a ``real_t`` chosen at compile time.

Every literal goes through a macro (``<P>R(0.5)`` expands to ``0.5`` or ``0.5f``) and every math function through
another (``<P>SIN(x)`` to ``sin`` or ``sinf``), so one generated source gives the double build and a float build
free of double promotion (``-Wdouble-promotion -Wconversion``). Floats print with 17 significant digits and so
round-trip. Small integer powers become products; ``x**-1`` a division. Symbols print through a name table
(``p_Ox`` → ``x[0]``, ``m_F`` → ``p->m_F``) and an unnamed symbol is refused, naming it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE, precedence

from underact.codegen.errors import UnboundSymbolError, UnsupportedOperationError

#: Integer exponents up to this are printed as repeated products (x*x*x), beyond it through the pow macro.
#: Sums of this many terms or more print as balanced trees (:meth:`RealCPrinter._balanced`).
BALANCE_MIN_TERMS = 4
MAX_PRODUCT_POWER = 4

#: The math functions the generated code may call, SymPy name → macro suffix (``<P>SIN`` → sin or sinf).
MATH_MACROS = {"sin": "SIN", "cos": "COS", "tan": "TAN", "asin": "ASIN", "acos": "ACOS", "atan": "ATAN",
               "atan2": "ATAN2", "exp": "EXP", "log": "LOG", "sqrt": "SQRT", "Abs": "FABS", "pow": "POW",
               "sinh": "SINH", "cosh": "COSH", "tanh": "TANH"}


def real_literal(value: float) -> str:
    """17 significant digits, always with a decimal point or exponent, so that it is a floating literal."""
    text = f"{value:.17g}"
    if "e" not in text and "." not in text and "n" not in text:
        text += ".0"
    return text


class RealCPrinter(C99CodePrinter):
    """C99 with literals and math functions behind the per-model macros ``<prefix>R``, ``<prefix>SIN``, ….

    ``names`` maps each input symbol to its C expression. Temporaries of the printed program are named too.
    """

    def __init__(self, *, names: Mapping[sp.Symbol, str], macro_prefix: str) -> None:
        super().__init__({"precision": 17, "contract": False, "strict": True})
        self._names = dict(names)
        self._prefix = macro_prefix

    def _lit(self, value: float) -> str:
        return f"{self._prefix}R({real_literal(value)})"

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        try:
            return self._names[expr]
        except KeyError:
            raise UnboundSymbolError(f"printing C ({self._prefix.lower()}…)", [expr.name], by="C function") from None

    def _print_Float(self, flt: sp.Float) -> str:
        v = float(flt)
        return self._lit(v) if v >= 0 else f"-{self._lit(-v)}"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return self._print_Float(sp.Float(int(expr)))

    def _print_Rational(self, expr: sp.Rational) -> str:
        return self._print_Float(sp.Float(expr, 20))

    def _print_NumberSymbol(self, expr: sp.NumberSymbol) -> str:
        return self._lit(float(expr))

    def _print_Pi(self, expr: sp.Expr) -> str:
        return self._lit(float(expr))

    def _print_Mul(self, expr: sp.Mul, **kwargs: Any) -> str:
        if not expr.free_symbols:
            return self._print_Float(sp.Float(expr.evalf(20), 20))
        # A lone denominator x**-k (2 ≤ k ≤ MAX_PRODUCT_POWER) prints as a product: it needs parentheses after
        # "/" (SymPy would print a/x*x, which C reads as (a/x)*x).
        dens = [a for a in expr.args if a.is_Pow and a.exp.is_Integer and a.exp < 0]
        if len(dens) == 1 and -MAX_PRODUCT_POWER <= int(dens[0].exp) <= -2:
            num = sp.Mul(*[a for a in expr.args if a is not dens[0]])
            den = self._print(sp.Pow(dens[0].base, -dens[0].exp))
            return f"{self.parenthesize(num, precedence(expr))}/({den})"
        # Numeric factors fold into one literal (2*pi*f → 6.28…*f), and a non-integer rational coefficient
        # multiplies (0.5*x), where SymPy would divide by its denominator.
        nums = [a for a in expr.args if a.is_number]
        if nums and (len(nums) > 1 or not (nums[0].is_Integer or nums[0] == -1)):
            c = float(sp.Mul(*nums).evalf(20))
            rest = sp.Mul(*[a for a in expr.args if not a.is_number])
            sign = "-" if c < 0 else ""
            return f"{sign}{self._lit(abs(c))}*{self.parenthesize(rest, precedence(expr), strict=True)}"
        return str(super()._print_Mul(expr, **kwargs))

    def _print_Add(self, expr: sp.Add, order: Any = None) -> str:
        if not expr.free_symbols:
            return self._print_Float(sp.Float(expr.evalf(20), 20))
        terms = list(self._as_ordered_terms(expr, order=order))
        if len(terms) < BALANCE_MIN_TERMS:
            return str(super()._print_Add(expr, order=order))
        # P − N with both sums balanced: one subtraction instead of a negation per negative term.
        pos = [t for t in terms if not t.could_extract_minus_sign()]
        neg = [-t for t in terms if t.could_extract_minus_sign()]
        if not neg:
            return self._balanced(pos)
        if not pos:
            return f"-({self._balanced(neg)})"
        p_text = self._balanced(pos)
        n_text = self._balanced(neg)
        if len(pos) > 1:
            p_text = f"({p_text})"
        if len(neg) == 1:
            return f"{p_text} - {self.parenthesize(neg[0], PRECEDENCE['Add'])}"
        return f"{p_text} - ({n_text})"

    def _balanced(self, terms: list[sp.Expr]) -> str:
        """A sum of terms as a balanced tree, ``(a + b) + (c + d)``.

        C evaluates a + b + c + d left to right, one chain of n − 1 dependent additions that the compiler may not
        reassociate without -ffast-math; the tree has about log₂ n levels, so its halves run in parallel.
        """
        if len(terms) == 1:
            return str(self._print(terms[0]))
        if len(terms) < BALANCE_MIN_TERMS:
            return str(super()._print_Add(sp.Add(*terms, evaluate=False), order="none"))
        mid = (len(terms) + 1) // 2
        return f"({self._balanced(terms[:mid])}) + ({self._balanced(terms[mid:])})"

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, e = expr.base, expr.exp
        if not expr.free_symbols:
            return self._print_Float(sp.Float(expr.evalf(20), 20))
        if e.is_Integer and 0 < abs(int(e)) <= MAX_PRODUCT_POWER:
            k = abs(int(e))
            b = self.parenthesize(base, PRECEDENCE["Mul"], strict=True)
            prod = "*".join([b] * k)
            if int(e) > 0:
                return prod
            return f"{self._lit(1.0)}/{prod if k == 1 else '(' + prod + ')'}"
        if e == sp.Rational(1, 2):
            return f"{self._prefix}SQRT({self._print(base)})"
        if e == -sp.Rational(1, 2):
            return f"{self._lit(1.0)}/{self._prefix}SQRT({self._print(base)})"
        return f"{self._prefix}POW({self._print(base)}, {self._print(e)})"

    def _print_math(self, expr: sp.Expr) -> str:
        name = type(expr).__name__
        return f"{self._prefix}{MATH_MACROS[name]}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Function(self, expr: sp.Expr) -> str:
        raise UnsupportedOperationError(type(expr).__name__, list(MATH_MACROS))

    _print_Max = _print_Min = _print_Piecewise = _print_Function


# SymPy binds every C99 math function it knows to its own printer; keep ours, refuse the others by name (they
# would bypass the macros, and so the float build).
for _attr in dir(C99CodePrinter):
    if _attr.startswith("_print_") and getattr(C99CodePrinter, _attr) is C99CodePrinter._print_math_func:
        setattr(RealCPrinter, _attr, RealCPrinter._print_Function)
for _name in MATH_MACROS:
    setattr(RealCPrinter, f"_print_{_name}", RealCPrinter._print_math)
