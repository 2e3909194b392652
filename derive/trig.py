"""Canonical trigonometric polynomials: a fast, exact zero test and normal form for the engine's expressions.

Every sin and cos of a sum or an integer multiple is expanded (``expand_trig``), so only sin/cos of single
arguments remain; each argument a gets two generators s_a = sin a, c_a = cos a, and the expanded polynomial is
reduced modulo s_a² + c_a² − 1 by writing s_a^k = s_a^(k mod 2)(1 − c_a²)^⌊k/2⌋. The relations of distinct
arguments share no variable, so they form a Gröbner basis (lex, s_a > c_a) and the reduced polynomial is the unique
representative of its class: a polynomial in s, c is zero on the circle exactly when its representative is 0.

A zero representative is therefore a proof of ``e = 0``. A nonzero one proves ``e ≠ 0`` only when the arguments'
sines and cosines are algebraically independent of each other (e.g. not both sin x and sin(x/2)); :func:`is_zero`
settles that case by evaluating at random points and, when those cannot decide, by SymPy's ``simplify``.
"""

from __future__ import annotations

import random
from typing import Any

import sympy as sp
from sympy.polys.domains import QQ
from sympy.polys.polyerrors import CoercionFailed
from sympy.polys.rings import ring


def _generators(e: sp.Expr) -> tuple[sp.Expr, dict[sp.Basic, sp.Expr], list[tuple[sp.Symbol, sp.Symbol]]]:
    """``e`` with sin a → s_a, cos a → c_a; the back-substitution; and the (s_a, c_a) pairs."""
    args = sorted({f.args[0] for f in e.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
    fwd: dict[sp.Basic, sp.Expr] = {}
    back: dict[sp.Basic, sp.Expr] = {}
    pairs = []
    for a in args:
        s, c = sp.Dummy("s"), sp.Dummy("c")
        fwd[sp.sin(a)], fwd[sp.cos(a)] = s, c
        back[s], back[c] = sp.sin(a), sp.cos(a)
        pairs.append((s, c))
    return e.xreplace(fwd), back, pairs


def _reduce_term(t: sp.Expr, sines: set[sp.Symbol], cos_of: dict[sp.Symbol, sp.Symbol]) -> sp.Expr:
    """One monomial with every s_a^k (k ≥ 2) written s_a^(k mod 2)(1 − c_a²)^⌊k/2⌋."""
    factors = []
    changed = False
    for f in sp.Mul.make_args(t):
        base, k = f.as_base_exp()
        if base in sines and k.is_Integer and k >= 2:
            factors.append(base ** (k % 2) * (1 - cos_of[base] ** 2) ** (k // 2))
            changed = True
        else:
            factors.append(f)
    return sp.expand(sp.Mul(*factors)) if changed else t


def _reduce_expr(p: sp.Expr, pairs: list[tuple[sp.Symbol, sp.Symbol]]) -> sp.Expr:
    """The reduction on SymPy expressions: expand, then rewrite the monomials with a sine squared or higher."""
    sines = {s for s, _ in pairs}
    cos_of = dict(pairs)
    return sp.Add(*[_reduce_term(t, sines, cos_of) for t in sp.Add.make_args(sp.expand(p))])


def _reduce_ring(p: sp.Expr, pairs: list[tuple[sp.Symbol, sp.Symbol]]) -> sp.Expr | None:
    """The same reduction in a sparse polynomial ring over QQ (much faster than expanding expressions).

    None when ``p`` is not a polynomial with rational coefficients in its free symbols (a float, π, a root or a
    negative power): the caller then reduces the expression itself.
    """
    if p.has(sp.Float):
        return None
    gens = sorted(p.free_symbols | {g for pair in pairs for g in pair}, key=sp.default_sort_key)
    try:
        R = ring(gens, QQ)[0]
        P = R.from_expr(p)
    except (ValueError, CoercionFailed):
        return None
    index = {g: i for i, g in enumerate(gens)}
    pos = [(index[s], index[c]) for s, c in pairs]
    kept: dict[tuple[int, ...], Any] = {}
    rewritten = []
    for monom, coeff in P.terms():
        if all(monom[i] < 2 for i, _ in pos):
            kept[monom] = coeff
            continue
        m = list(monom)
        factor = R.one
        for i, j in pos:
            if m[i] >= 2:
                factor *= (1 - R.gens[j] ** 2) ** (m[i] // 2)
                m[i] %= 2
        rewritten.append(R({tuple(m): coeff}) * factor)
    return sum(rewritten, R(kept)).as_expr()


def reduce_poly(e: sp.Expr) -> sp.Expr:
    """The canonical representative of a polynomial in sines and cosines (see the module docstring).

    The result is expanded, with sin and cos of single arguments only and no sine squared or higher.
    """
    e = sp.expand_trig(sp.sympify(e))
    if not e.has(sp.sin, sp.cos):
        return sp.expand(e)
    p, back, pairs = _generators(e)
    r = _reduce_ring(p, pairs)
    return (r if r is not None else _reduce_expr(p, pairs)).xreplace(back)


def canonical(e: sp.Expr) -> sp.Expr:
    """num/den over one denominator, each reduced by :func:`reduce_poly`; 0 when the numerator reduces to 0."""
    num, den = sp.fraction(sp.together(sp.sympify(e)))
    num = reduce_poly(num)
    if num == 0:
        return sp.Integer(0)
    return num / reduce_poly(den)


def _sign(s: sp.Symbol, rng: random.Random) -> int:
    """A sign the symbol's assumptions allow (positive symbols stay positive), else a random one."""
    if s.is_nonnegative:
        return 1
    if s.is_nonpositive:
        return -1
    return rng.choice((-1, 1))


def _numerically_nonzero(e: sp.Expr, *, points: int = 3) -> bool:
    """Whether ``e`` is clearly nonzero at one of a few seeded random points, evaluated term by term to 30 digits.

    Each symbol takes a magnitude in [0.5, 1.5] with a sign its assumptions allow (positive symbols stay positive).
    """
    syms = sorted(e.free_symbols, key=sp.default_sort_key)
    if any(s.is_integer for s in syms):  # random reals would leave the domain the expression was simplified on
        return False
    rng = random.Random(20261213)
    terms = sp.Add.make_args(sp.expand(e))
    for _ in range(points):
        at = {s: sp.Float(_sign(s, rng) * rng.uniform(0.5, 1.5), 30) for s in syms}
        try:
            vals = [complex(t.xreplace(at).evalf(30)) for t in terms]
        except (TypeError, ValueError):  # a term with no numeric value (an undefined function): cannot decide
            return False
        scale = max((abs(v) for v in vals), default=0.0)
        if abs(sum(vals)) > 1e-12 * max(scale, 1e-300):
            return True
    return False


def is_zero(e: sp.Basic) -> bool:
    """Whether a scalar or matrix expression is identically zero, by proof.

    True only when the canonical numerator (:func:`canonical`) is 0 or SymPy's ``simplify`` returns 0. False when
    the representative is nonzero and so is the expression at a random point (a proof of ``e ≠ 0``), or when
    neither decides and ``simplify`` does not reach 0.
    """
    if isinstance(e, sp.MatrixBase):
        return all(is_zero(x) for x in e)
    e = sp.sympify(e)
    if e == 0:
        return True
    num = reduce_poly(sp.fraction(sp.together(e))[0])
    if num == 0:
        return True
    if _numerically_nonzero(num):
        return False
    return bool(sp.simplify(sp.trigsimp(e)) == 0)
