"""Ball–beam "palm circle" (seed 001, Nakashima): a ball rolling on a free-flying thin beam in a vertical plane.

Coordinates q = [ᴮp_F, φ_F, ᴮp_O, φ_O] (eq. 3); rolling contact A(q)q̇ = 0 (eq. 14); inputs u = [ᴮf_F, τ_F] at the
beam's centre (eqs 6, 19); control variables x_c = [ᴮp_O, α_F, φ_F] (eq. 22) with q(x_c) from eqs 23–24.
"""

from __future__ import annotations

import math

import sympy as sp

from underact import (
    Choice,
    Controller,
    ControlVariables,
    MechanicalModel,
    OperatingPoint,
    PrintedLinearisation,
    Quantity,
    Reference,
    Scenario,
    Sweep,
    Uniform,
    coordinates,
    parameter,
    rotation,
    velocity_of,
)

SOURCE = "seed 001: A. Nakashima, 'A Control Method of Juggling Task for Ball-beam System' (Nanzan University)"


def model() -> MechanicalModel:
    """The ball–beam system of seed 001 with the parameters of its §4.1."""
    l_F = parameter("l_F", 0.5, "m", "beam length", "§4.1")
    m_F = parameter("m_F", 0.5, "kg", "beam mass", "§4.1")
    r_O_value = 0.05
    r_O = parameter("r_O", r_O_value, "m", "ball radius", "§4.1")
    m_O = parameter("m_O", 0.1, "kg", "ball mass", "§4.1")
    g = parameter("g", 9.81, "m/s^2", "gravitational acceleration", "§2.3")
    J_F = parameter("J_F", m_F.symbol * l_F.symbol**2 / 12, "kg m^2", "beam inertia about its centre, m_F l_F²/12",
                    "§2.1 (thin plate)")
    J_O = parameter("J_O", m_O.symbol * r_O.symbol**2 / 2, "kg m^2", "ball inertia about its centre, m_O r_O²/2",
                    "§2.1 (the paper models the ball as a uniform disc)")
    # §4.1 initial state: p_F(0) = 0, φ_F(0) = −5°, α_F(0) = 0.1 m, α_O(0) = −90°; the integration constant of
    # eq. 24 (alpha_F0, alpha_O0) is this initial contact, so that φ_O(q(x_c)) starts where the scenario does.
    aF0_value, phi0 = 0.1, math.radians(-5.0)
    a_F0 = parameter("alpha_F0", aF0_value, "m", "initial contact coordinate α_F(0) on the beam", "§4.1")
    a_O0_p = parameter("alpha_O0", -sp.pi / 2, "rad", "initial contact angle α_O(0) on the ball", "§4.1 (−90°)",
                       positive=False)
    a_O0 = a_O0_p.symbol
    params = (l_F, m_F, r_O, m_O, g, J_F, J_O, a_F0, a_O0_p)
    mF, mO, rO, gg, JF, JO = m_F.symbol, m_O.symbol, r_O.symbol, g.symbol, J_F.symbol, J_O.symbol

    q, qd = coordinates("p_Fx p_Fy phi_F p_Ox p_Oy phi_O")
    p_Fx, p_Fy, phi_F, p_Ox, p_Oy, phi_O = q
    v_Fx, v_Fy, w_F, v_Ox, v_Oy, w_O = qd
    p_F, p_O = sp.Matrix([p_Fx, p_Fy]), sp.Matrix([p_Ox, p_Oy])
    e_x = sp.Matrix([1, 0])
    R_F, R_O, R90 = rotation(phi_F), rotation(phi_O), rotation(sp.pi / 2)

    # Lagrangian, eq. 15.
    T = (mF * (v_Fx**2 + v_Fy**2) + JF * w_F**2 + mO * (v_Ox**2 + v_Oy**2) + JO * w_O**2) / 2
    V = mF * gg * p_Fy + mO * gg * p_Oy

    # Contact coordinates as functions of q (eqs 10, 11) and the rolling constraint A(q) (eq. 14).
    alpha_F = (e_x.T * R_F.T * (p_O - p_F))[0]
    alpha_O = phi_F - phi_O - sp.pi / 2
    p_CF = sp.Matrix([alpha_F, 0])
    p_CO = rO * sp.Matrix([sp.cos(alpha_O), sp.sin(alpha_O)])
    A_F = sp.eye(2).row_join(R90 * R_F * p_CF)
    A_O = sp.eye(2).row_join(R90 * R_O * p_CO)
    A = A_F.row_join(-A_O)

    f_Fx, f_Fy, tau_F = sp.symbols("f_Fx f_Fy tau_F", real=True)
    B = sp.eye(3).col_join(sp.zeros(3, 3))  # eq. 19

    # Control variables, eqs 22–24: p_F = p_O − R_F ᶠp_O, φ_O from the integrated rolling condition.
    a_F = sp.Symbol("alpha_F", real=True)
    x = (p_Ox, p_Oy, a_F, phi_F)
    p_F_of_x = p_O - R_F * sp.Matrix([a_F, rO])
    phi_O_of_x = phi_F - a_F / rO + a_F0.symbol / rO - a_O0 - sp.pi / 2
    q_of_x = sp.Matrix([p_F_of_x[0], p_F_of_x[1], phi_F, p_Ox, p_Oy, phi_O_of_x])

    u_g = (mF + mO) * gg  # eq. 34
    state0 = {s: 0 for s in x} | {velocity_of(s): 0 for s in x}
    # Eq. 10: α_F = e_xᵀ R_Fᵀ (p_O − p_F), the inverse of q(x_c) on the constraint manifold.
    x_of_q = sp.Matrix([p_Ox, p_Oy, alpha_F, phi_F])

    # §4.1: α_F tracks −A cos(2π f t) with A = 0.1 m, f = 0.2 Hz; p_O and φ_F are regulated to 0.
    t = sp.Symbol("t", real=True)
    amp = parameter("ref_amplitude", 0.1, "m", "amplitude of the α_F reference", "§4.1")
    freq = parameter("ref_frequency", 0.2, "Hz", "frequency of the α_F reference", "§4.1")
    reference = Reference(time=t, r={a_F: -amp.symbol * sp.cos(2 * sp.pi * freq.symbol * t)},
                          parameters=(amp, freq), frequency_hz=0.2)
    controller = Controller(
        kind="lq_servo",
        Q=(100.0, 100.0, 100.0, 1.0) + (1.0,) * 4 + (100.0,) * 3,  # blockdiag(Q_p, Q_v, Q_y)
        R=(1.0, 1.0, 1.0),
        sample_times=(0.001, 0.02),
        reference=reference,
        # Beyond the paper (issue 15): law 46+FF, the periodic stable inversion of the α_F reference.
        options={"feedforward": 1.0},
        source="§4.1: Q = blockdiag(Q_p, Q_v, Q_y), Q_p = diag(100, 100, 100, 1), Q_v = I₄, Q_y = 100 I₃; the "
               "paper gives no R, R = I₃ is this project's choice; sample times 1 ms and the 20 ms of a typical "
               "vision loop",
    )
    p_O0 = (aF0_value * math.cos(phi0) - r_O_value * math.sin(phi0),
            aF0_value * math.sin(phi0) + r_O_value * math.cos(phi0))
    paper41 = Scenario(
        name="paper41", initial={p_Ox: p_O0[0], p_Oy: p_O0[1], a_F: aF0_value, phi_F: phi0}, duration=20.0,
        step=1e-3, description="seed 001 §4.1: p_F(0) = 0, φ_F(0) = −5°, α_F(0) = 0.1 m, α_O(0) = −90°, at rest, "
                               "20 s",
    )
    # make sweep: law 46 on the full constrained plant of §4.1 under ±30 % mismatch of the ball's mass and radius
    # and of the beam's mass and inertia (the controller keeps the nominal design), each sample time redesigned
    # (discrete LQ servo at that Ts), and white measurement noise of up to 1 mm / 0.1° on the positions and
    # 1 cm/s / 1°/s on the velocities per sample. Success: the ball stays within 3 cm of the origin and α_F
    # within 5 cm of its reference over the last 2 s (nominal law 46: 8 mm and 1.5 cm).
    mm, deg = 1e-3, math.pi / 180
    mismatch = Sweep(
        name="mismatch",
        parameters={p.symbol: Uniform(0.7, 1.3, relative=True) for p in (m_O, r_O, J_F, m_F)},
        sample_times=Choice((0.001, 0.002, 0.005, 0.01, 0.02, 0.03)),
        noise={p_Ox: Uniform(0, mm), p_Oy: Uniform(0, mm), a_F: Uniform(0, mm), phi_F: Uniform(0, 0.1 * deg),
               velocity_of(p_Ox): Uniform(0, 10 * mm), velocity_of(p_Oy): Uniform(0, 10 * mm),
               velocity_of(a_F): Uniform(0, 10 * mm), velocity_of(phi_F): Uniform(0, deg)},
        runs=10_000, seed=2026, scenario="paper41", law="46",
        success={"p_Ox": 0.03, "p_Oy": 0.03, "alpha_F": 0.05},
        units={"p_Ox": "m", "p_Oy": "m", "alpha_F": "m", "phi_F": "rad", "p_Ox_dot": "m/s", "p_Oy_dot": "m/s",
               "alpha_F_dot": "m/s", "phi_F_dot": "rad/s"},
        description="law 46, §4.1 on the full constrained plant: m_O, r_O, J_F, m_F each ±30 % (uniform), sample "
                    "time 1-30 ms (redesigned at each), measurement noise up to 1 mm, 0.1°, 1 cm/s, 1°/s",
    )
    printed = tuple(_printed_linearisation(name, label, m11, mF, rO, gg, JF, JO)
                    for name, label, m11 in (("appendix_C_mass", "(m_F + m_O) I2", mF + mO),
                                             ("eq32_list_mass", "m_F I2", mF)))
    return MechanicalModel(
        name="ball_beam", title="Ball–beam palm circle",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(f_Fx, f_Fy, tau_F),
        B=B,
        constraints_A=A,
        constraint_frames={"contact_F": R_F},  # eq. 45: ᶜᶠf_C = ᶠR_CFᵀ ᴮR_Fᵀ λ with ᶠR_CF = I
        contact_normals={"contact_F": 1},  # [tangential, normal]
        control=ControlVariables(
            x=x, q_of_x=q_of_x, x_of_q=x_of_q,
            meaning=("ball x position in Σ_B", "ball y position in Σ_B", "contact point on the beam",
                     "beam angle"),
        ),
        outputs={"p_Ox": p_Ox, "p_Oy": p_Oy, "alpha_F": a_F},  # eq. 38
        quantities={"p_Fx": Quantity("m", "beam centre x in Σ_B"), "p_Fy": Quantity("m", "beam centre y in Σ_B"),
                    "phi_F": Quantity("rad", "beam angle"), "p_Ox": Quantity("m", "ball x position in Σ_B"),
                    "p_Oy": Quantity("m", "ball y position in Σ_B"), "phi_O": Quantity("rad", "ball angle"),
                    "alpha_F": Quantity("m"), "f_Fx": Quantity("N", "force on the beam along x of Σ_B (eq. 19)"),
                    "f_Fy": Quantity("N", "force on the beam along y of Σ_B (eq. 19)"),
                    "tau_F": Quantity("N m", "torque on the beam (eq. 19)")},
        operating_point=OperatingPoint(state=state0, inputs={f_Fx: 0, f_Fy: u_g, tau_F: 0}),
        controller=controller,
        scenarios=(paper41,),
        sweeps=(mismatch,),
        printed_linearisations=printed,
        notes=(
            "λ is the contact force exerted by the beam on the ball, in Σ_B (eq. 18); the frame 'contact_F' "
            "gives it in the beam's contact frame Σ_CF, [tangential, normal] (eq. 45).",
            "The integration constant of eq. 24 is kept as the parameters alpha_F0, alpha_O0 (§4.1 values); "
            "it fixes φ_O only, which no equation of motion depends on.",
            "The operating input is the gravity compensation u_g of eq. 34; the linearisation is the exact "
            "Jacobian at (x_c, ẋ_c, u) = (0, 0, u_g), not the paper's small-product shortcut (see the audit).",
        ),
    )


