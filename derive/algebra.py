"""The engine's exact algebra: canonical simplification of its expressions and small dense symbolic solves.

Split out of :mod:`derive.engine` (which re-exports :func:`simp`, :func:`simp_matrix` and :func:`solve_linear`) so
that the nonholonomic reduction (:mod:`derive.nonholonomic`) uses the same simplification without an import cycle.
"""

from __future__ import annotations

import functools
from typing import Any

import sympy as sp
from sympy.matrices import dotprodsimp

from underact.derive.trig import canonical, reduce_poly

#: Expressions with more operations than this are kept as they are: expanding a large rational expression (λ, or a
#: product of unsimplified inverses) multiplies its terms and rarely shrinks it; the C printer's CSE handles it.
SIMPLIFY_OPS_LIMIT = 400


#: The determinant an adjugate solve divides by is simplified up to this size: it is one scalar, a polynomial in
#: the entries, and its simplified form (often trigonometry-free) is what keeps the solution small.
DET_OPS_LIMIT = 2000


def simp(e: sp.Expr) -> sp.Expr:
    """The engine's canonical simplification of one scalar expression (deterministic for a given SymPy).

    Over one denominator, numerator and denominator are each brought to their canonical trigonometric polynomial
    (:func:`derive.trig.reduce_poly`: sines and cosines of single arguments, no sine squared), then common factors
    are cancelled and the numeric and monomial content pulled out. A zero numerator gives exactly 0.
    """
    return _simp(sp.sympify(e))


@functools.lru_cache(maxsize=4096)
def _simp(e: sp.Expr) -> sp.Expr:
    """:func:`underact.simp` of a SymPy expression; a pure function, so an entry met twice is simplified once."""
    if sp.count_ops(e) > SIMPLIFY_OPS_LIMIT:
        return e
    if any(p.exp.is_negative for p in e.atoms(sp.Pow)):
        num, den = sp.fraction(sp.together(e))
    else:  # no denominator: the reduction expands the numerator anyway
        num, den = e, sp.Integer(1)
    num = reduce_poly(num)
    if num == 0:
        return sp.Integer(0)
    den = reduce_poly(den)
    return sp.factor_terms(sp.cancel(num / den)) if den != 1 else sp.factor_terms(num)


def simp_matrix(m: sp.Matrix) -> sp.Matrix:
    """Apply :func:`underact.simp` to every entry."""
    return m.applyfunc(simp)


def det_berkowitz(M: sp.Matrix) -> sp.Expr:
    """det M by Berkowitz, unsimplified (SymPy would otherwise run ``dotprodsimp`` on every 2×2 and 3×3 minor)."""
    with dotprodsimp(False):
        return M.det(method="berkowitz")


def adjugate_berkowitz(M: sp.Matrix) -> sp.Matrix:
    """adj M by Berkowitz cofactors, unsimplified (see :func:`det_berkowitz`)."""
    with dotprodsimp(False):
        return M.adjugate(method="berkowitz")


def _simplified_adjugate(M: sp.Matrix) -> sp.Matrix:
    """adj M with every cofactor simplified; for a symmetric M only the upper triangle is computed."""
    n = M.rows
    if not M.is_symmetric(simplify=False):
        return simp_matrix(adjugate_berkowitz(M))
    adj = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            minor = M.copy()
            minor.row_del(j)
            minor.col_del(i)
            adj[i, j] = adj[j, i] = simp((-1) ** (i + j) * det_berkowitz(minor))
    return adj


def solve_linear(M: sp.Matrix, b: sp.Matrix, *, simplify: bool = True) -> sp.Matrix:
    """M⁻¹b by the adjugate over a once-simplified determinant (small dense symbolic M).

    With ``simplify=False`` nothing is simplified: for systems whose solution is too large to be worth it (the
    C printer's CSE and a numeric solve handle those). Otherwise the cofactors are simplified, the determinant is
    expanded from them along the first row, reduced and factored once (up to :data:`DET_OPS_LIMIT` operations),
    and every entry of adj(M)·b / det is simplified.
    """
    if M.is_diagonal():
        out = sp.Matrix(b.rows, b.cols, lambda i, j: b[i, j] / M[i, i])
        return simp_matrix(out) if simplify else out
    if not simplify:
        return adjugate_berkowitz(M) * b / det_berkowitz(M)
    adj = _simplified_adjugate(M)
    det = (M[0, :] * adj[:, 0])[0, 0]  # Laplace expansion along the first row, from the simplified cofactors
    if sp.count_ops(det) <= DET_OPS_LIMIT:
        det = sp.factor(canonical(det))
    return (adj * b).applyfunc(lambda e: simp(e / det))


def unit_rows(S: sp.Matrix) -> dict[int, int]:
    """Speed index i → coordinate index j for the rows of S that are the unit row e_i (q̇_j = ν_i)."""
    out: dict[int, int] = {}
    for j in range(S.rows):
        row = list(S[j, :])
        ones = [i for i, e in enumerate(row) if e == 1]
        if len(ones) == 1 and all(e == 0 for i, e in enumerate(row) if i != ones[0]):
            out.setdefault(ones[0], j)
    return out


def svd_at_random_points(M: sp.Matrix, values: dict[sp.Symbol, float], *, points: int = 3) -> tuple[Any, Any] | None:
    """The rank test of a matrix for every state: None when it has full rank at one of a few random states.

    Otherwise the SVD (singular values, right singular vectors) at the last, M taken at the parameter ``values``.
    A symbolic determinant or rank of a dense trigonometric matrix is slow to simplify; an identically singular
    matrix is singular at every point, so three random points decide it (with probability one) in milliseconds.
    Each free symbol is drawn uniformly from [-1, 1]; full rank means σ_min > 1e-12 σ_max.
    """
    import numpy as np

    syms = sorted(M.free_symbols - set(values), key=sp.default_sort_key)
    Mp = M.subs(values)
    rng = np.random.default_rng(20261213)
    for _ in range(points):
        at = {s: sp.Float(v) for s, v in zip(syms, rng.uniform(-1.0, 1.0, len(syms)), strict=True)}
        Mn = np.array(Mp.xreplace(at).evalf(), dtype=float)  # a few small matrices: cheaper than lambdify
        sv = np.linalg.svd(Mn, compute_uv=False)
        if sv[-1] > 1e-12 * max(sv[0], 1e-300):
            return None
    _, sv, vt = np.linalg.svd(Mn)
    return sv, vt
