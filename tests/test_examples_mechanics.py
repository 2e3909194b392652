"""The example models (cart_pole, acrobot, pivoted_ball_beam) against independent sympy.physics.mechanics derivations.

Each independent model is written from the physics (frames, points, bodies, forces) with ``LagrangesMethod``; none
reuses the engine's M, F_g or ẍ_c. The accelerations are compared at seeded random states and inputs with the
model's default parameters. Then the exact linearisation is checked controllable, and an LQR on it (python-control)
must bring the NONLINEAR reduced model back to the operating point from the model's scenario.
"""

from __future__ import annotations

from collections.abc import Callable

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from sympy.physics.mechanics import (
    LagrangesMethod,
    Lagrangian,
    Particle,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)

from underact.derive import registry
from underact.derive.engine import DerivedModel, derive

RNG_SEED = 20260611
N_STATES = 20
TOL = 1e-12
NAMES = ("cart_pole", "acrobot", "pivoted_ball_beam")

Numeric = Callable[..., np.ndarray]


@pytest.fixture(scope="module")
def derived() -> dict[str, DerivedModel]:
    return {name: derive(registry.load(name)) for name in NAMES}


def _numeric(d: DerivedModel, e: sp.Basic, args: list[sp.Symbol]) -> Numeric:
    f = sp.lambdify(args, sp.sympify(e).subs(d.model.parameter_values()), "numpy")
    return lambda *z: np.array(f(*z), float).ravel()


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _accelerations(L: sp.Expr, coords: list[sp.Expr], forces: list[tuple[object, object]], frame: ReferenceFrame,
                   d: DerivedModel) -> Numeric:
    """ẍ = M⁻¹ f of ``LagrangesMethod``, as a function of (x, ẋ, u) in the engine's symbols and parameter values."""
    lm = LagrangesMethod(L, coords, forcelist=forces, frame=frame)
    lm.form_lagranges_equations()
    t = dynamicsymbols._t
    to_sym = {c.diff(t): v for c, v in zip(coords, d.xd, strict=True)}
    to_sym |= {c: s for c, s in zip(coords, d.x, strict=True)}
    vals = d.model.parameter_values()
    args = [*d.x, *d.xd, *d.u]
    Mf = sp.lambdify(args, lm.mass_matrix.subs(to_sym).subs(vals), "numpy")
    ff_f = sp.lambdify(args, lm.forcing.subs(to_sym).subs(vals), "numpy")
    return lambda *z: np.linalg.solve(np.array(Mf(*z), float), np.array(ff_f(*z), float).ravel())


def _par(d: DerivedModel, *names: str) -> list[sp.Symbol]:
    return [d.model.symbol(n) for n in names]


def _cart_pole(d: DerivedModel) -> Numeric:
    Mc, mp, lp, Ip, bx, bp, g = _par(d, "M_c", "m_p", "l_p", "I_p", "b_x", "b_p", "g")
    x, th = dynamicsymbols("x theta")
    F = d.model.symbol("F")
    N = ReferenceFrame("N")
    P = N.orientnew("P", "Axis", (-th, N.z))  # θ > 0 leans the rod toward +x: a clockwise rotation
    O = Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", x * N.x)
    C.set_vel(N, x.diff() * N.x)
    G = C.locatenew("G", lp * P.y)
    G.v2pt_theory(C, N, P)
    cart = Particle("cart", C, Mc)
    rod = RigidBody("rod", G, P, mp, (inertia(P, 0, 0, Ip), G))
    rod.potential_energy = mp * g * G.pos_from(O).dot(N.y)
    forces = [(C, (F - bx * x.diff()) * N.x), (P, -bp * P.ang_vel_in(N))]
    return _accelerations(Lagrangian(N, cart, rod), [x, th], forces, N, d)


def _acrobot(d: DerivedModel) -> Numeric:
    m1, m2, l1, lc1, lc2, I1, I2, g = _par(d, "m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g")
    q1, q2 = dynamicsymbols("theta1 theta2")
    tau = d.model.symbol("tau")
    N = ReferenceFrame("N")
    A1 = N.orientnew("A1", "Axis", (q1, N.z))  # link 1 along A1.y, upright at q1 = 0
    A2 = A1.orientnew("A2", "Axis", (q2, A1.z))
    O = Point("O")
    O.set_vel(N, 0)
    G1, E = O.locatenew("G1", lc1 * A1.y), O.locatenew("E", l1 * A1.y)
    G2 = E.locatenew("G2", lc2 * A2.y)
    G1.v2pt_theory(O, N, A1)
    E.v2pt_theory(O, N, A1)
    G2.v2pt_theory(E, N, A2)
    link1 = RigidBody("link1", G1, A1, m1, (inertia(A1, 0, 0, I1), G1))
    link2 = RigidBody("link2", G2, A2, m2, (inertia(A2, 0, 0, I2), G2))
    link1.potential_energy = m1 * g * G1.pos_from(O).dot(N.y)
    link2.potential_energy = m2 * g * G2.pos_from(O).dot(N.y)
    forces = [(A2, tau * N.z), (A1, -tau * N.z)]  # the elbow motor acts between the links
    return _accelerations(Lagrangian(N, link1, link2), [q1, q2], forces, N, d)


