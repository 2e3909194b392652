"""Two-wheeled inverted pendulum on the horizontal plane (a small "Segway"-like balancing robot).

A body (the pendulum) pitches on an axle carrying two wheels of radius r, a track 2d apart, that roll without
slipping on the plane. Coordinates q = [x, y, ψ, θ, φ_L, φ_R]: the axle midpoint on the plane, the heading, the
body's pitch from upright (positive leaning forward) and each wheel's angle about the axle, measured in the heading
frame (not relative to the body), positive rolling forward. Three velocity constraints, none integrable: no lateral
slip, and rolling of each wheel. Each motor applies τ between the body and its wheel. The speeds ν = [v, ψ̇, θ̇]
(forward speed of the axle midpoint, yaw rate, pitch rate) with q̇ = S(q)ν; the model of Kim, Kim & Kwak (2005).
"""

from __future__ import annotations

import sympy as sp

from underact import Controller, MechanicalModel, NullSpace, OperatingPoint, Quantity, coordinates, parameter

SOURCE = ("Y. Kim, S. H. Kim, Y. K. Kwak, 'Dynamic Analysis of a Nonholonomic Two-Wheeled Inverted Pendulum "
          "Robot', J. Intelligent and Robotic Systems 44:25–46 (2005): the 3-DOF model (forward, yaw, pitch) with "
          "rolling constraints; the parameters here are a small hobby robot's, not the paper's")


