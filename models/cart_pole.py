"""Cart–pole: a pendulum rod pivoted on a cart that a horizontal force drives along a straight track.

Coordinates q = [x, θ]: x the cart position along the track (positive to the right), θ the rod's angle from the
UPWARD vertical, positive when the rod leans to +x (its tip moves right). θ = 0 is the upright equilibrium, the
operating point: upright, at rest, zero force. World frame: x right, y up, the pivot at height 0.

The rod is a rigid body with its centre of mass l_p from the pivot and inertia I_p about that centre (the Quanser
medium pendulum with its T-fitting: close to a uniform rod of full length 0.3365 m, whose m L²/12 = 1.20e-3 kg m²).
Values: Quanser IP02 linear cart with the medium single pendulum (IP01/IP02 SIP user manual, Table 6; cart mass
from the IP02 model parameters). The input F is the net horizontal force on the cart, so the motor, gearbox and its
back-EMF damping are not modelled; light viscous friction acts on the cart and at the pivot.
"""

from __future__ import annotations

import sympy as sp

from underact import MechanicalModel, OperatingPoint, Quantity, Scenario, bryson, coordinates, parameter

SOURCE = ("Quanser IP02 linear servo cart with the medium single inverted pendulum: IP01 and IP02 Single Inverted "
          "Pendulum (SIP) User Manual, doc. 511 rev. 03, Table 6; IP02 cart mass 0.57 kg")

#: Bryson's rule: Q_ii = 1/(allowed deviation)², R = 1/(allowed force)².
ALLOWED = {"x": 0.2, "theta": 0.2, "x_dot": 0.5, "theta_dot": 1.0}
F_MAX = 5.0


def model() -> MechanicalModel:
    """The cart–pole linearised about the upright position, with an LQR of Bryson's weights."""
    M_c = parameter("M_c", 0.57, "kg", "cart mass", "Quanser IP02 cart without the extra weight")
    m_p = parameter("m_p", 0.127, "kg", "pendulum mass (rod with T-fitting)", "SIP manual Table 6, M_pm")
    l_p = parameter("l_p", 0.1778, "m", "pivot to the pendulum's centre of mass", "SIP manual Table 6, l_pm")
    I_p = parameter("I_p", 1.20e-3, "kg m^2", "pendulum inertia about its centre of mass",
                    "SIP manual Table 6, I_pm (a uniform rod of 0.127 kg, 0.3365 m: m L²/12 = 1.198e-3)")
    b_x = parameter("b_x", 0.1, "N s/m", "viscous friction of the cart on its track",
                    "chosen, light: the linear bearings alone (the IP02's equivalent damping 4.3, seen at the motor "
                    "pinion, lumps the motor and gearbox, which a force input leaves out); (M_c + m_p)/b_x = 7 s")
    b_p = parameter("b_p", 0.0024, "N m s/rad", "viscous damping at the pivot", "SIP manual Table 6, B_p")
    g = parameter("g", 9.81, "m/s^2", "gravitational acceleration", "SIP manual Table 6")
    params = (M_c, m_p, l_p, I_p, b_x, b_p, g)
    Mc, mp, lp, Ip, gg = M_c.symbol, m_p.symbol, l_p.symbol, I_p.symbol, g.symbol

    q, qd = coordinates("x theta")
    x, theta = q
    x_dot, theta_dot = qd
    p_rod = sp.Matrix([x + lp * sp.sin(theta), lp * sp.cos(theta)])  # the rod's centre of mass
    v_rod = p_rod.jacobian(sp.Matrix(q)) * sp.Matrix(qd)
    T = Mc * x_dot**2 / 2 + sp.trigsimp(sp.expand(mp * v_rod.dot(v_rod) / 2)) + Ip * theta_dot**2 / 2
    V = mp * gg * p_rod[1]

    F = sp.Symbol("F", real=True)
    state0 = {x: 0, theta: 0, x_dot: 0, theta_dot: 0}
    return MechanicalModel(
        name="cart_pole", title="Cart–pole balanced upright",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(F,),
        B=sp.Matrix([[1], [0]]),  # F pushes the cart along +x
        dissipation=sp.Matrix([-b_x.symbol * x_dot, -b_p.symbol * theta_dot]),
        outputs={"x": x, "theta": theta},  # the cart and pendulum encoders
        quantities={"x": Quantity("m", "cart position along the track"),
                    "theta": Quantity("rad", "pendulum angle from the upward vertical"),
                    "F": Quantity("N", "force on the cart along +x")},
        operating_point=OperatingPoint(state=state0, inputs={F: 0}),
        controller=bryson(
            "lqr", states=tuple(ALLOWED.values()), inputs=(F_MAX,), sample_times=(0.01,),
            source=("Bryson's rule, Q = diag(1/x_max², 1/θ_max², 1/ẋ_max², 1/θ̇_max²), R = 1/F_max², with "
                    f"x_max = {ALLOWED['x']} m (well inside a ~1 m lab track), θ_max = {ALLOWED['theta']} rad, "
                    f"ẋ_max = {ALLOWED['x_dot']} m/s, θ̇_max = {ALLOWED['theta_dot']} rad/s, F_max = {F_MAX} N "
                    "(0.7 g on the cart; the 0.1 rad scenario starts at 7.8 N, briefly over it). Closed-loop poles "
                    "−2.8 ± 1.1j, −4.8, −40.6 rad/s; 100 Hz sampling"),
        ),
        scenarios=(Scenario(name="upright_recovery", initial={theta: 0.1}, duration=8.0,
                            description="recover the upright from θ = 0.1 rad (5.7°) at rest"),),
        notes=(
            "θ is measured from the upward vertical, positive when the rod leans toward +x; θ = 0 is the upright "
            "equilibrium, which F = 0 holds (the linearisation is about it).",
            "F is the net horizontal force on the cart; the motor is not modelled.",
        ),
    )
