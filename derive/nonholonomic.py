"""Nonholonomic reduction: speeds ν and a basis S(q) of the null space of A(q), so that q̇ = S(q)ν.

A model whose velocity constraints A(q)q̇ = 0 no map q = q(x_c) integrates (rolling without slipping on a plane)
declares a :class:`~underact.derive.model.NullSpace`: its speeds ν (n − m of them) and, optionally, the basis S(q). The
engine then reduces the dynamics to Maggi's (Kane's) form in (q, ν); this module checks the declaration, chooses S
when none is given, and proves what the reduction needs: A·S = 0 (in :mod:`underact.derive.engine`, as for control
variables) and that S has full column rank.

Choice of S (``S=None``): the constraints are solved for m dependent velocities q̇_D in terms of the n − m others,
q̇_D = −A_D⁻¹ A_I q̇_I, so that S has the unit rows of the independent velocities and ν = q̇_I. The dependent columns
D are the pivot set whose minor det A_D is not identically zero, preferring (in this order) a minor free of q (S is
then defined at every q), the fewest operations in the simplified S, and the lexicographically first columns. When
every speed is the velocity symbol of a coordinate (``speeds=(theta_dot, ...)``), those name the independent
velocities and no choice is made.
"""

from __future__ import annotations

import itertools

import sympy as sp

from underact.derive.algebra import adjugate_berkowitz, det_berkowitz, simp, svd_at_random_points, unit_rows
from underact.derive.errors import DimensionError, ModelError, NullSpaceRankError, UnboundSymbolError
from underact.derive.model import MechanicalModel
from underact.derive.symbols import acceleration_of
from underact.derive.trig import canonical, is_zero

#: At most this many pivot sets (the smallest minors first) have their S built and compared.
MAX_CANDIDATES = 64


def validate(model: MechanicalModel, m: int) -> None:
    """Check a NullSpace declaration against the model's n coordinates and m constraints (no-op without one)."""
    ns = model.null_space
    if ns is None:
        return
    n = len(model.q)
    if model.control is not None:
        raise ModelError("declare either control variables (ControlVariables, for constraints that q = q(x_c) "
                         "integrates) or a NullSpace (for nonholonomic constraints), not both")
    if m == 0:
        raise ModelError("a NullSpace parametrises the velocities allowed by constraints A(q)q̇ = 0, and the model "
                         "declares none; drop null_space (the reduced model is then the full one) or declare "
                         "constraints_A")
    k = n - m
    if len(ns.speeds) != k:
        raise DimensionError("null_space.speeds", expected=(k,), actual=(len(ns.speeds),),
                             fix=f"{n} coordinates with {m} velocity constraints leave {k} independent velocities: "
                                 "declare that many speeds")
    if len(set(ns.speeds)) != k:
        raise ModelError("the speeds ν of the NullSpace must be distinct symbols")
    if ns.meaning and len(ns.meaning) != k:
        raise DimensionError("null_space.meaning", expected=(k,), actual=(len(ns.meaning),),
                             fix="give one meaning per speed, or none")
    taken = set(model.parameter_symbols) | set(model.q) | set(model.inputs)
    clash = sorted(s.name for s in ns.speeds if s in taken)
    if clash:
        raise ModelError(f"speed(s) {', '.join(clash)} reuse the symbol of a parameter, coordinate or input; give "
                         "each speed its own symbol, or the velocity symbol of the coordinate whose velocity it is")
    named = [s for s in ns.speeds if s in model.qd]
    if ns.S is None:
        if named and len(named) != k:
            raise ModelError("with S=None either every speed is the velocity symbol of a coordinate (they name the "
                             "independent velocities) or none is (the engine chooses them); give S to mix both")
        return
    if ns.S.shape != (n, k):
        raise DimensionError("null_space.S", expected=(n, k), actual=tuple(ns.S.shape),
                             fix="S has one row per coordinate and one column per speed")
    extra = sorted(s.name for s in ns.S.free_symbols - set(model.parameter_symbols) - set(model.q))
    if extra:
        raise UnboundSymbolError("the null-space basis S(q)", extra, by="model")
    for i, s in enumerate(ns.speeds):
        if s in named:
            j = model.qd.index(s)
            unit = sp.Matrix([[int(c == i) for c in range(k)]])
            if not is_zero(ns.S[j, :] - unit):
                raise ModelError(f"speed {s.name} is the velocity of {model.q[j].name}, but row {j} of S is "
                                 f"{list(ns.S[j, :])}, not the unit row e_{i} that makes {s.name} = ν_{i}; rename "
                                 "the speed or correct S")


