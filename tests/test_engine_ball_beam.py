"""Layer-1 identities of the engine on the ball–beam (seed 001), numerically at seeded random states."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from underact.derive.engine import DerivedModel
from underact.derive.trig import canonical, is_zero

RNG_SEED = 20261213


def _numeric(d: DerivedModel, e: sp.Basic, args: list[sp.Symbol]):  # type: ignore[no-untyped-def]
    return sp.lambdify(args, sp.sympify(e).subs(d.model.parameter_values()), "numpy")


def _states(n: int, dim: int, scale: float = 1.0) -> np.ndarray:
    return np.random.default_rng(RNG_SEED).uniform(-scale, scale, (n, dim))


def test_AS_is_zero_symbolically_and_numerically(ball_beam: DerivedModel) -> None:
    d = ball_beam
    assert d.AS == sp.zeros(2, 4)
    to_x = dict(zip(d.q, d.q_of_x, strict=True))
    f = _numeric(d, d.A.subs(to_x) * d.S, list(d.x))
    for z in _states(50, 4):
        assert np.max(np.abs(np.array(f(*z), float))) < 1e-13


def test_S_is_the_jacobian_of_the_map_by_finite_differences(ball_beam: DerivedModel) -> None:
    d = ball_beam
    q_of_x = _numeric(d, d.q_of_x, list(d.x))
    S = _numeric(d, d.S, list(d.x))
    h = 1e-6
    for z in _states(20, 4):
        fd = np.column_stack([(np.array(q_of_x(*(z + h * e)), float) - np.array(q_of_x(*(z - h * e)), float))
                              .ravel() / (2 * h) for e in np.eye(4)])
        assert np.allclose(fd, np.array(S(*z), float), atol=1e-8)


def test_M_and_Mc_symmetric_positive_definite(ball_beam: DerivedModel) -> None:
    d = ball_beam
    assert d.M == d.M.T and d.M_c == d.M_c.T
    Mc = _numeric(d, d.M_c, list(d.x))
    M = _numeric(d, d.M, list(d.q))
    for z in _states(100, 6):
        assert np.linalg.eigvalsh(np.array(M(*z), float)).min() > 0
        assert np.linalg.eigvalsh(np.array(Mc(*z[:4]), float)).min() > 0


def test_reduced_dynamics_are_euler_lagrange_of_the_reduced_lagrangian(ball_beam: DerivedModel) -> None:
    """d/dt ∂L_c/∂ẋ − ∂L_c/∂x = B_c u with L_c(x, ẋ) = L(q(x), S ẋ): an independent route to eq. 30."""
    d, m = ball_beam, ball_beam.model
    x, xd = sp.Matrix(d.x), sp.Matrix(d.xd)
    xdd = sp.Matrix(sp.symbols(f"xdd0:{len(d.x)}", real=True))
    to_x = {**dict(zip(d.q, d.q_of_x, strict=True)), **dict(zip(d.qd, d.S * xd, strict=True))}
    L = (m.kinetic - m.potential).subs(to_x)
    p = sp.Matrix([L.diff(v) for v in xd])
    lhs_el = p.jacobian(xd) * xdd + p.jacobian(x) * xd - sp.Matrix([L.diff(c) for c in x])
    lhs_engine = d.M_c * xdd + d.C_c * xd + d.F_gc
    u = sp.Matrix(d.u)
    args = [*d.x, *d.xd, *xdd, *d.u]
    f_el = _numeric(d, lhs_el - d.B_c * u, args)
    f_en = _numeric(d, lhs_engine - d.B_c * u, args)
    for z in _states(100, len(args)):
        assert np.allclose(np.array(f_el(*z), float), np.array(f_en(*z), float), atol=1e-11)


def test_coriolis_form_is_passive(ball_beam: DerivedModel) -> None:
    """ẋᵀ(Ṁ_c/2 − C_c)ẋ = 0 symbolically (the printed C_c fails this; see the audit)."""
    d = ball_beam
    xd = sp.Matrix(d.xd)
    Mc_dot = sum((d.M_c.diff(c) * v for c, v in zip(d.x, d.xd, strict=True)), sp.zeros(4, 4))
    assert sp.simplify((xd.T * (Mc_dot / 2 - d.C_c) * xd)[0]) == 0


def test_reduced_and_full_models_give_the_same_accelerations(ball_beam: DerivedModel) -> None:
    """q̈ from the multipliers (eq. 21 in eq. 20) equals S ẍ_c + Ṡ ẋ_c (eq. 29)."""
    d = ball_beam
    args_x = [*d.x, *d.xd, *d.u]
    q_of_x = _numeric(d, d.q_of_x, list(d.x))
    S = _numeric(d, d.S, list(d.x))
    Sdot = _numeric(d, d.S_dot, [*d.x, *d.xd])
    xdd = _numeric(d, d.xc_ddot, args_x)
    qdd = _numeric(d, d.q_ddot, [*d.q, *d.qd, *d.u])
    for z in _states(200, 11):
        xc, xcd, u = z[:4], z[4:8], 5 * z[8:]
        q = np.array(q_of_x(*xc), float).ravel()
        qd = np.array(S(*xc), float) @ xcd
        a_red = np.array(S(*xc), float) @ np.array(xdd(*xc, *xcd, *u), float).ravel() + \
            np.array(Sdot(*xc, *xcd), float) @ xcd
        a_full = np.array(qdd(*q, *qd, *u), float).ravel()
        assert np.allclose(a_full, a_red, rtol=1e-9, atol=1e-9)


def test_energy_of_the_unforced_system_is_conserved(ball_beam: DerivedModel) -> None:
    """u = 0: beam and ball fall freely together while the ball rolls; E = T + V is constant."""
    d = ball_beam
    f = _numeric(d, d.xc_ddot.subs({u: 0 for u in d.u}), [*d.x, *d.xd])
    E = _numeric(d, d.energy_c, [*d.x, *d.xd])
    T = _numeric(d, d.energy_c - d.model.potential.subs(dict(zip(d.q, d.q_of_x, strict=True))), [*d.x, *d.xd])

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        return np.concatenate([s[4:], np.array(f(*s), float).ravel()])

    s0 = np.array([0.0, 0.3, 0.1, -0.087, 0.2, -0.1, 0.3, 1.5])
    sol = solve_ivp(rhs, (0.0, 5.0), s0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success
    ts = np.linspace(0, 5, 501)
    Es = np.array([E(*sol.sol(t)) for t in ts], float)
    scale = max(abs(Es[0]), max(abs(float(T(*sol.sol(t)))) for t in ts))
    assert np.max(np.abs(Es - Es[0])) / scale < 1e-9


def test_exact_linearisation_matches_finite_differences(ball_beam: DerivedModel) -> None:
    d = ball_beam
    lin = d.linearisation
    assert lin is not None
    vals = d.model.parameter_values()
    f = _numeric(d, d.xc_ddot, [*d.x, *d.xd, *d.u])
    x0 = np.array([float(v.subs(vals)) for v in lin.x_eq])
    u0 = np.array([float(v.subs(vals)) for v in lin.u_eq])

    def F(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate([x[4:], np.array(f(*x, *u), float).ravel()])

    h = 1e-5
    A_fd = np.column_stack([(F(x0 + h * e, u0) - F(x0 - h * e, u0)) / (2 * h) for e in np.eye(8)])
    B_fd = np.column_stack([(F(x0, u0 + h * e) - F(x0, u0 - h * e)) / (2 * h) for e in np.eye(3)])
    A = np.array(lin.A.subs(vals), float)
    B = np.array(lin.B.subs(vals), float)
    assert np.max(np.abs(A - A_fd)) < 1e-7
    assert np.max(np.abs(B - B_fd)) < 1e-7
    assert np.max(np.abs(F(x0, u0))) < 1e-12  # an equilibrium


def test_paper_stiffness_differs_from_the_exact_one(ball_beam: DerivedModel) -> None:
    d, s = ball_beam, ball_beam.model.symbol
    lin = d.linearisation
    assert lin is not None
    mO, g, rO = s("m_O"), s("g"), s("r_O")
    exact = sp.Matrix([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, mO * g], [0, 0, mO * g, -mO * g * rO]])
    assert sp.simplify(lin.stiffness - exact) == sp.zeros(4, 4)


@pytest.mark.parametrize("label, verdict", [
    ("eq. 20 (F_g)", "differs"), ("eq. 21 (λ)", "agrees"), ("eq. 26 (φ̇_O)", "differs"), ("eq. 27 (S)", "agrees"),
    ("eq. 28 (A S = 0)", "agrees"), ("app. C (m_c22)", "differs"), ("app. C (m_c33)", "differs"),
    ("app. C (C_c)", "differs"), ("eq. 33 (K̄_c)", "differs"), ("eq. 32 (B̄_c)", "agrees"),
])
def test_audit_verdicts(ball_beam_audit: dict[str, str], label: str, verdict: str) -> None:
    assert ball_beam_audit[label] == verdict


def test_explicit_solutions_are_compact_and_solve_the_reduced_equations(ball_beam: DerivedModel) -> None:
    """ẍ_c and λ stay small (the reduced determinant of M_c is trigonometry-free), and M_c ẍ_c = r exactly."""
    d = ball_beam
    assert sp.count_ops(d.xc_ddot) < 1000 and sp.count_ops(d.lam) < 1000  # were 2412 and 2532 with trigsimp
    assert not canonical(d.M_c.det()).has(sp.sin, sp.cos)
    assert is_zero(d.M_c * d.xc_ddot - d.reduced_residual())