def _ball_beam_kinematics(d: DerivedModel) -> tuple[sp.Expr, sp.Expr, ReferenceFrame, ReferenceFrame, Point,
                                                     Point, sp.Expr]:
    """Beam frame, pivot, ball centre and the ball's angular velocity from rolling without slipping."""
    rb, dd = _par(d, "r_b", "d")
    r, th = dynamicsymbols("r theta")
    N = ReferenceFrame("N")
    Bf = N.orientnew("Bf", "Axis", (th, N.z))
    O = Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", r * Bf.x + dd * Bf.y)  # contact point on the beam's top surface
    P = C.locatenew("P", rb * Bf.y)  # ball centre
    P.set_vel(N, P.pos_from(O).dt(N))
    w = sp.Symbol("w_ball")
    v_ball_at_C = P.vel(N) + (w * N.z).cross(C.pos_from(P))
    v_beam_at_C = Bf.ang_vel_in(N).cross(C.pos_from(O))
    slip = (v_ball_at_C - v_beam_at_C).dot(Bf.x)
    assert sp.simplify((v_ball_at_C - v_beam_at_C).dot(Bf.y)) == 0  # no separation along the normal
    omega = sp.solve(slip, w)[0]
    return r, th, N, Bf, O, P, omega


def _pivoted_ball_beam(d: DerivedModel) -> Numeric:
    mb, Jb, mB, JB, g = _par(d, "m_b", "J_b", "m_B", "J_B", "g")
    tau = d.model.symbol("tau")
    r, th, N, Bf, O, P, omega = _ball_beam_kinematics(d)
    Ball = N.orientnew("Ball", "Axis", (dynamicsymbols("psi"), N.z))
    Ball.set_ang_vel(N, omega * N.z)  # the rolling condition, in place of ψ̇
    beam = RigidBody("beam", O, Bf, mB, (inertia(Bf, 0, 0, JB), O))  # balanced: its centre of mass is O
    ball = RigidBody("ball", P, Ball, mb, (inertia(Ball, 0, 0, Jb), P))
    ball.potential_energy = mb * g * P.pos_from(O).dot(N.y)
    return _accelerations(Lagrangian(N, beam, ball), [r, th], [(Bf, tau * N.z)], N, d)


INDEPENDENT = {"cart_pole": _cart_pole, "acrobot": _acrobot, "pivoted_ball_beam": _pivoted_ball_beam}
SCALES = {  # half-ranges of the random (x_c, ẋ_c, u)
    "cart_pole": ([1.0, np.pi], [2.0, 5.0], [5.0]),
    "acrobot": ([np.pi, np.pi], [3.0, 5.0], [10.0]),
    "pivoted_ball_beam": ([0.45, 0.5], [1.0, 2.0], [1.0]),
}


def _random_states(name: str) -> np.ndarray:
    pos, vel, u = SCALES[name]
    scale = np.array([*pos, *vel, *u])
    return np.random.default_rng(RNG_SEED).uniform(-1.0, 1.0, (N_STATES, scale.size)) * scale


@pytest.mark.parametrize("name", NAMES)
def test_reduced_accelerations_match_an_independent_derivation(derived: dict[str, DerivedModel], name: str) -> None:
    d = derived[name]
    assert len(d.x) == 2  # both sides in the same order: (x, θ), (θ1, θ2), (r, θ)
    engine = _numeric(d, d.xc_ddot, [*d.x, *d.xd, *d.u])
    independent = INDEPENDENT[name](d)
    errs = [_rel_err(engine(*z), independent(*z)) for z in _random_states(name)]
    assert max(errs) <= TOL, f"{name}: max relative error {max(errs):.3g}"


