"""Ball and beam: a beam pivoted at its centre and driven by a torque τ, a solid ball rolling on top of it.

Coordinates q = [θ, x_b, y_b, φ_b]: θ the beam angle (counterclockwise from horizontal), (x_b, y_b) the ball's
centre in the world frame (x right, y up, origin on the pivot axis), φ_b the ball's rotation angle
(counterclockwise). The beam's unit vectors are e_t = (cos θ, sin θ) along it and e_n = (−sin θ, cos θ) up from it;
its top surface is at height d above the pivot axis (the axis runs along the beam's centre line, so the beam is
balanced about it), and the ball's centre is at p_b = r e_t + (d + r_b) e_n, r the contact coordinate along the beam.

The contact is written as velocity constraints A(q)q̇ = 0 (2 rows, world x and y): the beam's material point under
the ball, p_b − r_b e_n, moves as the ball's material point there, v_beam − v_ball = θ̇ J (p_b − r_b e_n) − ṗ_b −
r_b φ̇_b e_t = 0 (J the rotation by 90°). With this sign λ is the force of the beam on the ball in the world frame
and R(θ)ᵀλ = [tangential, normal]: the normal force (index 1) is positive when the beam pushes the ball up. The
normal row is the derivative of e_n·p_b = d + r_b; on that manifold the tangential row integrates to
r + r_b (φ_b − θ) = const, which q(x_c) keeps as the parameter phi_b0.

Values: ball of the Control Tutorials for MATLAB & Simulink (CTMS) "Ball & Beam" example (0.11 kg, 15 mm radius,
its beam length 1.0 m); the beam is a 1.0 m × 25 mm × 10 mm aluminium flat bar, mass and inertia computed.
"""

from __future__ import annotations

import sympy as sp

from underact import (
    ControlVariables,
    MechanicalModel,
    OperatingPoint,
    Quantity,
    Reference,
    Scenario,
    bryson,
    coordinates,
    parameter,
    rotation,
    velocity_of,
)

SOURCE = ("Control Tutorials for MATLAB & Simulink (Messner, Tilbury), 'Ball & Beam: System Modeling' (ball values); "
          "the torque-driven centre-pivoted beam of Hauser, Sastry, Kokotović, IEEE TAC 37(3), 1992")

#: Bryson's rule on the LQ servo's extended state [r, θ, ṙ, θ̇, w_r] (w_r = ∫(r_ref − r) dt) and on τ.
ALLOWED = (0.05, 0.2, 0.3, 2.0, 0.01)
TAU_MAX = 0.5


