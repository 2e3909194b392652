"""Audit of seed 001's printed equations (eqs 10–14, 20–28, 30, 32–34, appendix C) against the derivation.

Each ``printed`` value is transcribed as the paper prints it, typos included; each ``derived`` value is computed
from the derived model. Matrix blocks are compared block by block so that a verdict points at one entry.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from underact import DerivedModel, MechanicalModel, PaperEquation, is_zero, rotation, simp


def _numerically_equal(a: sp.Matrix, b: sp.Matrix, values: dict[sp.Symbol, float]) -> bool:
    """a = b at 20 seeded random states and the default parameters (for expressions too large to simplify)."""
    syms = sorted((a.free_symbols | b.free_symbols) - set(values), key=sp.default_sort_key)
    vals = {s: sp.Float(v) for s, v in values.items()}  # xreplace: a large λ substitutes 20× faster than by subs
    fa = sp.lambdify(syms, a.xreplace(vals), "numpy")
    fb = sp.lambdify(syms, b.xreplace(vals), "numpy")
    rng = np.random.default_rng(1)
    for _ in range(20):
        z = rng.uniform(-1, 1, len(syms))
        va, vb = np.array(fa(*z), float), np.array(fb(*z), float)
        if not np.allclose(va, vb, rtol=1e-10, atol=1e-12):
            return False
    return True


def entries(model: MechanicalModel) -> tuple[PaperEquation, ...]:
    """The audit entries of the ball–beam model."""
    s = model.symbol
    m_F, m_O, r_O, g, J_F, J_O = (s(n) for n in ("m_F", "m_O", "r_O", "g", "J_F", "J_O"))
    a_F0, a_O0 = s("alpha_F0"), s("alpha_O0")
    p_Fx, p_Fy, phi_F, p_Ox, p_Oy, phi_O = model.q
    p_Ox_d, p_Oy_d, a_F_d, phi_F_d = (s(n) for n in ("p_Ox_dot", "p_Oy_dot", "alpha_F_dot", "phi_F_dot"))
    a_F = s("alpha_F")
    p_F, p_O = sp.Matrix([p_Fx, p_Fy]), sp.Matrix([p_Ox, p_Oy])
    e_x, e_y = sp.Matrix([1, 0]), sp.Matrix([0, 1])
    R_F, R90 = rotation(phi_F), rotation(sp.pi / 2)
    Fp_O = sp.Matrix([a_F, r_O])
    values = model.parameter_values()

    def on_x(d: DerivedModel, e: sp.Expr | sp.Matrix) -> sp.Expr | sp.Matrix:
        """An expression of q evaluated on the control-variable map q = q(x_c)."""
        return sp.sympify(e).subs(dict(zip(d.q, d.q_of_x, strict=True)))

    def ddt_on_x(d: DerivedModel, e: sp.Expr) -> sp.Expr:
        """Time derivative of an expression of q along q = q(x_c), q̇ = S ẋ_c."""
        ex = on_x(d, e)
        return sum((sp.diff(ex, x) * v for x, v in zip(d.x, d.xd, strict=True)), sp.Integer(0))

    def same_on_x(d: DerivedModel, derived: sp.Basic, printed: sp.Basic) -> bool:
        return is_zero(on_x(d, printed) - derived)

    def at_zero(d: DerivedModel, e: sp.Matrix) -> sp.Matrix:
        return e.subs({x: 0 for x in (*d.x, *d.xd)})

    def first_order(d: DerivedModel, e: sp.Matrix) -> sp.Matrix:
        """First-order Taylor polynomial about x_c = 0 (the paper's eq. 31 approximation, done exactly)."""
        z = {x: 0 for x in d.x}
        return (e.subs(z) + e.jacobian(sp.Matrix(d.x)).subs(z) * sp.Matrix(d.x)).applyfunc(simp)

    alpha_F_of_q = (e_x.T * R_F.T * (p_O - p_F))[0]  # eq. 10 as printed
    contact_residual = p_F + R_F * sp.Matrix([a_F, 0]) - (p_O - r_O * R_F * e_y)  # eq. 7 with (8), (9), (5)

    def contact_velocity_jacobian(d: DerivedModel) -> sp.Matrix:
        """∂/∂q of eq. 7 with the contact coordinates held fixed (material points), then α_F, α_O from q."""
        aF, aO = sp.Symbol("aF_fixed"), sp.Symbol("aO_fixed")
        R_O = rotation(phi_O)
        resid = p_F + R_F * sp.Matrix([aF, 0]) - p_O - R_O * r_O * sp.Matrix([sp.cos(aO), sp.sin(aO)])
        J = resid.jacobian(sp.Matrix(d.q))
        return J.subs({aF: alpha_F_of_q, aO: phi_F - phi_O - sp.pi / 2}).applyfunc(simp)

    S_printed = sp.Matrix.vstack(
        sp.Matrix.hstack(sp.eye(2), -R_F * e_x, -R90 * R_F * Fp_O),
        sp.Matrix([[0, 0, 0, 1]]),
        sp.Matrix.hstack(sp.eye(2), sp.zeros(2, 1), sp.zeros(2, 1)),
        sp.Matrix([[0, 0, -1 / r_O, 1]]),
    )
    m_c13 = m_F * R_F * (r_O * e_x - a_F * e_y)
    F_g_printed = sp.Matrix([0, m_F, 0, 0, m_O, 0])  # [m_F e_y; 0; m_O e_y; 0]
    K_bar = sp.Matrix([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, -m_F * g], [0, 0, 0, m_F * g * r_O]])
    M_bar_printed = sp.Matrix([
        [m_F, 0, -m_F, m_F * r_O], [0, m_F, 0, 0],
        [-m_F, 0, m_F + J_O / r_O**2, -(m_F * r_O + J_O / r_O)],
        [m_F * r_O, 0, -(m_F * r_O + J_O / r_O), m_F * r_O**2 + J_F + J_O],
    ])
    c_c23 = -m_F * a_F * phi_F_d
    C_c_printed = sp.Matrix([
        [0, 0, *(-m_F * phi_F_d * R_F * e_y)[0:1], (m_F * R_F * (a_F * phi_F_d * e_x + (r_O * phi_F_d - a_F_d)
                                                                 * e_y))[0]],
        [0, 0, (-m_F * phi_F_d * R_F * e_y)[1], (m_F * R_F * (a_F * phi_F_d * e_x + (r_O * phi_F_d - a_F_d)
                                                              * e_y))[1]],
        [0, 0, 0, c_c23],
        [0, 0, c_c23, m_F * a_F * a_F_d],
    ])
    u_g_printed = sp.Matrix([0, (m_F + m_O) * g, 0])

    A_printed = model.constraints_A if model.constraints_A is not None else sp.zeros(2, 6)
    M_printed = sp.diag(m_F, m_F, J_F, m_O, m_O, J_O)
    qdv = sp.Matrix(model.qd)
    Adot_printed = sum((A_printed.diff(c) * v for c, v in zip(model.q, model.qd, strict=True)), sp.zeros(2, 6))
    # No simplification: it is compared numerically. dotprodsimp off, or SymPy simplifies every product of the
    # adjugate and the determinant as it forms them (0.7 s, and a 14 times larger λ).
    with sp.matrices.dotprodsimp(False):
        G = A_printed * M_printed.inv() * A_printed.T
        G_inv = G.adjugate() / G.det(method="berkowitz")
        lam_printed = G_inv * (
            A_printed * M_printed.inv() * (model.B * sp.Matrix(model.inputs) - g * F_g_printed) + Adot_printed * qdv)

    return (
        PaperEquation(
            "eq. 10 (α_F from q)", alpha_F_of_q, lambda d: a_F,
            compare=same_on_x,
            note="Checked on the control-variable map: eq. 10 evaluated at q(x_c) returns α_F.",
        ),
        PaperEquation(
            "eq. 11 (α_O from q)", phi_F - phi_O - sp.pi / 2,
            lambda d: a_O0 + (a_F - a_F0) / r_O,
            compare=same_on_x,
            note="Checked against eq. 13 integrated, α_O = α_O(0) + (α_F − α_F(0))/r_O, on q(x_c).",
        ),
        PaperEquation(
            "eqs 12–13 (rolling: α̇_F = r_O α̇_O)", sp.Integer(0),
            lambda d: simp(ddt_on_x(d, alpha_F_of_q) - r_O * ddt_on_x(d, phi_F - phi_O - sp.pi / 2)),
            note="The residual α̇_F − r_O α̇_O along q̇ = S ẋ_c, with α_F, α_O from eqs 10–11; zero.",
        ),
        PaperEquation(
            "eq. 14 (A(q))", A_printed,
            contact_velocity_jacobian,
            note="Derived as ∂/∂q of the contact condition eq. 7 with the contact coordinates held at their "
                 "material points (the velocity of the two contact points, eq. 12).",
        ),
        PaperEquation(
            "eq. 20 (M)", sp.diag(m_F, m_F, J_F, m_O, m_O, J_O), lambda d: d.M,
        ),
        PaperEquation(
            "eq. 20 (F_g)", F_g_printed, lambda d: d.F_g,
            note="Printed F_gF = [m_F e_y; 0], F_gO = [m_O e_y; 0]: the factor g is missing (dimension "
                 "mass, not force). The derivation gives ∂V/∂q = [0, m_F g, 0, 0, m_O g, 0]ᵀ; every later "
                 "equation of the paper (eqs 32–34, appendix C) carries g again.",
        ),
        PaperEquation(
            "eq. 21 (λ)", lam_printed, lambda d: d.lam,
            compare=lambda d, der, pr: _numerically_equal(der, pr, values),
            note="The formula agrees (built here from the printed M, A, B and F_g with g restored, compared at "
                 "20 random states). λ is the force of the beam on the ball in Σ_B (eq. 18).",
        ),
        PaperEquation(
            "eq. 23 (p_F from x_c)", p_O - R_F * Fp_O,
            lambda d: sp.Matrix(d.q_of_x[0:2]),
        ),
        PaperEquation(
            "eq. 23 satisfies eq. 7", sp.zeros(2, 1),
            lambda d: on_x(d, contact_residual).applyfunc(simp),
        ),
        PaperEquation(
            "eq. 24 (φ_O from x_c)", phi_F - a_F / r_O + a_F0 / r_O - a_O0 - sp.pi / 2,
            lambda d: (phi_F - (a_O0 + (a_F - a_F0) / r_O) - sp.pi / 2),
            note="Eq. 11 with α_O from eq. 13 integrated.",
        ),
        PaperEquation(
            "eq. 25 (ᴮṗ_F)",
            sp.Matrix([p_Ox_d, p_Oy_d]) - R90 * R_F * sp.Matrix([a_F_d, 0]) * phi_F - R_F * e_x * a_F_d,
            lambda d: (d.S * sp.Matrix(d.xd))[0:2, 0],
            note="Printed with ᶠṗ_O φ_F where ᶠp_O φ̇_F is meant (a misplaced dot): as printed, the term is "
                 "−R(π/2)R_F[α̇_F, 0]ᵀφ_F; the derivation gives −R(π/2)R_F[α_F, r_O]ᵀφ̇_F. S (eq. 27) is "
                 "printed correctly, so nothing downstream inherits this.",
        ),
        PaperEquation(
            "eq. 26 (φ̇_O)", phi_F_d - a_F / r_O, lambda d: (d.S * sp.Matrix(d.xd))[5],
            note="Printed φ̇_O = φ̇_F − α_F/r_O: the dot on α_F is missing (the term would have the wrong "
                 "dimension). Derived φ̇_O = φ̇_F − α̇_F/r_O, as row 6 of S in eq. 27 has it.",
        ),
        PaperEquation("eq. 27 (S)", S_printed, lambda d: d.S),
        PaperEquation("eq. 28 (A S = 0)", sp.zeros(2, 4), lambda d: d.AS,
                      note="Proved symbolically: A(q(x_c))·S(x_c) simplifies to the zero matrix."),
        PaperEquation("eq. 30 / app. C (m_c11)", (m_F + m_O) * sp.eye(2), lambda d: d.M_c[0:2, 0:2]),
        PaperEquation("app. C (m_c12)", -m_F * R_F * e_x, lambda d: d.M_c[0:2, 2]),
        PaperEquation("app. C (m_c13)", m_c13, lambda d: d.M_c[0:2, 3]),
        PaperEquation(
            "app. C (m_c22)", m_F + J_O / r_O, lambda d: d.M_c[2, 2],
            note="Printed m_F + J_O/r_O; derived m_F + J_O/r_O² (the ball's rolling inertia J_O α̇_F²/r_O²). "
                 "Dimensionally wrong as printed; eq. 32 prints the linearised entry correctly.",
        ),
        PaperEquation("app. C (m_c23)", -(m_F * r_O + J_O / r_O), lambda d: d.M_c[2, 3]),
        PaperEquation(
            "app. C (m_c33)", m_F * r_O**2 + J_F + J_O, lambda d: d.M_c[3, 3],
            note="Printed m_F r_O² + J_F + J_O; derived m_F(α_F² + r_O²) + J_F + J_O: the beam's inertia about "
                 "the ball centre grows with the contact offset α_F (parallel axis). The print is the value at "
                 "α_F = 0 only; with α_F up to 0.2 m in §4.1 it underestimates m_c33 by up to "
                 "m_F α_F² = 0.02 kg m² against 0.0117 kg m² — a factor of almost 3.",
        ),
        PaperEquation(
            "app. C (C_c)", C_c_printed, lambda d: d.C_c,
            note="The print places c_c23 = −m_F α_F φ̇_F at both (3,4) and (4,3). The derivation gives "
                 "(3,4) = −m_F α_F φ̇_F but (4,3) = +m_F α_F φ̇_F: C_c = SᵀMṠ is not symmetric, and with the "
                 "printed sign ẋᵀ(Ṁ_c/2 − C_c)ẋ ≠ 0 (the model would create energy). Every other entry agrees.",
        ),
        PaperEquation(
            "app. C (F_gc)",
            sp.Matrix([0, (m_F + m_O) * g, (-m_F * g * e_x.T * R_F.T * e_y)[0],
                       (m_F * g * (r_O * e_x - a_F * e_y).T * R_F.T * e_y)[0]]),
            lambda d: d.F_gc,
        ),
        PaperEquation(
            "app. C (B_c, row α_F)", (-e_x.T * R_F.T).row_join(sp.zeros(1, 1)), lambda d: d.B_c[2, :],
        ),
        PaperEquation(
            "app. C (B_c, row φ_F)", (r_O * e_x - a_F * e_y).T.row_join(sp.ones(1, 1)),
            lambda d: d.B_c[3, :],
            note="Printed [e_xᵀ(r_O e_x − α_F e_y)ᵀ, 1], which is not well formed (a 1×2 times a 1×2), and the "
                 "block is labelled B̄_c though it is the nonlinear B_c. Transcribed here as its only "
                 "well-formed reading (r_O e_x − α_F e_y)ᵀ; the derivation gives (r_O e_x − α_F e_y)ᵀ R_Fᵀ "
                 "(the moment arm rotates with the beam).",
        ),
        PaperEquation(
            "eq. 32 (M̄_c)", M_bar_printed, lambda d: at_zero(d, d.M_c),
            note="Printed m̄_c11 = m_F I₂; derived (m_F + m_O) I₂ (appendix C prints it right): the ball's mass "
                 "moves with p_O. The other entries agree at x_c = 0.",
        ),
        PaperEquation(
            "eq. 32 (F̄_gc)",
            sp.Matrix([0, (m_F + m_O) * g, -m_F * g * phi_F, m_F * g * r_O * phi_F]),
            lambda d: first_order(d, d.F_gc),
            note="Printed row φ_F: m_F g r_O φ_F; the first-order expansion of m_F g(r_O sin φ_F − α_F cos φ_F) "
                 "is m_F g(r_O φ_F − α_F): the −m_F g α_F term is first order and was dropped.",
        ),
        PaperEquation(
            "eq. 32 (B̄_c)", sp.Matrix([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [r_O, 0, 1]]),
            lambda d: at_zero(d, d.B_c),
        ),
        PaperEquation(
            "eq. 33 (K̄_c)", K_bar, lambda d: d.linearisation.stiffness if d.linearisation else sp.zeros(4, 4),
            note="Printed rows α_F: [0,0,0,−m_F g], φ_F: [0,0,0,m_F g r_O]. The exact Jacobian of "
                 "F_gc − B_c u at u = u_g has α_F: [0,0,0,m_O g] and φ_F: [0,0,m_O g,−m_O g r_O]. The paper "
                 "sets the products B_c(x_c)·u_g to zero, but u_g = (m_F+m_O)g is not small, so it drops "
                 "first-order terms. Physically: with the beam's weight compensated at its centre, what "
                 "remains is the ball's weight m_O g acting at the contact — a tilt φ_F makes the ball roll "
                 "down the slope (m_O g φ_F in the α_F row) and an offset α_F makes the ball's weight twist "
                 "the beam (m_O g α_F in the φ_F row). The printed K̄_c instead has the beam's weight m_F g, "
                 "with the opposite sign in the α_F row, and no α_F coupling at all.",
        ),
        PaperEquation(
            "eq. 33 (d̄_gc)", sp.Matrix([0, (m_F + m_O) * g, 0, 0]), lambda d: at_zero(d, d.F_gc),
        ),
        PaperEquation(
            "eq. 34 (u_g, B̄_c u_g = d̄_gc)", u_g_printed,
            lambda d: d.linearisation.u_eq if d.linearisation else sp.zeros(3, 1),
            note="The model's operating input; B̄_c u_g = d̄_gc holds (the engine refuses a non-equilibrium).",
        ),
    )

