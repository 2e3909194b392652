"""The generic constrained-Lagrangian engine: a :class:`MechanicalModel` in, a :class:`DerivedModel` out.

Nothing here knows which model it derives. Equation numbers refer to seed 001 (Nakashima), whose notation the
engine follows: M(q)q̈ + h(q, q̇) + F_g(q) = −Aᵀλ + B u + Q (eq. 20), λ from eq. 21, q̇ = S ẋ_c (eq. 27),
M_c ẍ_c + C_c ẋ_c + F_gc = B_c u (eq. 30). Nonholonomic constraints (a :class:`~derive.model.NullSpace` instead of
control variables) reduce the same way with q̇ = S(q)ν (Maggi's form, :mod:`underact.derive.nonholonomic`).
"""

from __future__ import annotations

import math

import sympy as sp

from underact.derive import nonholonomic
from underact.derive.algebra import (
    DET_OPS_LIMIT,
    SIMPLIFY_OPS_LIMIT,
    simp,
    simp_matrix,
    solve_linear,
    svd_at_random_points,
)
from underact.derive.derived import DerivedModel, Linearisation
from underact.derive.errors import (
    ConstraintNullSpaceError,
    DimensionError,
    ModelError,
    NotAnEquilibriumError,
    SingularMassMatrixError,
    UnboundSymbolError,
)
from underact.derive.model import MechanicalModel
from underact.derive.symbols import acceleration_of, velocity_of
from underact.derive.trig import canonical, is_zero

__all__ = ["DET_OPS_LIMIT", "SIMPLIFY_OPS_LIMIT", "DerivedModel", "Linearisation", "derive", "simp", "simp_matrix",
           "solve_linear"]


def _check_shape(what: str, m: sp.Matrix, expected: tuple[int, int], fix: str = "") -> None:
    if m.shape != expected:
        raise DimensionError(what, expected=expected, actual=tuple(m.shape), fix=fix)


def _check_bound(where: str, e: sp.Basic, allowed: set[sp.Symbol]) -> None:
    free = {s for s in e.free_symbols if isinstance(s, sp.Symbol)}
    extra = sorted(s.name for s in free - allowed)
    if extra:
        raise UnboundSymbolError(where, extra, by="model")


