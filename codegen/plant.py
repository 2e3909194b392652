"""The plant programs: the reduced model (seed 001 eq. 30) and the full constrained model (eqs 20–21).

Reduced, state x = [x_c; ẋ_c]: ẍ_c solves M_c ẍ_c = B_c u + Q_c − C_c ẋ_c − F_gc by an unrolled LDLᵀ of the 4×4
M_c (not the explicit inverse that model.json's ``xc_ddot`` spells out, 732 operations before CSE).

Full, state z = [q; q̇]: M q̈ = g − Aᵀλ with g = B u + Q − h − F_g, and λ from the constraint at the acceleration
level with Baumgarte stabilisation,

    A q̈ + Ȧq̇ = −2α A q̇ − β² ψ(q)   ⇒   (A M⁻¹ Aᵀ) λ = A M⁻¹ g + Ȧq̇ + 2α A q̇ + β² ψ(q),

which is eq. 21 when the constraints hold (A q̇ = 0, ψ = 0). ψ(q) = A(q)·(q − q(x_c(q))) is the position-level
residual, exact to first order: q(x_c(q)) is a point of the constraint manifold near q and ∂ψ/∂q = A there (for
the ball–beam its norm is the norm of [rolling, normal] residuals in metres: ψ = −R_F [φ_t, φ_n]ᵀ). The 2×2 system
is solved by an unrolled LDLᵀ too; M is solved by division when it is diagonal, by LDLᵀ otherwise.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from underact.codegen.artefacts import ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.codegen.functions import CFunction, Names, outputs
from underact.codegen.plant_base import CNames, simplify_pivot
from underact.codegen.program import Builder, Invariants, cse_program, hoist
from underact.codegen.spec import CodegenSpec

ALPHA = sp.Symbol("baumgarte_alpha", real=True)
BETA = sp.Symbol("baumgarte_beta", real=True)


def check_spec(model: ModelArtefact, spec: CodegenSpec) -> None:
    """Refuse a declaration whose x_c(q) is not the inverse of model.json's q(x_c)."""
    if spec.x_of_q is None:
        raise ArtefactError(f"model {model.name!r} has constraints but no x_c(q); declare ControlVariables.x_of_q")
    q_of_x = model.matrix("q_of_x")
    back = spec.x_of_q.subs(dict(zip(model.q, q_of_x, strict=True)))
    diff = (back - sp.Matrix(model.x)).applyfunc(sp.simplify)
    bad = [f"x_c[{i}]: {d}" for i, d in enumerate(diff) if d != 0]
    if bad:
        raise ArtefactError(f"model {model.name!r}: x_c(q(x_c)) − x_c is not zero ({'; '.join(bad)}); "
                            "ControlVariables.x_of_q must invert q_of_x on the constraint manifold")


def position_residual(model: ModelArtefact, spec: CodegenSpec) -> sp.Matrix:
    """ψ(q) = A(q)·(q − q(x_c(q))): the position-level constraint residual in the rows of A (see module doc)."""
    if spec.x_of_q is None:
        raise ArtefactError(f"model {model.name!r} has no x_c(q): its position residual is not defined")
    q_of_x = model.matrix("q_of_x")
    proj = q_of_x.subs(dict(zip(model.x, spec.x_of_q, strict=True)))
    return model.matrix("A") * (sp.Matrix(model.q) - proj)


def _params_arg(c: CNames) -> str:
    return f"const {c.params} *p"


def _stacked(c: CNames, stem: str, args: tuple[str, ...], doc: str, names: Names, out: str, top: sp.Matrix,
             bottom: sp.Matrix) -> CFunction:
    """``<prefix>_<stem>(p, args...)`` writing ``out = [top; bottom]`` (two column matrices, CSE'd together)."""
    prog = cse_program(outputs(out, list(top)) + outputs(out, list(bottom), len(top)), reserved=names.symbols)
    return CFunction(name=f"{c.prefix}_{stem}", args=(_params_arg(c), *args), doc=doc, program=prog,
                     names=names.table())


