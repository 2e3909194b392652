"""Acrobot: two uniform links in a vertical plane, a passive shoulder and a torque τ at the elbow only.

Coordinates q = [θ1, θ2]: θ1 the absolute angle of link 1 from the UPWARD vertical, θ2 the elbow angle of link 2
relative to link 1, both positive counterclockwise (world frame x right, y up, the shoulder at the origin; a link
at absolute angle φ points along (−sin φ, cos φ)). θ1 = θ2 = 0 is the balanced upright configuration, the operating
point (at rest, τ = 0). τ acts between the links: it is the generalised force on θ2 and none on θ1.

Values: the acrobot of Spong, "The swing up control problem for the Acrobot", IEEE Control Systems Magazine 15(1),
1995 (m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, centres of mass at mid-link, g = 9.8 m/s²). Spong prints the inertias
about the centres as I1 = 0.083, I2 = 0.33 kg m²; here they are the uniform-rod values m l²/12 they round.
"""

from __future__ import annotations

import sympy as sp

from underact import MechanicalModel, OperatingPoint, Quantity, Scenario, bryson, coordinates, parameter

SOURCE = "M. W. Spong, 'The swing up control problem for the Acrobot', IEEE Control Systems Magazine 15(1), 1995"

#: Bryson's rule: Q_ii = 1/(allowed deviation)², R = 1/(allowed torque)².
ALLOWED = {"theta1": 0.5, "theta2": 1.0, "theta1_dot": 2.0, "theta2_dot": 4.0}
TAU_MAX = 10.0


def model() -> MechanicalModel:
    """Spong's acrobot linearised about the upright, with an LQR of Bryson's weights."""
    m1 = parameter("m1", 1.0, "kg", "mass of link 1", "Spong 1995")
    m2 = parameter("m2", 1.0, "kg", "mass of link 2", "Spong 1995")
    l1 = parameter("l1", 1.0, "m", "length of link 1 (shoulder to elbow)", "Spong 1995")
    l2 = parameter("l2", 2.0, "m", "length of link 2", "Spong 1995")
    lc1 = parameter("lc1", l1.symbol / 2, "m", "shoulder to the centre of mass of link 1", "Spong 1995 (0.5 m)")
    lc2 = parameter("lc2", l2.symbol / 2, "m", "elbow to the centre of mass of link 2", "Spong 1995 (1 m)")
    I1 = parameter("I1", m1.symbol * l1.symbol**2 / 12, "kg m^2", "inertia of link 1 about its centre, m1 l1²/12",
                   "uniform rod; Spong 1995 prints 0.083")
    I2 = parameter("I2", m2.symbol * l2.symbol**2 / 12, "kg m^2", "inertia of link 2 about its centre, m2 l2²/12",
                   "uniform rod; Spong 1995 prints 0.33")
    g = parameter("g", 9.8, "m/s^2", "gravitational acceleration", "Spong 1995")
    params = (m1, m2, l1, l2, lc1, lc2, I1, I2, g)
    M1, M2, L1, C1, C2, J1, J2, gg = (p.symbol for p in (m1, m2, l1, lc1, lc2, I1, I2, g))

    q, qd = coordinates("theta1 theta2")
    theta1, theta2 = q
    w1, w2 = qd

    def e(phi: sp.Expr) -> sp.Matrix:
        return sp.Matrix([-sp.sin(phi), sp.cos(phi)])

    p1 = C1 * e(theta1)  # centre of mass of link 1
    p2 = L1 * e(theta1) + C2 * e(theta1 + theta2)  # centre of mass of link 2
    v1, v2 = (p.jacobian(sp.Matrix(q)) * sp.Matrix(qd) for p in (p1, p2))
    T = sp.trigsimp(sp.expand((M1 * v1.dot(v1) + M2 * v2.dot(v2) + J1 * w1**2 + J2 * (w1 + w2) ** 2) / 2))
    V = gg * (M1 * p1[1] + M2 * p2[1])

    tau = sp.Symbol("tau", real=True)
    return MechanicalModel(
        name="acrobot", title="Acrobot balanced upright",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(tau,),
        B=sp.Matrix([[0], [1]]),  # the elbow torque does work τ·δθ2 only
        outputs={"theta1": theta1, "theta2": theta2},  # shoulder and elbow encoders
        quantities={"theta1": Quantity("rad", "shoulder angle of link 1 from the upward vertical"),
                    "theta2": Quantity("rad", "elbow angle of link 2 relative to link 1"),
                    "tau": Quantity("N m", "elbow torque")},
        operating_point=OperatingPoint(state={theta1: 0, theta2: 0, w1: 0, w2: 0}, inputs={tau: 0}),
        controller=bryson(
            "lqr", states=tuple(ALLOWED.values()), inputs=(TAU_MAX,), sample_times=(0.01,),
            source=("Bryson's rule, Q = diag(1/θ1_max², 1/θ2_max², 1/θ̇1_max², 1/θ̇2_max²), R = 1/τ_max², with "
                    f"θ1_max = {ALLOWED['theta1']} rad, θ2_max = {ALLOWED['theta2']} rad, θ̇1_max = "
                    f"{ALLOWED['theta1_dot']} rad/s, θ̇2_max = {ALLOWED['theta2_dot']} rad/s: the excursions the "
                    "0.05 rad perturbation produces anyway (the upright acrobot is non-minimum phase: the shoulder "
                    "first falls further, to 0.36 rad, while the elbow swings 0.84 rad), and τ_max = "
                    f"{TAU_MAX} N m ≈ m2 g lc2 = 9.8 N m. The torque is the one bound the response exceeds (25 N m "
                    "at the start): even the minimum-energy stabiliser (R → ∞) needs 11.5 N m there. 100 Hz, 28 "
                    "times the fastest closed-loop pole (22.5 rad/s)"),
        ),
        scenarios=(Scenario(name="perturbed_balance", initial={theta1: 0.05}, duration=10.0,
                            description="balance again after the shoulder is tipped by 0.05 rad at rest"),),
        notes=(
            "θ1 is measured from the upward vertical, θ2 relative to link 1, both counterclockwise; the upright "
            "θ1 = θ2 = 0 with τ = 0 is the operating point.",
            "No joint friction: Spong's model has none.",
        ),
    )