def _printed_linearisation(name: str, label: str, m11: sp.Expr, mF: sp.Symbol, rO: sp.Symbol, g: sp.Symbol,
                           JF: sp.Symbol, JO: sp.Symbol) -> PrintedLinearisation:
    """Seed 001 eqs 32–33 as printed: M̄_c (with the given m̄_c11), K̄_c, B̄_c in x_c = [p_Ox, p_Oy, α_F, φ_F]."""
    M = sp.Matrix([
        [m11, 0, -mF, mF * rO],
        [0, m11, 0, 0],
        [-mF, 0, mF + JO / rO**2, -(mF * rO + JO / rO)],
        [mF * rO, 0, -(mF * rO + JO / rO), mF * rO**2 + JF + JO],
    ])
    K = sp.zeros(4, 4)
    K[2, 3] = -mF * g
    K[3, 3] = mF * g * rO
    Bc = sp.Matrix([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [rO, 0, 1]])
    note = ("seed 001 eqs 32-33 as printed (K_c rows alpha_F: [0,0,0,-m_F g], phi_F: [0,0,0,m_F g r_O]), "
            "designed with the same Q, R and closed around the exact linear plant")
    return PrintedLinearisation(name=name, label=label, mass=M, stiffness=K, input_matrix=Bc, note=note)
