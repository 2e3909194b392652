"""Nonholonomic models: the reduced dynamics in (q, ν) with q̇ = S(q)ν, checked against independent derivations."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from sympy.physics import mechanics as me

from tests.anchors import rolling_disk
from underact.derive import nonholonomic, registry
from underact.derive.engine import DerivedModel, derive
from underact.derive.errors import (
    ConstraintNullSpaceError,
    DimensionError,
    ModelError,
    NotAnEquilibriumError,
    NullSpaceRankError,
)
from underact.derive.model import MechanicalModel, NullSpace, OperatingPoint, coordinates, parameter
from underact.derive.trig import is_zero


@pytest.fixture(scope="module")
def wp() -> DerivedModel:
    return derive(registry.load("wheeled_pendulum"))


# ---------------------------------------------------------------------------------------------------------------
# (a) The wheeled pendulum against an independent Kane derivation (sympy.physics.mechanics).


def _kane(wp: DerivedModel) -> tuple[list[sp.Symbol], sp.Matrix, sp.Matrix]:
    """Mass matrix and forcing of all six u̇ (ν̇ = [v̇, ψ̈, θ̈] first) by Kane's method.

    Built from frames, points and rigid bodies, with the rolling constraints as contact-point velocities: nothing
    of the engine's M, A or S is used.
    """
    m = wp.model
    P = {n: m.symbol(n) for n in ("m_b", "l", "I_xx", "I_yy", "I_zz", "r", "d", "m_w", "J_a", "J_d", "g")}
    x, y, psi, th, phL, phR = me.dynamicsymbols("x y psi theta phi_L phi_R")
    v, w, wz, wth, uL, uR = me.dynamicsymbols("v w omega_z omega_theta u_L u_R")  # w: lateral speed (dependent)
    tau_L, tau_R = m.inputs
    N = me.ReferenceFrame("N")
    H = N.orientnew("H", "Axis", [psi, N.z])  # heading frame: H.x forward, H.y along the axle (left)
    Bf = H.orientnew("B", "Axis", [th, H.y])  # body: B.z leans forward for θ > 0
    WL, WR = H.orientnew("WL", "Axis", [phL, H.y]), H.orientnew("WR", "Axis", [phR, H.y])
    H.set_ang_vel(N, wz * N.z)
    Bf.set_ang_vel(H, wth * H.y)
    WL.set_ang_vel(H, uL * H.y)
    WR.set_ang_vel(H, uR * H.y)
    O = me.Point("O")
    O.set_vel(N, 0)
    Ax = O.locatenew("A", x * N.x + y * N.y + P["r"] * N.z)
    Ax.set_vel(N, v * H.x + w * H.y)
    G = Ax.locatenew("G", P["l"] * Bf.z)
    G.v2pt_theory(Ax, N, Bf)
    CL, CR = Ax.locatenew("CL", P["d"] * H.y), Ax.locatenew("CR", -P["d"] * H.y)
    CL.v2pt_theory(Ax, N, H)
    CR.v2pt_theory(Ax, N, H)
    contact_L, contact_R = CL.locatenew("PL", -P["r"] * N.z), CR.locatenew("PR", -P["r"] * N.z)
    contact_L.v2pt_theory(CL, N, WL)
    contact_R.v2pt_theory(CR, N, WR)
    kd = [x.diff() - (v * sp.cos(psi) - w * sp.sin(psi)), y.diff() - (v * sp.sin(psi) + w * sp.cos(psi)),
          psi.diff() - wz, th.diff() - wth, phL.diff() - uL, phR.diff() - uR]
    rolling = [contact_L.vel(N).dot(H.x), contact_R.vel(N).dot(H.x), contact_L.vel(N).dot(H.y)]  # no slip
    bodies = [
        me.RigidBody("body", G, Bf, P["m_b"], (me.inertia(Bf, P["I_xx"], P["I_yy"], P["I_zz"]), G)),
        me.RigidBody("wheel_L", CL, WL, P["m_w"], (me.inertia(WL, P["J_d"], P["J_a"], P["J_d"]), CL)),
        me.RigidBody("wheel_R", CR, WR, P["m_w"], (me.inertia(WR, P["J_d"], P["J_a"], P["J_d"]), CR)),
    ]
    loads = [(G, -P["m_b"] * P["g"] * N.z), (CL, -P["m_w"] * P["g"] * N.z), (CR, -P["m_w"] * P["g"] * N.z),
             (WL, tau_L * H.y), (WR, tau_R * H.y), (Bf, -(tau_L + tau_R) * H.y)]  # motors: wheel vs body
    kane = me.KanesMethod(N, q_ind=[x, y, psi, th, phL, phR], u_ind=[v, wz, wth], u_dependent=[w, uL, uR],
                          kd_eqs=kd, velocity_constraints=rolling)
    kane.kanes_equations(bodies, loads)
    # Dependent speeds from the rolling constraints (solved here, from the physics: w = 0, r u = v ∓ d ω_z).
    dep = sp.solve(rolling, [w, uL, uR], dict=True)[0]
    # With dependent speeds, Kane's mass matrix and forcing cover all six u̇ (the dynamic equations of the
    # independent speeds and the differentiated constraints), in the order of kane.u.
    assert list(kane.u) == [v, wz, wth, w, uL, uR]
    mm, f = me.msubs(kane.mass_matrix, dep), me.msubs(kane.forcing, dep)
    # Engine state symbols in place of the dynamic symbols.
    q_e, (ve, psid_e, thd_e) = m.q, m.null_space.speeds
    to_e = dict(zip([x, y, psi, th, phL, phR], q_e, strict=True)) | {v: ve, wz: psid_e, wth: thd_e}
    args = [*m.parameter_symbols, *q_e, ve, psid_e, thd_e, *m.inputs]
    return args, me.msubs(mm, to_e), me.msubs(f, to_e)


def test_wheeled_pendulum_matches_kanes_method(wp: DerivedModel) -> None:
    args, mm, f = _kane(wp)
    engine = sp.lambdify(args, wp.xc_ddot, "numpy")
    kane_mm, kane_f = sp.lambdify(args, mm, "numpy"), sp.lambdify(args, f, "numpy")

    def reference(*a: float) -> np.ndarray:
        return np.linalg.solve(np.asarray(kane_mm(*a), dtype=float), np.asarray(kane_f(*a), dtype=float))[:3]

    params = [wp.model.parameter_values()[p] for p in wp.model.parameter_symbols]
    rng = np.random.default_rng(20261214)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        q[3] = rng.uniform(-1.2, 1.2)  # pitch
        nu = rng.uniform(-2.0, 2.0, 3)
        tau = rng.uniform(-0.5, 0.5, 2)
        a = np.asarray(engine(*params, *q, *nu, *tau), dtype=float).ravel()
        b = np.asarray(reference(*params, *q, *nu, *tau), dtype=float).ravel()
        worst = max(worst, float(np.linalg.norm(a - b) / np.linalg.norm(b)))
    print(f"max relative error of nu_dot against KanesMethod over 20 states: {worst:.3g}")
    assert worst <= 1e-12


# ---------------------------------------------------------------------------------------------------------------
# (b) The basis: A·S = 0 by proof, full column rank; the basis the engine would choose.


def test_wheeled_pendulum_basis_is_a_null_space_basis(wp: DerivedModel) -> None:
    assert wp.AS.shape == (3, 3) and is_zero(wp.AS)
    assert is_zero((wp.A * wp.S).applyfunc(sp.trigsimp))
    assert wp.x_kinematics.shape == (6, 1) and is_zero(wp.x_kinematics - wp.S * sp.Matrix(wp.xd))
    f = sp.lambdify([*wp.model.parameter_symbols, *wp.q], wp.S, "numpy")
    params = [wp.model.parameter_values()[p] for p in wp.model.parameter_symbols]
    rng = np.random.default_rng(3)
    for _ in range(5):
        assert np.linalg.matrix_rank(np.asarray(f(*params, *rng.uniform(-3, 3, 6)), dtype=float)) == 3
    assert wp.speed_meanings()[0].startswith("forward speed")


def test_full_model_with_multipliers_agrees_with_the_reduced_one(wp: DerivedModel) -> None:
    """q̈ of the full model (λ from A, eq. 21) on q̇ = Sν equals d/dt(Sν) = Ṡν + Sν̇ of the reduced one."""
    values = {k: sp.Float(v) for k, v in wp.model.parameter_values().items()}
    args = [*wp.q, *wp.xd, *wp.u]
    full = sp.lambdify(args, wp.q_ddot.xreplace(values).xreplace(dict(zip(wp.qd, wp.x_kinematics, strict=True))),
                       "numpy", cse=True)
    reduced = sp.lambdify(args, (wp.S_dot * sp.Matrix(wp.xd) + wp.S * wp.xc_ddot).xreplace(values), "numpy")
    rng = np.random.default_rng(11)
    for _ in range(5):
        z = [*rng.uniform(-np.pi, np.pi, 6), *rng.uniform(-2, 2, 3), *rng.uniform(-0.5, 0.5, 2)]
        a, b = np.ravel(full(*z)).astype(float), np.ravel(reduced(*z)).astype(float)
        assert np.linalg.norm(a - b) <= 1e-10 * np.linalg.norm(b)


def test_basis_the_engine_chooses_for_the_wheeled_pendulum(wp: DerivedModel) -> None:
    # Left to itself (S=None) the engine solves for ẋ, ẏ, φ̇_R in terms of ν = [ψ̇, θ̇, φ̇_L]: of the three constant
    # minors (−2d on ẋ, ẏ, ψ̇; −r on ẋ, ẏ, φ̇_L; r on ẋ, ẏ, φ̇_R) the last gives the smallest S.
    nu = sp.symbols("nu1:4", real=True)
    S = nonholonomic.choose_basis(wp.A, wp.q, wp.qd, nu)
    assert is_zero(wp.A * S)
    assert nonholonomic.unit_rows(S) == {0: 2, 1: 3, 2: 4}
    d, r = wp.model.symbol("d"), wp.model.symbol("r")
    assert S[5, :] == sp.Matrix([[2 * d / r, 0, 1]])


# ---------------------------------------------------------------------------------------------------------------
# (c) Small models with textbook equations, the basis chosen by the engine.


def rolling_disc(S: sp.Matrix | None = None) -> MechanicalModel:
    """A vertical disc rolling on the plane (q = [x, y, θ heading, φ roll]), steered by τ_θ and driven by τ_φ."""
    m, r = parameter("m", 1.0, "kg", "mass"), parameter("r", 0.2, "m", "radius")
    I_, J_ = parameter("I", 0.01, "kg m^2", "about the vertical"), parameter("J", 0.02, "kg m^2", "about the axle")
    (x, y, th, phi), (xd, yd, thd, phid) = coordinates("x y theta phi")
    tau_th, tau_phi = sp.symbols("tau_theta tau_phi", real=True)
    rr = r.symbol
    return MechanicalModel(
        name="rolling_disc", title="rolling disc", source="Bloch, Nonholonomic Mechanics and Control, §1.4",
        parameters=(m, r, I_, J_), q=(x, y, th, phi), qd=(xd, yd, thd, phid),
        kinetic=(m.symbol * (xd**2 + yd**2) + I_.symbol * thd**2 + J_.symbol * phid**2) / 2,
        potential=sp.Integer(0), inputs=(tau_th, tau_phi), B=sp.Matrix([[0, 0], [0, 0], [1, 0], [0, 1]]),
        constraints_A=sp.Matrix([[1, 0, 0, -rr * sp.cos(th)], [0, 1, 0, -rr * sp.sin(th)]]),
        null_space=NullSpace(speeds=sp.symbols("nu_1 nu_2", real=True), S=S),
    )


def test_rolling_disc_textbook_equations() -> None:
    d = derive(rolling_disc())
    m = d.model
    I_, J_, mm, r = (m.symbol(n) for n in ("I", "J", "m", "r"))
    x, y, th, phi = m.q
    tau_th, tau_phi = m.inputs
    n1, n2 = d.xd
    # The engine solves for ẋ, ẏ (minor = identity): ν = [θ̇, φ̇], ẋ = r cos θ φ̇, ẏ = r sin θ φ̇.
    assert d.S == sp.Matrix([[0, r * sp.cos(th)], [0, r * sp.sin(th)], [1, 0], [0, 1]])
    assert is_zero(d.x_kinematics - sp.Matrix([r * sp.cos(th) * n2, r * sp.sin(th) * n2, n1, n2]))
    # Bloch §1.4: I θ̈ = τ_θ, (J + m r²) φ̈ = τ_φ.
    assert is_zero(d.xc_ddot - sp.Matrix([tau_th / I_, tau_phi / (J_ + mm * r**2)]))
    assert is_zero(d.M_c - sp.diag(I_, J_ + mm * r**2)) and is_zero(d.C_c)
    assert "velocities of x, y" in nonholonomic.basis_origin(m, d.A, d.S)
    assert d.speed_meanings() == ["velocity of theta", "velocity of phi"]


def knife_edge() -> MechanicalModel:
    """A skate on the plane: q = [x, y, θ], no motion across the blade, thrust F along it and torque τ."""
    m, J = parameter("m", 2.0, "kg", "mass"), parameter("J", 0.05, "kg m^2", "inertia about the vertical")
    (x, y, th), (xd, yd, thd) = coordinates("x y theta")
    F, tau = sp.symbols("F tau", real=True)
    return MechanicalModel(
        name="knife_edge", title="knife edge", source="Bloch, Nonholonomic Mechanics and Control, §1.6",
        parameters=(m, J), q=(x, y, th), qd=(xd, yd, thd),
        kinetic=(m.symbol * (xd**2 + yd**2) + J.symbol * thd**2) / 2, potential=sp.Integer(0),
        inputs=(F, tau), B=sp.Matrix([[sp.cos(th), 0], [sp.sin(th), 0], [0, 1]]),
        constraints_A=sp.Matrix([[sp.sin(th), -sp.cos(th), 0]]),
        null_space=NullSpace(speeds=sp.symbols("nu_1 nu_2", real=True)),
        operating_point=OperatingPoint(state={x: 0, y: 0, th: sp.pi / 4, sp.Symbol("nu_1", real=True): 0,
                                              sp.Symbol("nu_2", real=True): 0}, inputs={F: 0, tau: 0}),
    )


def test_knife_edge_textbook_equations() -> None:
    d = derive(knife_edge())
    mm, J = d.model.symbol("m"), d.model.symbol("J")
    x, y, th = d.q
    F, tau = d.u
    # Textbook (multiplier) form: m ẍ = F cos θ + λ sin θ, m ÿ = F sin θ − λ cos θ, J θ̈ = τ, and differentiating
    # ẋ sin θ − ẏ cos θ = 0 gives λ = −m θ̇ (ẋ cos θ + ẏ sin θ).
    xd, yd, thd = (d.x_kinematics[i] for i in range(3))
    lam = -mm * thd * (xd * sp.cos(th) + yd * sp.sin(th))
    qdd_textbook = sp.Matrix([(F * sp.cos(th) + lam * sp.sin(th)) / mm, (F * sp.sin(th) - lam * sp.cos(th)) / mm,
                              tau / J])
    qdd_reduced = d.S_dot * sp.Matrix(d.xd) + d.S * d.xc_ddot  # d/dt (S ν)
    assert is_zero(sp.simplify(qdd_reduced - qdd_textbook))
    # Every 1×1 minor but θ's depends on θ; the engine takes ẋ (lexicographically first) as dependent.
    assert nonholonomic.unit_rows(d.S) == {0: 1, 1: 2}
    lin = d.linearisation
    assert lin is not None and lin.A.shape == (5, 5) and lin.state == (*d.q, *d.xd)


# ---------------------------------------------------------------------------------------------------------------
# (d) Declarations the engine refuses.


def test_constrained_model_with_neither_control_nor_null_space() -> None:
    with pytest.raises(ModelError, match="ControlVariables.*integrable.*NullSpace.*nonholonomic"):
        derive(dataclasses.replace(rolling_disk(), control=None))
    with pytest.raises(ModelError, match="ControlVariables.*NullSpace"):
        derive(dataclasses.replace(rolling_disc(), null_space=None))


def test_declared_basis_outside_the_null_space_names_the_entries() -> None:
    r, th = sp.Symbol("r", positive=True), sp.Symbol("theta", real=True)
    wrong = sp.Matrix([[0, r * sp.sin(th)], [0, r * sp.cos(th)], [1, 0], [0, 1]])  # sin and cos swapped
    with pytest.raises(ConstraintNullSpaceError) as e:
        derive(rolling_disc(S=wrong))
    assert [(i, j) for i, j, _ in e.value.entries] == [(0, 1), (1, 1)]
    assert "(A·S)[0,1] = " in str(e.value) and "declared NullSpace basis" in str(e.value)


def test_declared_basis_of_deficient_rank() -> None:
    r, th = sp.Symbol("r", positive=True), sp.Symbol("theta", real=True)
    col = sp.Matrix([r * sp.cos(th), r * sp.sin(th), 0, 1])
    with pytest.raises(NullSpaceRankError, match="full column rank 2.*nu_1.*nu_2"):
        derive(rolling_disc(S=col.row_join(2 * col)))  # both columns admissible, but parallel


def test_null_space_declaration_errors() -> None:
    with pytest.raises(DimensionError, match="leave 2 independent velocities"):
        derive(dataclasses.replace(rolling_disc(), null_space=NullSpace(speeds=(sp.Symbol("nu", real=True),))))
    m = rolling_disk()
    with pytest.raises(ModelError, match="not both"):
        derive(dataclasses.replace(m, null_space=NullSpace(speeds=(sp.Symbol("nu", real=True),))))


# ---------------------------------------------------------------------------------------------------------------
# (e) Linearisation at upright: cyclic coordinates, controllability, LQR on the nonlinear reduced model.


def test_upright_linearisation_lqr_stabilises_the_nonlinear_model(wp: DerivedModel) -> None:
    lin = wp.linearisation
    assert lin is not None and lin.state == (*wp.q, *wp.xd) and lin.A.shape == (9, 9)
    ctl = wp.model.controller
    assert ctl is not None and ctl.kind == "lqr"
    excluded = [lin.state.index(s) for s in ctl.excluded]
    kept = [i for i in range(9) if i not in excluded]
    assert [lin.state[i].name for i in kept] == ["theta", "v", "psi_dot", "theta_dot"]
    # Cyclic: no kept state's derivative depends on x, y, ψ, φ_L, φ_R at the operating point.
    assert all(lin.A[i, j] == 0 for i in kept for j in excluded)
    values = wp.model.parameter_values()
    A = np.array(lin.A.subs(values), dtype=float)[np.ix_(kept, kept)]
    B = np.array(lin.B.subs(values), dtype=float)[kept, :]
    assert np.linalg.matrix_rank(control.ctrb(A, B)) == 4
    assert max(np.linalg.eigvals(A).real) > 1.0  # upright is unstable
    K, _, poles = control.lqr(A, B, np.diag(ctl.Q), np.diag(ctl.R), method="scipy")
    assert max(poles.real) < 0

    p = wp.model.parameter_symbols
    args = [*p, *wp.q, *wp.xd, *wp.u]
    kin = sp.lambdify(args, wp.x_kinematics, "numpy")
    acc = sp.lambdify(args, wp.xc_ddot, "numpy")
    pv = [values[s] for s in p]

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        u = -K @ z[kept]
        return np.concatenate([np.ravel(kin(*pv, *z, *u)), np.ravel(acc(*pv, *z, *u))]).astype(float)

    z0 = np.zeros(9)
    z0[wp.q.index(wp.model.symbol("theta"))] = 0.1
    sol = solve_ivp(rhs, (0.0, 8.0), z0, rtol=1e-9, atol=1e-12, dense_output=True)
    assert sol.success
    theta = sol.y[3]
    settled = sol.t[np.nonzero(np.abs(theta) > 1e-3)[0][-1]]
    print(f"LQR from theta = 0.1 rad: |theta| < 1e-3 rad after {settled:.2f} s; |theta(8 s)| = {abs(theta[-1]):.2e}, "
          f"peak torque {np.max(np.abs(K @ sol.y[kept])):.3f} N m, travel {sol.y[0, -1]:.3f} m")
    assert abs(theta[-1]) < 1e-3 and settled < 6.0
    assert np.max(np.abs(sol.y[kept, -1])) < 1e-3


def test_named_speeds_and_their_errors() -> None:
    m = rolling_disc()
    x, y, th, phi = m.q
    xd, yd, thd, phid = m.qd
    named = derive(dataclasses.replace(m, null_space=NullSpace(speeds=(thd, phid))))  # the same choice, named
    assert is_zero(named.S - derive(m).S) and named.xd == (thd, phid)
    with pytest.raises(ModelError, match="minor of A on the other columns .*identically zero"):
        derive(dataclasses.replace(m, null_space=NullSpace(speeds=(xd, yd))))  # ẋ, ẏ do not determine θ̇
    with pytest.raises(ModelError, match="every speed is the velocity symbol of a coordinate .*or none is"):
        derive(dataclasses.replace(m, null_space=NullSpace(speeds=(thd, sp.Symbol("nu", real=True)))))
    r = m.symbol("r")
    S = sp.Matrix([[0, r * sp.cos(th)], [0, r * sp.sin(th)], [2, 0], [0, 1]])  # θ̇ = 2ν_0, not ν_0
    with pytest.raises(ModelError, match="speed theta_dot is the velocity of theta, but row 2 of S"):
        derive(dataclasses.replace(m, null_space=NullSpace(speeds=(thd, phid), S=S)))


def test_operating_point_that_is_not_an_equilibrium() -> None:
    m = knife_edge()
    F, tau = m.inputs
    pushed = OperatingPoint(state=dict(m.operating_point.state), inputs={F: 1.0, tau: 0})
    with pytest.raises(NotAnEquilibriumError, match=r"nu_1_dot \(M_c·ν̇\)"):
        derive(dataclasses.replace(m, operating_point=pushed))
    moving = OperatingPoint(state={**m.operating_point.state, sp.Symbol("nu_2", real=True): 1}, inputs={F: 0, tau: 0})
    with pytest.raises(NotAnEquilibriumError, match="nu_2: nonzero velocity"):
        derive(dataclasses.replace(m, operating_point=moving))


def test_knife_edge_report_names_the_singularity_of_the_chosen_basis() -> None:
    d = derive(knife_edge())
    text = nonholonomic.basis_origin(d.model, d.A, d.S)
    assert "velocities of x" in text and "undefined where sin(theta) = 0" in text