def _basis_on(A: sp.Matrix, indep: tuple[int, ...], dep: tuple[int, ...], det: sp.Expr) -> sp.Matrix:
    """S with unit rows on ``indep`` and q̇_D = −A_D⁻¹ A_I q̇_I on ``dep`` (det = det A_D, not zero)."""
    m, n = A.shape
    dependent = (-(adjugate_berkowitz(A[:, list(dep)]) * A[:, list(indep)]) / det).applyfunc(simp)
    S = sp.zeros(n, n - m)
    for i, j in enumerate(indep):
        S[j, i] = 1
    for r, j in enumerate(dep):
        S[j, :] = dependent[r, :]
    return S


def choose_basis(A: sp.Matrix, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...],
                 speeds: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """A basis S(q) of the null space of A(q), chosen as the module docstring says (ν_i = q̇ of ``indep[i]``)."""
    m, n = A.shape
    if all(s in qd for s in speeds):
        indep = tuple(qd.index(s) for s in speeds)
        dep = tuple(j for j in range(n) if j not in indep)
        det = canonical(det_berkowitz(A[:, list(dep)]))
        if is_zero(det):
            raise ModelError(f"the speeds {', '.join(s.name for s in speeds)} name independent velocities, but the "
                             f"minor of A on the other columns ({', '.join(q[j].name for j in dep)}) is identically "
                             "zero: A q̇ = 0 does not determine those velocities from them; name other velocities, "
                             "or give S")
        return _basis_on(A, indep, dep, det)
    candidates = []
    for dep in itertools.combinations(range(n), m):
        det = canonical(det_berkowitz(A[:, list(dep)]))
        if not is_zero(det):
            candidates.append((bool(det.free_symbols & set(q)), sp.count_ops(det), dep, det))
    if not candidates:
        raise ModelError("every m×m minor of A(q) is identically zero: the constraints are dependent; remove the "
                         "redundant rows of A")
    candidates.sort(key=lambda c: (c[0], c[1], c[2]))
    best: tuple[tuple[bool, int, tuple[int, ...]], sp.Matrix] | None = None
    for depends_on_q, _, dep, det in candidates[:MAX_CANDIDATES]:
        indep = tuple(j for j in range(n) if j not in dep)
        S = _basis_on(A, indep, dep, det)
        key = (depends_on_q, sum(int(sp.count_ops(e)) for e in S), dep)
        if best is None or key < best[0]:
            best = (key, S)
    assert best is not None
    return best[1]


def require_full_rank(S: sp.Matrix, model: MechanicalModel) -> None:
    """Refuse an S whose columns are dependent at every q (:func:`derive.algebra.svd_at_random_points`)."""
    found = svd_at_random_points(S, model.parameter_values())
    if found is None:
        return
    sv, vt = found
    speeds = model.null_space.speeds if model.null_space is not None else ()
    combo = " ".join(f"{c:+.3g}·{s.name}" for c, s in zip(vt[-1], speeds, strict=False))
    raise NullSpaceRankError(
        f"the null-space basis S(q) does not have full column rank {S.cols}: at random states its singular values "
        f"are {', '.join(f'{v:.3g}' for v in sv)}, and S·ν = 0 for ν = {combo}, so the speeds do not parametrise "
        f"every admissible velocity; give S {S.cols} independent columns (or S=None for the engine to choose)"
    )


def rate_name(speed: sp.Symbol, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...]) -> str:
    """The name of a speed's time derivative: ``<q>_ddot`` for the velocity of a coordinate, else ``<ν>_dot``."""
    return acceleration_of(q[qd.index(speed)]).name if speed in qd else f"{speed.name}_dot"


def basis_origin(model: MechanicalModel, A: sp.Matrix, S: sp.Matrix) -> str:
    """How S was obtained, for the report: declared, or which velocities the engine solved for and on what minor."""
    ns = model.null_space
    if ns is None:
        return ""
    if ns.S is not None:
        return "S declared by the model"
    indep = set(unit_rows(S).values())
    dep = [j for j in range(S.rows) if j not in indep]
    det = sp.factor(canonical(det_berkowitz(A[:, dep])))
    where = (f"; S is undefined where {det} = 0 (no minor of A is free of q): declare S, or name other speeds, "
             "to move that singularity away from the motions of interest") if det.free_symbols & set(model.q) else ""
    return (f"S chosen by the engine: A q̇ = 0 solved for the velocities of {', '.join(model.q[j].name for j in dep)} "
            f"(minor det A_D = {det}) in terms of the independent ones, which are the speeds{where}")