def reduced_rhs(model: ModelArtefact, c: CNames, *, explicit: bool = False) -> CFunction:
    """ẋ = [ẋ_c; ẍ_c] of the reduced model (eq. 30): LDLᵀ of M_c, or (``explicit``) model.json's xc_ddot.

    The positions' derivative is model.json's ``x_kinematics`` (S(q)ν for quasi-velocities ν), ẋ_c itself when
    it has none.
    """
    n = len(model.x)
    kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(model.xd)
    names = Names().fields("p", model.parameter_symbols).array("x", model.x).array("x", model.xd, n) \
        .array("u", model.u)
    b = Builder(reserved=names.symbols)
    if explicit:
        xdd = sp.Matrix(b.cse(list(model.matrix("xc_ddot"))))
        how = "model.json's explicit xc_ddot (the symbolic inverse of M_c), with CSE"  # ASCII: it goes into C
    else:
        xdv, uv = sp.Matrix(model.xd), sp.Matrix(model.u)
        r = model.matrix("B_c") * uv + model.matrix("Q_c") - model.matrix("C_c") * xdv - model.matrix("F_gc")
        Mc, rr = b.cse_matrices([model.matrix("M_c"), r])
        xdd = b.solve_ldlt(b.named(Mc, "mc"), b.named(rr, "rc"), "s", simplify=simplify_pivot)
        how = "an unrolled LDL^T solve of M_c x_c'' = B_c u + Q_c - C_c x_c' - F_gc"
    outs = outputs("xdot", list(kin)) + outputs("xdot", list(xdd), n)
    name = f"{c.prefix}_reduced_rhs" + ("_explicit" if explicit else "")
    return CFunction(
        name=name,
        args=(_params_arg(c), f"const {c.real} x[{n + len(model.xd)}]", f"const {c.real} u[{len(model.u)}]",
              f"{c.real} xdot[{n + len(model.xd)}]"),
        doc=f"Reduced model (seed 001 eq. 30), x = [x_c; x_c'], xdot = [x_c'; x_c''].\nx_c'' by {how}.",
        program=b.program(outs), names=names.table(),
    )


def reduced_to_full(model: ModelArtefact, c: CNames) -> CFunction:
    """z = [q(x_c); S(x_c) ẋ_c] (eqs 23, 24, 27)."""
    n = len(model.x)
    names = Names().fields("p", model.parameter_symbols).array("x", model.x).array("x", model.xd, n)
    q = model.matrix("q_of_x")
    qd = model.matrix("S") * sp.Matrix(model.xd)
    nq = len(model.q)
    return _stacked(c, "reduced_to_full", (f"const {c.real} x[{n + len(model.xd)}]", f"{c.real} z[{2 * nq}]"),
                    "Generalised coordinates and velocities of a reduced state: z = [q(x_c); S(x_c) x_c'] "
                    "(seed 001 eqs 23, 24, 27).", names, "z", q, qd)


