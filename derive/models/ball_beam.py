"""Ball–beam "palm circle" (seed 001, Nakashima): a ball rolling on a free-flying thin beam in a vertical plane.

Coordinates q = [ᴮp_F, φ_F, ᴮp_O, φ_O] (eq. 3); rolling contact A(q)q̇ = 0 (eq. 14); inputs u = [ᴮf_F, τ_F] at the
beam's centre (eqs 6, 19); control variables x_c = [ᴮp_O, α_F, φ_F] (eq. 22) with q(x_c) from eqs 23–24.
"""

from __future__ import annotations

import sympy as sp

from derive.model import (
    ControlVariables,
    MechanicalModel,
    OperatingPoint,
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
    r_O = parameter("r_O", 0.05, "m", "ball radius", "§4.1")
    m_O = parameter("m_O", 0.1, "kg", "ball mass", "§4.1")
    g = parameter("g", 9.81, "m/s^2", "gravitational acceleration", "§2.3")
    J_F = parameter("J_F", m_F.symbol * l_F.symbol**2 / 12, "kg m^2", "beam inertia about its centre, m_F l_F²/12",
                    "§2.1 (thin plate)")
    J_O = parameter("J_O", m_O.symbol * r_O.symbol**2 / 2, "kg m^2", "ball inertia about its centre, m_O r_O²/2",
                    "§2.1 (the paper models the ball as a uniform disc)")
    a_F0 = parameter("alpha_F0", 0.1, "m", "initial contact coordinate α_F(0) on the beam", "§4.1")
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
    return MechanicalModel(
        name="ball_beam",
        title="Ball–beam palm circle",
        source=SOURCE,
        parameters=params,
        q=q,
        qd=qd,
        kinetic=T,
        potential=V,
        inputs=(f_Fx, f_Fy, tau_F),
        B=B,
        constraints_A=A,
        constraint_frames={"contact_F": R_F},  # eq. 45: ᶜᶠf_C = ᶠR_CFᵀ ᴮR_Fᵀ λ with ᶠR_CF = I
        control=ControlVariables(
            x=x, q_of_x=q_of_x,
            meaning=("ball x position in Σ_B", "ball y position in Σ_B", "contact point on the beam",
                     "beam angle"),
        ),
        outputs={"p_Ox": p_Ox, "p_Oy": p_Oy, "alpha_F": a_F},  # eq. 38
        operating_point=OperatingPoint(state=state0, inputs={f_Fx: 0, f_Fy: u_g, tau_F: 0}),
        notes=(
            "λ is the contact force exerted by the beam on the ball, in Σ_B (eq. 18); the frame 'contact_F' "
            "gives it in the beam's contact frame Σ_CF, [tangential, normal] (eq. 45).",
            "The integration constant of eq. 24 is kept as the parameters alpha_F0, alpha_O0 (§4.1 values); "
            "it fixes φ_O only, which no equation of motion depends on.",
            "The operating input is the gravity compensation u_g of eq. 34; the linearisation is the exact "
            "Jacobian at (x_c, ẋ_c, u) = (0, 0, u_g), not the paper's small-product shortcut (see the audit).",
        ),
    )