def model() -> MechanicalModel:
    """The wheeled inverted pendulum, upright at rest, with a small robot's parameters."""
    m_b = parameter("m_b", 2.0, "kg", "body mass (pendulum: frame, battery, electronics, motors' stators)",
                    "chosen: a small balancing robot of 1–3 kg")
    h_b = parameter("h_b", 0.2, "m", "body height (a uniform box standing on the axle)", "chosen")
    w_b = parameter("w_b", 0.14, "m", "body width, along the axle", "chosen: fits between the wheels (2d = 0.16 m)")
    t_b = parameter("t_b", 0.06, "m", "body depth, along the heading", "chosen")
    l_ = parameter("l", h_b.symbol / 2, "m", "height of the body's centre of mass above the axle",
                   "the centre of a uniform box standing on the axle, h_b/2")
    I_xx = parameter("I_xx", m_b.symbol * (h_b.symbol**2 + w_b.symbol**2) / 12, "kg m^2",
                     "body roll inertia about its centre of mass (axis along the heading)", "uniform box")
    I_yy = parameter("I_yy", m_b.symbol * (h_b.symbol**2 + t_b.symbol**2) / 12, "kg m^2",
                     "body pitch inertia about its centre of mass (axis along the axle)", "uniform box")
    I_zz = parameter("I_zz", m_b.symbol * (w_b.symbol**2 + t_b.symbol**2) / 12, "kg m^2",
                     "body yaw inertia about its centre of mass (axis along the body)", "uniform box")
    r_ = parameter("r", 0.05, "m", "wheel radius", "chosen: 100 mm diameter wheels of a hobby robot")
    d_ = parameter("d", 0.08, "m", "half the track width (axle midpoint to each wheel's contact)",
                   "chosen: a 0.16 m track")
    m_w = parameter("m_w", 0.1, "kg", "mass of one wheel (hub, tyre, gearbox output)", "chosen")
    J_a = parameter("J_a", m_w.symbol * r_.symbol**2 / 2, "kg m^2", "wheel inertia about the axle, m_w r²/2",
                    "uniform disc")
    J_d = parameter("J_d", m_w.symbol * r_.symbol**2 / 4, "kg m^2", "wheel inertia about a diameter, m_w r²/4",
                    "uniform thin disc (turns with the heading about the vertical)")
    g_ = parameter("g", 9.81, "m/s^2", "gravitational acceleration", "standard value")
    params = (m_b, h_b, w_b, t_b, l_, I_xx, I_yy, I_zz, r_, d_, m_w, J_a, J_d, g_)
    mb, l, Ix, Iy, Iz, r, d, mw, Ja, Jd, g = (p.symbol for p in (m_b, l_, I_xx, I_yy, I_zz, r_, d_, m_w, J_a, J_d,
                                                                   g_))

    q, qd = coordinates("x y psi theta phi_L phi_R")
    x, y, psi, theta, phi_L, phi_R = q
    _, _, psi_dot, theta_dot, phi_L_dot, phi_R_dot = qd
    qv, qdv = sp.Matrix(q), sp.Matrix(qd)
    c, s = sp.cos(psi), sp.sin(psi)
    forward, left = sp.Matrix([c, s, 0]), sp.Matrix([-s, c, 0])

    # Positions in the world frame (z up); velocities by differentiation along q̇.
    axle = sp.Matrix([x, y, r])
    body = axle + l * (sp.sin(theta) * forward + sp.Matrix([0, 0, sp.cos(theta)]))
    wheels = (axle + d * left, axle - d * left)

    def kinetic_translation(mass: sp.Expr, p: sp.Matrix) -> sp.Expr:
        v = p.jacobian(qv) * qdv
        return mass * v.dot(v) / 2

    # The body's angular velocity ψ̇ e_z + θ̇ e_axle in its own principal axes (roll, pitch, yaw).
    w_body = (-psi_dot * sp.sin(theta), theta_dot, psi_dot * sp.cos(theta))
    T_body = kinetic_translation(mb, body) + (Ix * w_body[0]**2 + Iy * w_body[1]**2 + Iz * w_body[2]**2) / 2
    T_wheels = sum((kinetic_translation(mw, p) + (Ja * wd**2 + Jd * psi_dot**2) / 2
                    for p, wd in zip(wheels, (phi_L_dot, phi_R_dot), strict=True)), sp.Integer(0))
    T = sp.expand(T_body + T_wheels)
    V = mb * g * body[2] + 2 * mw * g * r

    # No lateral slip of the axle; each contact point at rest: ẋcosψ + ẏsinψ ∓ dψ̇ − rφ̇ = 0.
    A = sp.Matrix([[-s, c, 0, 0, 0, 0],
                   [c, s, -d, 0, -r, 0],
                   [c, s, d, 0, 0, -r]])
    v = sp.Symbol("v", real=True)
    S = sp.Matrix([[c, 0, 0], [s, 0, 0], [0, 1, 0], [0, 0, 1], [1 / r, -d / r, 0], [1 / r, d / r, 0]])

    tau_L, tau_R = sp.symbols("tau_L tau_R", real=True)
    B = sp.Matrix([[0, 0], [0, 0], [0, 0], [-1, -1], [1, 0], [0, 1]])  # τ on each wheel, −τ on the body

    state0 = {s_: 0 for s_ in (*q, v, psi_dot, theta_dot)}
    cyclic = "cyclic: no force depends on it (the plane is uniform and level)"
    return MechanicalModel(
        name="wheeled_pendulum", title="Two-wheeled inverted pendulum",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(tau_L, tau_R),
        B=B,
        constraints_A=A,
        null_space=NullSpace(
            speeds=(v, psi_dot, theta_dot), S=S,
            meaning=("forward speed of the axle midpoint along the heading", "yaw rate ψ̇", "pitch rate θ̇"),
        ),
        outputs={"theta": theta, "v": v, "psi_dot": psi_dot},
        quantities={"x": Quantity("m", "axle midpoint x on the plane"),
                    "y": Quantity("m", "axle midpoint y on the plane"),
                    "psi": Quantity("rad", "heading"), "theta": Quantity("rad", "body pitch from the upward vertical"),
                    "phi_L": Quantity("rad", "left wheel angle"), "phi_R": Quantity("rad", "right wheel angle"),
                    "v": Quantity("m/s"), "tau_L": Quantity("N m", "torque of the left wheel motor"),
                    "tau_R": Quantity("N m", "torque of the right wheel motor")},
        operating_point=OperatingPoint(state=state0, inputs={tau_L: 0, tau_R: 0}),
        controller=Controller(
            kind="lqr",
            Q=(400.0, 4.0, 1.0, 4.0),
            R=(10.0, 10.0),
            sample_times=(0.01,),
            excluded={x: f"position on the plane: {cyclic}", y: f"position on the plane: {cyclic}",
                      psi: f"heading: {cyclic}", phi_L: f"wheel angle: {cyclic}; the rolling speed is v ∓ dψ̇",
                      phi_R: f"wheel angle: {cyclic}; the rolling speed is v ± dψ̇"},
            source="Bryson's rule on the design state [θ, v, ψ̇, θ̇] (the reduced state [q; ν] without the cyclic "
                   "coordinates): 1/0.05² for 0.05 rad of pitch, 1/0.5² for 0.5 m/s, 1/1² for 1 rad/s of yaw "
                   "rate, 1/0.5² for 0.5 rad/s of pitch rate; R = 1/0.32² ≈ 10 for 0.32 N m per motor (a small "
                   "geared DC motor)",
        ),
        notes=(
            "Nonholonomic: A(q)q̇ = 0 (no lateral slip, rolling of each wheel) is not integrable, so no control "
            "variables exist; the speeds ν = [v, ψ̇, θ̇] with q̇ = S(q)ν are declared (S given explicitly, so that ν "
            "is the forward speed, yaw rate and pitch rate a controller uses).",
            "The wheel angles φ_L, φ_R are measured about the axle in the heading frame, so rolling reads "
            "rφ̇ = v ∓ dψ̇ without θ̇, and the motor torque τ acts on φ with its reaction −τ on θ (B).",
            "The body is a uniform box of h_b × w_b × t_b standing on the axle (centre of mass l = h_b/2 above "
            "it); the wheels are uniform discs. No friction or motor dynamics are modelled; the plane is level.",
            "x, y, ψ and the wheel angles are cyclic; the controller is designed on [θ, v, ψ̇, θ̇] only.",
        ),
    )