def full_to_reduced(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> CFunction:
    """x = [x_c(q); (∂x_c/∂q) q̇]."""
    nq, n = len(model.q), len(model.x)
    if spec.x_of_q is None:
        raise ArtefactError(f"model {model.name!r} has no x_c(q): no full-to-reduced map to print")
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("z", model.qd, nq)
    xdot = spec.x_of_q.jacobian(sp.Matrix(model.q)) * sp.Matrix(model.qd)
    prog = cse_program(outputs("x", list(spec.x_of_q)) + outputs("x", list(xdot), n), reserved=names.symbols)
    return CFunction(
        name=f"{c.prefix}_full_to_reduced",
        args=(_params_arg(c), f"const {c.real} z[{2 * nq}]", f"{c.real} x[{n + len(model.xd)}]"),
        doc="Control variables of a full state: x = [x_c(q); (dx_c/dq) q'] (x_c(q) from eq. 10).",
        program=prog, names=names.table(),
    )


def full_dynamics(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> CFunction:
    """ż = [q̇; q̈] and λ of the full model with Baumgarte stabilisation (see the module docstring)."""
    nq, m = len(model.q), model.matrix("A").rows
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("z", model.qd, nq) \
        .array("u", model.u).scalar(ALPHA, "bg->alpha").scalar(BETA, "bg->beta")
    b = Builder(reserved=names.symbols)
    M = model.matrix("M")
    g = model.matrix("B") * sp.Matrix(model.u) + model.matrix("Q") - model.matrix("h") - model.matrix("F_g")
    psi = position_residual(model, spec)
    diag = M.is_diagonal()
    Mpart = sp.Matrix([M[i, i] for i in range(nq)]) if diag else M
    Mr, A, adq, gr, psir = b.cse_matrices([Mpart, model.matrix("A"), model.matrix("Adot_qdot"), g, psi])
    A = b.named(A, "a")
    rhs = A.T.row_join(gr)
    if diag:
        X = b.solve_diagonal(list(Mr), rhs, "minv")
    else:
        X = b.solve_ldlt(b.named(Mr, "m"), rhs, "mm")
    X = b.named(X, "y")
    Y, zg = X[:, :m], X[:, m]
    qdv = sp.Matrix(model.qd)
    G = b.named(A * Y, "g")
    cvec = A * zg + adq + 2 * ALPHA * (A * qdv) + BETA**2 * psir
    lam = b.solve_ldlt(G, b.named(cvec, "c"), "l")
    qdd = zg - Y * lam
    outs = outputs("zdot", list(model.qd)) + outputs("zdot", list(qdd), nq) + outputs("lambda", list(lam))
    return CFunction(
        name=f"{c.prefix}_full_dynamics",
        args=(_params_arg(c), f"const {c.baumgarte} *bg", f"const {c.real} z[{2 * nq}]",
              f"const {c.real} u[{len(model.u)}]", f"{c.real} zdot[{2 * nq}]", f"{c.real} lambda[{m}]"),
        doc="Full constrained model (seed 001 eq. 20), z = [q; q'], zdot = [q'; q''], and the multipliers\n"
            "lambda (eq. 21, the contact force on the ball in the base frame, eq. 18) with Baumgarte terms:\n"
            "(A M^-1 A^T) lambda = A M^-1 (B u + Q - h - F_g) + Adot q' + 2 alpha A q' + beta^2 psi(q).\n"
            "With bg->alpha = bg->beta = 0 this is eq. 21 exactly.",
        program=b.program(outs), names=names.table(),
    )


def full_lambda_explicit(model: ModelArtefact, c: CNames) -> CFunction:
    """λ from model.json's explicit eq. 21 expression (for the measured comparison only)."""
    nq = len(model.q)
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("z", model.qd, nq) \
        .array("u", model.u)
    lam = model.matrix("lambda")
    prog = cse_program(outputs("lambda", list(lam)), reserved=names.symbols)
    return CFunction(
        name=f"{c.prefix}_full_lambda_explicit",
        args=(_params_arg(c), f"const {c.real} z[{2 * nq}]", f"const {c.real} u[{len(model.u)}]",
              f"{c.real} lambda[{lam.rows}]"),
        doc="lambda of eq. 21 printed from model.json's explicit expression, with CSE.",
        program=prog, names=names.table(),
    )


def frame_force(model: ModelArtefact, c: CNames, frame: str) -> CFunction:
    """Rᵀλ: the constraint force in a named frame (eq. 45)."""
    R = dict(model.constraint_frames)[frame]
    nq = len(model.q)
    lam_syms = tuple(sp.Symbol(f"lambda_{i}", real=True) for i in range(R.rows))
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("lambda", lam_syms)
    prog = cse_program(outputs("f", list(R.T * sp.Matrix(lam_syms))), reserved=names.symbols)
    return CFunction(
        name=f"{c.prefix}_force_in_{frame}",
        args=(_params_arg(c), f"const {c.real} z[{2 * nq}]", f"const {c.real} lambda[{R.rows}]",
              f"{c.real} f[{R.rows}]"),
        doc=f"The constraint force in frame '{frame}': f = R^T lambda (seed 001 eq. 45).",
        program=prog, names=names.table(),
    )


def _energy(model: ModelArtefact, c: CNames, *, reduced: bool) -> CFunction:
    """T + V of a full state z = [q; q̇] or, ``reduced``, of a reduced state x = [x_c; ẋ_c]."""
    pos, vel, arg = (model.x, model.xd, "x") if reduced else (model.q, model.qd, "z")
    n = len(pos)
    names = Names().fields("p", model.parameter_symbols).array(arg, pos).array(arg, vel, n)
    prog = cse_program([("return", model.expr("energy_c" if reduced else "energy"))], reserved=names.symbols)
    kind = "reduced" if reduced else "full"
    return CFunction(
        name=f"{c.prefix}_{kind}_energy", args=(_params_arg(c), f"const {c.real} {arg}[{n + len(vel)}]"),
        doc=f"Total energy T + V of a {kind} state.", program=prog, names=names.table(), returns=c.real,
    )


def full_energy(model: ModelArtefact, c: CNames) -> CFunction:
    """T + V of the full model."""
    return _energy(model, c, reduced=False)


def reduced_energy(model: ModelArtefact, c: CNames) -> CFunction:
    """T + V in the control variables."""
    return _energy(model, c, reduced=True)


def full_residuals(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> CFunction:
    """[ψ(q); A(q) q̇]: position- and velocity-level constraint residuals."""
    nq = len(model.q)
    names = Names().fields("p", model.parameter_symbols).array("z", model.q).array("z", model.qd, nq)
    psi = position_residual(model, spec)
    vel = model.matrix("A") * sp.Matrix(model.qd)
    return _stacked(c, "full_residuals", (f"const {c.real} z[{2 * nq}]", f"{c.real} res[{2 * psi.rows}]"),
                    "Constraint residuals: res = [psi(q); A(q) q'], psi(q) = A(q) (q - q(x_c(q))) the position-level\n"
                    "residual (metres; zero on the constraint manifold), A q' the velocity-level one (eq. 14).",
                    names, "res", psi, vel)


CACHE_STEM = "cache_"


def hoisted(fn: CFunction, inv: Invariants) -> CFunction:
    """``fn`` with its parameter-only subexpressions read from ``p->cache`` (:func:`underact.codegen.program.hoist`)."""
    prog = hoist(fn.program, inv)
    names = dict(fn.names) | {k: f"p->cache[{i}]" for i, (k, _) in enumerate(inv.constants)}
    return replace(fn, program=prog, names=tuple(sorted(names.items(), key=lambda kv: kv[1])))


def cache_function(model: ModelArtefact, inv: Invariants, c: CNames) -> CFunction:
    """``<p>_params_cache_values``: every hoisted constant from the current parameters, in order, into ``k``.

    The template's ``<p>_params_update_cache`` copies them into ``p->cache``; ``<p>_params_cache_stale`` compares.
    """
    names = Names().fields("p", model.parameter_symbols)
    for i, (k, _) in enumerate(inv.constants):
        names.scalar(k, f"k[{i}]")
    n = len(inv.constants)
    return CFunction(
        name=f"{c.prefix}_params_cache_values", args=(f"const {c.params} *p", f"{c.real} k[{max(n, 1)}]"),
        names=names.table(), static=True,
        doc=f"The {n} parameter-only subexpressions the plant functions read from p->cache (1/(m_F + m_O) and the\n"
            "like), computed from the other fields of p.",
        program=inv.program(lambda i: f"k[{i}]"),
    )


def plant_program(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> tuple[list[CFunction], Invariants]:
    """Every printed plant function, in the order they appear in the C file, with the cache they share.

    The first function is ``<p>_params_cache_values`` (static; the template's ``<p>_params_update_cache`` stores
    its values in ``p->cache``); the others read their parameter-only subexpressions from that cache.
    """
    if spec.constrained:
        check_spec(model, spec)
    clash = sorted(s.name for s in model.parameter_symbols if s.name.startswith(CACHE_STEM))
    if clash:
        raise ArtefactError(f"parameters {', '.join(clash)} start with {CACHE_STEM!r}, the stem of the cached "
                            "constants; rename them in the model file")
    fns = [reduced_rhs(model, c), reduced_energy(model, c)]
    if spec.constrained:
        fns[1:1] = [reduced_to_full(model, c)]
        fns += [full_dynamics(model, spec, c), full_to_reduced(model, spec, c), full_energy(model, c),
                full_residuals(model, spec, c)]
        fns += [frame_force(model, c, name) for name, _ in model.constraint_frames]
    if spec.actuators:
        from underact.codegen import actuator  # the servo-actuated plant (models that declare actuators)

        fns += actuator.functions(model, spec, c)
    inv = Invariants(model.parameter_symbols, stem=CACHE_STEM)
    fns = [hoisted(f, inv) for f in fns]
    return [cache_function(model, inv, c), *fns], inv


def plant_functions(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> list[CFunction]:
    """:func:`plant_program`'s functions."""
    return plant_program(model, spec, c)[0]