def model() -> MechanicalModel:
    """The ball and beam, its rolling contact exact, with an LQ servo tracking a slow sinusoid in r."""
    m_b = parameter("m_b", 0.11, "kg", "ball mass", "CTMS Ball & Beam")
    r_b = parameter("r_b", 0.015, "m", "ball radius (also its rolling radius: it rolls on the flat top surface)",
                    "CTMS Ball & Beam")
    J_b = parameter("J_b", sp.Rational(2, 5) * m_b.symbol * r_b.symbol**2, "kg m^2",
                    "ball inertia about its centre, 2/5 m_b r_b² (uniform solid sphere)", "uniform sphere")
    L = parameter("L", 1.0, "m", "beam length", "CTMS Ball & Beam")
    m_B = parameter("m_B", 0.675, "kg", "beam mass", "aluminium flat bar: 2700 kg/m³ · 1.0 m · 25 mm · 10 mm")
    J_B = parameter("J_B", m_B.symbol * L.symbol**2 / 12, "kg m^2", "beam inertia about the pivot, m_B L²/12",
                    "uniform bar (the thickness adds 0.01 %; motor and hub inertia not modelled)")
    d = parameter("d", 0.005, "m", "height of the beam's top surface above the pivot axis",
                  "half the 10 mm thickness: the axis runs along the centre line")
    g = parameter("g", 9.8, "m/s^2", "gravitational acceleration", "CTMS Ball & Beam")
    phi_b0 = parameter("phi_b0", 0, "rad", "ball angle φ_b when r = 0 and θ = 0 (integration constant)",
                       "arbitrary: no equation of motion depends on it", positive=False)
    params = (m_b, r_b, J_b, L, m_B, J_B, d, g, phi_b0)
    mb, rb, Jb, JB, dd, gg = m_b.symbol, r_b.symbol, J_b.symbol, J_B.symbol, d.symbol, g.symbol

    q, qd = coordinates("theta x_b y_b phi_b")
    theta, x_b, y_b, phi_b = q
    w, vx, vy, w_b = qd
    R = rotation(theta)
    e_t, e_n, J = R[:, 0], R[:, 1], rotation(sp.pi / 2)
    p_b = sp.Matrix([x_b, y_b])
    T = (JB * w**2 + mb * (vx**2 + vy**2) + Jb * w_b**2) / 2
    V = mb * gg * y_b  # the beam's centre of mass is on the pivot axis
    A = (J * (p_b - rb * e_n)).row_join(-sp.eye(2)).row_join(-rb * e_t)  # v_beam − v_ball at the contact

    r = sp.Symbol("r", real=True)
    r_dot, theta_dot = velocity_of(r), w
    p_of_x = r * e_t + (dd + rb) * e_n
    q_of_x = sp.Matrix([theta, p_of_x[0], p_of_x[1], theta - r / rb + phi_b0.symbol])
    x_of_q = sp.Matrix([(e_t.T * p_b)[0], theta])

    tau, t = sp.Symbol("tau", real=True), sp.Symbol("t", real=True)
    amp = parameter("r_amplitude", 0.05, "m", "amplitude of the reference r(t)", "chosen: a tenth of the beam")
    freq = parameter("r_frequency", 0.1, "Hz", "frequency of the reference r(t)", "chosen: a slow sinusoid")
    reference = Reference(time=t, r={r: amp.symbol * sp.sin(2 * sp.pi * freq.symbol * t)}, parameters=(amp, freq),
                          frequency_hz=0.1)
    return MechanicalModel(
        name="pivoted_ball_beam", title="Ball and beam (centre pivot, torque input)",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(tau,),
        B=sp.Matrix([[1], [0], [0], [0]]),  # τ from the motor on the beam
        constraints_A=A,
        constraint_frames={"contact": R},
        contact_normals={"contact": 1},
        control=ControlVariables(x=(r, theta), q_of_x=q_of_x, x_of_q=x_of_q,
                                 meaning=("contact coordinate along the beam", "beam angle")),
        outputs={"r": r},
        quantities={"theta": Quantity("rad", "beam angle"), "x_b": Quantity("m", "ball centre x"),
                    "y_b": Quantity("m", "ball centre y"), "phi_b": Quantity("rad", "ball rotation angle"),
                    "r": Quantity("m"), "tau": Quantity("N m", "motor torque on the beam")},
        operating_point=OperatingPoint(state={r: 0, theta: 0, r_dot: 0, theta_dot: 0}, inputs={tau: 0}),
        controller=bryson(
            "lq_servo", states=ALLOWED, inputs=(TAU_MAX,), sample_times=(0.001, 0.02), reference=reference,
            options={"feedforward": 1.0},
            source=("Bryson's rule, Q = diag(1/a_i²) on [r, θ, ṙ, θ̇, w_r], R = 1/τ_max², with r_max = 0.05 m (the "
                    "scenario's initial error), θ_max = 0.2 rad, ṙ_max = 0.3 m/s, θ̇_max = 2 rad/s, w_max = 0.01 m s "
                    "and τ_max = 0.5 N m (the torque that holds the ball 0.45 m from the pivot). With eq. 46's "
                    "feedforward the loop tracks 0.1 Hz with gain 1.009 and 1.2° phase lead (1.1 mm error, 0.054 N m "
                    "once settled); the 5 cm initial error takes 1.4 N m in the first second. Pole "
                    "magnitudes 4.8–6.2 rad/s, well below the 50 Hz of the slower discrete design"),
        ),
        scenarios=(Scenario(name="track", initial={r: 0.05}, duration=20.0,
                            description="track 0.05 m · sin(2π · 0.1 Hz · t) from r = 0.05 m at rest"),),
        notes=(
            "λ is the force of the beam on the ball in the world frame; the frame 'contact' gives it as "
            "[tangential, normal] along e_t, e_n. Rolling without slipping needs |tangential| ≤ μ · normal.",
            "The ball is a sphere rolling on a flat top surface, so its rolling radius is r_b; a grooved track or "
            "two rails would shrink it (and change the ball's effective inertia), which is not modelled.",
            "θ = 0, r = 0 at rest with τ = 0 is an equilibrium because the beam is balanced about its pivot.",
        ),
    )