def _time_derivative(m: sp.Matrix, coords: tuple[sp.Symbol, ...], vels: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """d/dt of an expression of ``coords`` along ``vels``: Σ ∂m/∂c · ċ."""
    out = sp.zeros(*m.shape)
    for c, v in zip(coords, vels, strict=True):
        out += m.diff(c) * v
    return out


def _christoffel_coriolis(M: sp.Matrix, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """C(q, q̇) with C_ij = Σ_k Γ_ijk q̇_k, so that Ṁ − 2C is skew-symmetric."""
    n = len(q)
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = simp(
                sum(
                    (sp.Rational(1, 2) * (M[i, j].diff(q[k]) + M[i, k].diff(q[j]) - M[j, k].diff(q[i])) * qd[k]
                     for k in range(n)),
                    sp.Integer(0),
                )
            )
    return C


def _validate(model: MechanicalModel) -> None:
    # Shapes and counts first (a missing control variable is named so, not as an undeclared symbol), then symbols.
    n, k = len(model.q), len(model.inputs)
    if k == 0:
        raise ModelError("the model declares no inputs (inputs=()); give at least one input symbol u and the matrix "
                         "B that maps the inputs to the generalised forces (n × k)")
    if len(model.qd) != n:
        raise DimensionError("qd", expected=(n,), actual=(len(model.qd),), fix="give one velocity per coordinate")
    _check_shape("B", model.B, (n, k), "B maps the inputs u to one generalised force per coordinate")
    if model.dissipation is not None:
        _check_shape("dissipation", model.dissipation, (n, 1))
    if model.constraints_A is not None and model.constraints_phi is not None:
        raise ModelError("give the constraints either as A(q) or as φ(q), not both")
    if model.constraints_A is not None and model.constraints_A.shape[1] != n:
        raise DimensionError("constraints_A", expected=(model.constraints_A.shape[0], n),
                             actual=tuple(model.constraints_A.shape), fix="A needs one column per coordinate")
    if model.constraints_phi is not None and model.constraints_phi.shape[1] != 1:
        raise DimensionError("constraints_phi", expected=(model.constraints_phi.shape[0], 1),
                             actual=tuple(model.constraints_phi.shape), fix="φ(q) is a column vector")
    m_constraints = model.constraints_A if model.constraints_A is not None else model.constraints_phi
    if model.control is not None:
        _check_shape("control.q_of_x", model.control.q_of_x, (n, 1), "q(x_c) gives every coordinate")
        nc = m_constraints.shape[0] if m_constraints is not None else n - len(model.control.x)
        if len(model.control.x) != n - nc:
            raise DimensionError("control variables x_c", expected=(n - nc,), actual=(len(model.control.x),),
                                 fix=f"{n} coordinates with {nc} constraints leave {n - nc} degrees of freedom: "
                                     "declare that many control variables")
    params = set(model.parameter_symbols)
    q_syms, qd_syms, u_syms = set(model.q), set(model.qd), set(model.inputs)
    config, phase = params | q_syms, params | q_syms | qd_syms
    _check_bound("the kinetic energy T", model.kinetic, phase)
    _check_bound("the potential energy V", model.potential, config)
    _check_bound("B", model.B, config)
    if model.dissipation is not None:
        _check_bound("the dissipation forces", model.dissipation, phase | u_syms)
    for nm, m in (("A", model.constraints_A), ("φ", model.constraints_phi)):
        if m is not None:
            _check_bound(f"the constraints {nm}", m, config)
    for fname, R in model.constraint_frames.items():
        _check_bound(f"the constraint frame {fname!r}", R, config)
    for p in model.parameters:
        _check_bound(f"the value of parameter {p.symbol.name}", sp.sympify(p.value), params)
    _check_parameter_values(model)
    if model.control is not None:
        _check_bound("the control-variable map q(x_c)", model.control.q_of_x, params | set(model.control.x))
    state = set(model.control.x) if model.control is not None else q_syms
    state_v = {velocity_of(s) for s in state}
    if model.null_space is not None and model.control is None:
        state_v = set(model.null_space.speeds)
    for oname, y in model.outputs.items():
        _check_bound(f"output {oname!r}", y, params | state | state_v)
    nonholonomic.validate(model, 0 if m_constraints is None else m_constraints.shape[0])
    if model.operating_point is not None:
        op = model.operating_point
        needed = [*sorted(state, key=sp.default_sort_key), *sorted(state_v, key=sp.default_sort_key)]
        missing = [s.name for s in needed if s not in op.state]
        missing += [s.name for s in model.inputs if s not in op.inputs]
        if missing:
            raise ModelError(f"the operating point gives no value for {', '.join(missing)}; give every state "
                             "coordinate, velocity and input a value")
        for s, v in [*op.state.items(), *op.inputs.items()]:
            _check_bound(f"the operating value of {s}", sp.sympify(v), params)


def _check_parameter_values(model: MechanicalModel) -> None:
    """Every parameter value is finite, with the sign its symbol declares (``parameter`` makes it positive)."""
    signs = (("positive", "> 0", lambda v: v > 0), ("nonnegative", ">= 0", lambda v: v >= 0),
             ("negative", "< 0", lambda v: v < 0), ("nonpositive", "<= 0", lambda v: v <= 0))
    try:
        values = model.parameter_values()
    except (TypeError, ValueError) as e:
        raise ModelError(f"the parameter values are not real numbers ({e}); give each a number") from e
    for p in model.parameters:
        v, what = values[p.symbol], f"parameter {p.symbol.name} ({p.meaning}, {p.unit})"
        if not math.isfinite(v):
            raise ModelError(f"{what} has the value {v}, not a finite number; give it a finite value")
        for a, text, ok in signs:
            if getattr(p.symbol, f"is_{a}") and not ok(v):
                raise ModelError(f"{what} = {v!r} is declared {a} (parameter(..., positive=True) is the default) but "
                                 f"is not {text}; give it a value {text}, or declare it with positive=False")


def _require_nonsingular(what: str, M: sp.Matrix, where: str, model: MechanicalModel) -> None:
    """Refuse a matrix that is singular for every state (:func:`derive.algebra.svd_at_random_points`)."""
    found = svd_at_random_points(M, model.parameter_values())
    if found is None:
        return
    sv, vt = found
    direction = ", ".join(f"{v:+.3g}" for v in vt[-1])
    raise SingularMassMatrixError(
        f"the {what} is singular ({where}): at random states its singular values are "
        f"{', '.join(f'{v:.3g}' for v in sv)}, with null direction [{direction}]. A coordinate has no inertia "
        "(a massless body, or a coordinate the kinetic energy does not contain); give it a mass or inertia, or "
        "remove the coordinate"
    )


def _linearise(model: MechanicalModel, x: tuple[sp.Symbol, ...], xd: tuple[sp.Symbol, ...],
               u: tuple[sp.Symbol, ...], M_c: sp.Matrix, residual: sp.Matrix, kinematics: sp.Matrix,
               accelerations: list[str]) -> Linearisation | None:
    """The exact Jacobian of [ẋ; ẋd] = [kinematics; M_c⁻¹ residual] at the operating point, once it is checked.

    ``accelerations`` name the rows of the residual (ẍ_c, or ν̇) in the error for a point that is no equilibrium.
    """
    op = model.operating_point
    if op is None:
        return None
    subs = {s: sp.sympify(v) for s, v in [*op.state.items(), *op.inputs.items()]}
    at_eq = [canonical(e) for e in residual.subs(subs)]
    vel_nonzero = [s for s in xd if not is_zero(sp.sympify(op.state[s]))]
    unbalanced = [(a, e) for a, e in zip(accelerations, at_eq, strict=True) if not is_zero(e)]
    if vel_nonzero or unbalanced:
        res = [(a, str(e)) for a, e in unbalanced]
        res += [(f"{s.name}", "nonzero velocity") for s in vel_nonzero]
        raise NotAnEquilibriumError.symbolic(res)
    nx, nv = len(x), len(xd)
    M0 = simp_matrix(M_c.subs(subs))
    K = simp_matrix(-residual.jacobian(sp.Matrix(x)).subs(subs))
    Dv = simp_matrix(-residual.jacobian(sp.Matrix(xd)).subs(subs))
    B2 = simp_matrix(residual.jacobian(sp.Matrix(u)).subs(subs))
    M0inv = solve_linear(M0, sp.eye(nv))
    A = sp.zeros(nx + nv, nx + nv)
    A[:nx, :nx] = simp_matrix(kinematics.jacobian(sp.Matrix(x)).subs(subs))
    A[:nx, nx:] = simp_matrix(kinematics.jacobian(sp.Matrix(xd)).subs(subs))
    A[nx:, :nx] = simp_matrix(-M0inv * K)
    A[nx:, nx:] = simp_matrix(-M0inv * Dv)
    Bl = sp.zeros(nx + nv, len(u))
    Bl[nx:, :] = simp_matrix(M0inv * B2)
    X = sp.Matrix([*x, *xd])
    names = tuple(model.outputs)
    Y = sp.Matrix([model.outputs[k] for k in names]) if names else sp.zeros(0, 1)
    C = simp_matrix(Y.jacobian(X).subs(subs)) if names else sp.zeros(0, nx + nv)
    D = simp_matrix(Y.jacobian(sp.Matrix(u)).subs(subs)) if names else sp.zeros(0, len(u))
    return Linearisation(
        state=tuple(X), inputs=u, outputs=names,
        x_eq=X.subs(subs), u_eq=sp.Matrix(u).subs(subs),
        A=A, B=Bl, C=C, D=D, mass=M0, damping=Dv, stiffness=K, input_matrix=B2,
    )


def derive(model: MechanicalModel) -> DerivedModel:
    """Derive the full and reduced equations of motion, multipliers, energy and linearisation of ``model``.

    Raises a :class:`~underact.derive.errors.ModelError` subclass naming the cause when the declaration is inconsistent.
    """
    _validate(model)
    q, qd, u = model.q, model.qd, model.inputs
    n = len(q)
    qv, qdv, uv = sp.Matrix(q), sp.Matrix(qd), sp.Matrix(u)
    T, V = sp.sympify(model.kinetic), sp.sympify(model.potential)

    # Full model, eq. 20: M q̈ + C q̇ + F_g = −Aᵀλ + B u + Q.
    M = simp_matrix(sp.hessian(T, qd))
    if not is_zero(T - (qdv.T * M * qdv)[0] / 2):
        raise ModelError("the kinetic energy is not a quadratic form in the velocities; write T = ½ q̇ᵀM(q)q̇")
    _require_nonsingular("mass matrix M(q)", M, "for all q", model)
    coriolis = _christoffel_coriolis(M, q, qd)
    h = simp_matrix(coriolis * qdv)
    F_g = simp_matrix(sp.Matrix([V.diff(s) for s in q]))
    Q = model.dissipation if model.dissipation is not None else sp.zeros(n, 1)
    B = model.B
    if model.constraints_phi is not None:
        A = simp_matrix(model.constraints_phi.jacobian(qv))
    elif model.constraints_A is not None:
        A = model.constraints_A
    else:
        A = sp.zeros(0, n)
    m = A.shape[0]
    generalised = B * uv + Q - h - F_g
    if m:
        A = simp_matrix(A)
        Adot_qdot = simp_matrix(_time_derivative(A, q, qd) * qdv)
        MinvAT = solve_linear(M, A.T)
        Minvg = solve_linear(M, generalised)
        # λ in q is a large rational expression (the contact coordinates are trigonometric functions of q):
        # simplifying it costs most of the derivation and does not shrink it, so it is kept as formed.
        G = A * MinvAT
        _require_nonsingular("constraint matrix A M⁻¹ Aᵀ", G, "the constraints are dependent", model)
        lam = solve_linear(G, A * Minvg + Adot_qdot, simplify=False)  # eq. 21
        q_ddot = Minvg - MinvAT * lam
    else:
        Adot_qdot = sp.zeros(0, 1)
        lam = sp.zeros(0, 1)
        q_ddot = solve_linear(M, generalised)
    frames = {name: R.T * lam for name, R in sorted(model.constraint_frames.items())}
    energy = simp(T + V)

    # Reduced model, eqs 27–30; with a NullSpace, Maggi's form in (q, ν) with q̇ = S(q)ν.
    ns = model.null_space
    if model.control is not None:
        x = model.control.x
        q_of_x = model.control.q_of_x
    elif m and ns is None:
        raise ModelError("a constrained model needs control variables or a null space for its reduced model and "
                         "linearisation: declare ControlVariables (x_c with q = q(x_c)) for integrable constraints, "
                         "or NullSpace (speeds ν with q̇ = S(q)ν) for nonholonomic ones")
    else:
        x, q_of_x = q, qv
    if ns is not None:
        xd = ns.speeds
        S = simp_matrix(ns.S if ns.S is not None else nonholonomic.choose_basis(A, q, qd, xd))
        x_kinematics = simp_matrix(S * sp.Matrix(xd))
        accelerations = [f"{nonholonomic.rate_name(s, q, qd)} (M_c·ν̇)" for s in xd]
    else:
        xd = tuple(velocity_of(s) for s in x)
        S = simp_matrix(q_of_x.jacobian(sp.Matrix(x)))
        x_kinematics = sp.Matrix(xd)
        accelerations = [f"{acceleration_of(s).name} (M_c·ẍ_c)" for s in x]
    xdv = sp.Matrix(xd)
    S_dot = simp_matrix(_time_derivative(S, x, tuple(x_kinematics)))
    to_x = {**dict(zip(q, q_of_x, strict=True)), **dict(zip(qd, S * xdv, strict=True))}
    AS = simp_matrix(A.subs(to_x) * S) if m else sp.zeros(0, len(xd))
    nonzero = [(i, j, str(AS[i, j])) for i in range(AS.rows) for j in range(AS.cols) if not is_zero(AS[i, j])]
    if nonzero:
        raise ConstraintNullSpaceError(nonzero, declared_basis=ns is not None)
    if ns is not None:
        nonholonomic.require_full_rank(S, model)
    Mx = M.subs(to_x)
    M_c = simp_matrix(S.T * Mx * S)
    _require_nonsingular("reduced mass matrix M_c = SᵀMS", M_c, "S has dependent columns", model)
    C_c = simp_matrix(S.T * (Mx * S_dot + coriolis.subs(to_x) * S))
    F_gc = simp_matrix(S.T * F_g.subs(to_x))
    B_c = simp_matrix(S.T * B.subs(to_x))
    Q_c = simp_matrix(S.T * Q.subs(to_x))
    residual = B_c * uv + Q_c - C_c * xdv - F_gc
    xc_ddot = solve_linear(M_c, residual)
    energy_c = simp(energy.subs(to_x))
    lin = _linearise(model, x, xd, u, M_c, residual, x_kinematics, accelerations)
    return DerivedModel(
        model=model, q=q, qd=qd, u=u, M=M, coriolis=coriolis, h=h, F_g=F_g, Q=Q, B=B, A=A,
        Adot_qdot=Adot_qdot, lam=lam, q_ddot=q_ddot, constraint_forces=frames, energy=energy,
        x=x, xd=xd, q_of_x=q_of_x, S=S, S_dot=S_dot, AS=AS, M_c=M_c, C_c=C_c, F_gc=F_gc, B_c=B_c, Q_c=Q_c,
        xc_ddot=xc_ddot, x_kinematics=x_kinematics, energy_c=energy_c, linearisation=lin,
    )
