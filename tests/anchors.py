"""Small models with textbook answers, declared exactly as a user would declare a model file."""

from __future__ import annotations

import sympy as sp

from underact.derive.model import ControlVariables, MechanicalModel, OperatingPoint, coordinates, parameter


def pendulum(theta0: float | sp.Expr = 0) -> MechanicalModel:
    """A point mass m on a massless rod of length l, θ from the downward vertical, torque u at the pivot."""
    m, l, g = (parameter(n, v, un, n) for n, v, un in (("m", 1.5, "kg"), ("l", 0.7, "m"), ("g", 9.81, "m/s^2")))
    (theta,), (theta_d,) = coordinates("theta")
    tau = sp.Symbol("tau", real=True)
    return MechanicalModel(
        name="pendulum", title="pendulum", source="textbook", parameters=(m, l, g), q=(theta,), qd=(theta_d,),
        kinetic=m.symbol * l.symbol**2 * theta_d**2 / 2, potential=-m.symbol * g.symbol * l.symbol * sp.cos(theta),
        inputs=(tau,), B=sp.Matrix([[1]]), outputs={"theta": theta},
        operating_point=OperatingPoint(state={theta: theta0, theta_d: 0}, inputs={tau: 0}),
    )


def cart_pole() -> MechanicalModel:
    """Cart of mass M_c on a rail, point-mass pole m at length l, θ from the upward vertical, force u on the cart."""
    Mc, m, l, g = (parameter(n, v, un, n) for n, v, un in
                   (("M_cart", 2.0, "kg"), ("m", 0.3, "kg"), ("l", 0.8, "m"), ("g", 9.81, "m/s^2")))
    (x, theta), (x_d, theta_d) = coordinates("x theta")
    u = sp.Symbol("u", real=True)
    M_, m_, l_, g_ = Mc.symbol, m.symbol, l.symbol, g.symbol
    T = (M_ + m_) * x_d**2 / 2 + m_ * l_ * x_d * theta_d * sp.cos(theta) + m_ * l_**2 * theta_d**2 / 2
    return MechanicalModel(
        name="cart_pole", title="cart-pole", source="textbook", parameters=(Mc, m, l, g), q=(x, theta),
        qd=(x_d, theta_d), kinetic=T, potential=m_ * g_ * l_ * sp.cos(theta), inputs=(u,), B=sp.Matrix([[1], [0]]),
        outputs={"x": x},
        operating_point=OperatingPoint(state={x: 0, theta: 0, x_d: 0, theta_d: 0}, inputs={u: 0}),
    )


def rolling_disk(sign: int = 1) -> MechanicalModel:
    """A disk of radius r rolling on a line: q = [x, φ], ẋ = r φ̇; control variable φ with x = sign·r φ."""
    m, r = parameter("m", 1.0, "kg", "mass"), parameter("r", 0.2, "m", "radius")
    J = parameter("J", m.symbol * r.symbol**2 / 2, "kg m^2", "inertia")
    (x, phi), (x_d, phi_d) = coordinates("x phi")
    tau = sp.Symbol("tau", real=True)
    return MechanicalModel(
        name="rolling_disk", title="rolling disk", source="textbook", parameters=(m, r, J), q=(x, phi),
        qd=(x_d, phi_d), kinetic=(m.symbol * x_d**2 + J.symbol * phi_d**2) / 2, potential=sp.Integer(0),
        inputs=(tau,), B=sp.Matrix([[0], [1]]), constraints_A=sp.Matrix([[1, -r.symbol]]),
        control=ControlVariables(x=(phi,), q_of_x=sp.Matrix([sign * r.symbol * phi, phi])),
    )