def test_ball_beam_full_model_on_the_manifold_matches(derived: dict[str, DerivedModel]) -> None:
    """q̈ of the full model (multipliers substituted) = S ẍ_c + Ṡ ẋ_c with ẍ_c from the minimal derivation."""
    d = derived["pivoted_ball_beam"]
    independent = _pivoted_ball_beam(d)
    q_of_x, S = _numeric(d, d.q_of_x, list(d.x)), _numeric(d, d.S, list(d.x))
    S_dot = _numeric(d, d.S_dot, [*d.x, *d.xd])
    q_ddot = _numeric(d, d.q_ddot, [*d.q, *d.qd, *d.u])
    errs = []
    for z in _random_states("pivoted_ball_beam"):
        xc, xcd, u = z[:2], z[2:4], z[4:]
        Sx, Sd = S(*xc).reshape(4, 2), S_dot(*xc, *xcd).reshape(4, 2)
        expected = Sx @ independent(*z) + Sd @ xcd
        errs.append(_rel_err(q_ddot(*q_of_x(*xc), *(Sx @ xcd), *u), expected))
    assert max(errs) <= TOL, f"max relative error {max(errs):.3g}"


def test_ball_beam_contact_force_is_newtons_law_for_the_ball(derived: dict[str, DerivedModel]) -> None:
    """Rᵀλ = Rᵀ m_b (p̈_b + g e_y): λ is the beam's force on the ball, its normal component (index 1) pushes up."""
    d = derived["pivoted_ball_beam"]
    m = d.model
    assert m.contact_normals == {"contact": 1}
    r, th, N, Bf, O, P, _ = _ball_beam_kinematics(d)
    mb, g = _par(d, "m_b", "g")
    t = dynamicsymbols._t
    xdd = sp.symbols("r_dd theta_dd", real=True)
    acc = P.pos_from(O).dt(N).dt(N).subs({r.diff(t, 2): xdd[0], th.diff(t, 2): xdd[1]})
    newton = sp.Matrix([(mb * (acc + g * N.y)).dot(e) for e in (Bf.x, Bf.y)])
    newton = newton.subs({r.diff(t): d.xd[0], th.diff(t): d.xd[1]}).subs({r: d.x[0], th: d.x[1]})
    f_newton = _numeric(d, newton, [*d.x, *d.xd, *xdd])
    f_engine = _numeric(d, d.constraint_forces["contact"], [*d.q, *d.qd, *d.u])
    q_of_x, S = _numeric(d, d.q_of_x, list(d.x)), _numeric(d, d.S, list(d.x))
    independent = _pivoted_ball_beam(d)
    for z in _random_states("pivoted_ball_beam"):
        xc, xcd, u = z[:2], z[2:4], z[4:]
        got = f_engine(*q_of_x(*xc), *(S(*xc).reshape(4, 2) @ xcd), *u)
        assert _rel_err(got, f_newton(*xc, *xcd, *independent(*z))) <= TOL
    at_rest = f_engine(*q_of_x(0.0, 0.0), 0, 0, 0, 0, 0)
    weight = m.parameter_values()[mb] * m.parameter_values()[g]
    assert at_rest[1] == pytest.approx(weight, rel=1e-12) and abs(at_rest[0]) < 1e-15


def _linear(d: DerivedModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    lin = d.linearisation
    assert lin is not None
    vals = d.model.parameter_values()
    A, B = (np.array(M.subs(vals), float) for M in (lin.A, lin.B))
    x_eq, u_eq = (np.array(v.subs(vals), float).ravel() for v in (lin.x_eq, lin.u_eq))
    return A, B, x_eq, u_eq


@pytest.mark.parametrize("name", NAMES)
def test_linearisation_is_controllable(derived: dict[str, DerivedModel], name: str) -> None:
    A, B, _, _ = _linear(derived[name])
    n = A.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(n)])
    assert np.linalg.matrix_rank(ctrb) == n


@pytest.mark.parametrize("name", NAMES)
def test_lqr_stabilises_the_nonlinear_model_from_the_scenario(derived: dict[str, DerivedModel], name: str) -> None:
    d = derived[name]
    m = d.model
    assert m.controller is not None and m.controller.Q is not None and m.controller.R is not None
    A, B, x_eq, u_eq = _linear(d)
    n = A.shape[0]
    Q = np.diag(np.array(m.controller.Q, float)[:n])  # lq_servo's 5th entry weighs its integrator: not used here
    R = np.diag(np.array(m.controller.R, float))
    K, _, _ = control.lqr(A, B, Q, R, method="scipy")
    f = _numeric(d, d.xc_ddot, [*d.x, *d.xd, *d.u])
    half = n // 2

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        u = u_eq - K @ (s - x_eq)
        return np.concatenate([s[half:], f(*s, *u)])

    (scenario,) = m.scenarios
    state = [*d.x, *d.xd]
    s0 = x_eq.copy()
    for sym, value in scenario.initial.items():
        s0[state.index(sym)] = value
    sol = solve_ivp(rhs, (0.0, scenario.duration), s0, method="DOP853", rtol=1e-9, atol=1e-12)
    assert sol.success
    assert np.max(np.abs(sol.y[:, -1] - x_eq)) < 1e-3
