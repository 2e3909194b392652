"""Swing pumped through entrainment (seed 000, Kajiwara et al.): a point mass on a rod of time-varying length.

Coordinates q = [θ, l] (Fig. 1): θ the angle from the downward vertical, l the distance from the pivot to the
mass. The rod length is the actuated coordinate, driven by a radial force f on the mass (eq. 4); the pivot has
light viscous damping, which the paper does not model.
"""

from __future__ import annotations

import sympy as sp

from derive.model import MechanicalModel, OperatingPoint, coordinates, parameter, velocity_of

SOURCE = ("seed 000: H. Kajiwara, Y. Hashimoto, T. Matsuda, T. Tsuchiya, 'Control of Swing Using Entrainment' "
          "(J. Robotics Society of Japan)")


def model() -> MechanicalModel:
    """The swing of seed 000 §2 (eqs 1–4), with the values the paper leaves open chosen as their sources say."""
    m = parameter("m", 0.2, "kg", "mass of the weight (a point mass)",
                  "not given; a weight a hobby servo moves (§5.1): holding it takes m g = 1.96 N, a full "
                  "revolution (Fig. 3(b)) about 5 m g = 9.8 N at the bottom, 0.2 N m on a 2 cm servo horn, within "
                  "a standard servo's ~0.3 N m")
    g = parameter("g", 9.81, "m/s^2", "gravitational acceleration", "standard value (the paper gives none)")
    l0 = parameter("l0", 0.1, "m", "mean rod length l_0 (eq. 8)",
                   "not given; √(g/l0) = √(9.81/0.1) = 9.905 rad/s ≈ 9.9 rad/s, the oscillator frequency of "
                   "Table 1, which §4.1 (after eq. 28) sets close to the swing's small-amplitude frequency")
    c_theta = parameter("c_theta", 2.0e-4, "N m s/rad", "viscous damping at the pivot",
                        "not in the paper (eq. 3 is undamped); light damping: ζ = c/(2 m l0² √(g/l0)) = "
                        "2.0e-4/(2·0.2·0.1²·9.905) = 0.0050 at l = l0, an amplitude time constant "
                        "1/(ζ√(g/l0)) ≈ 20 s")
    params = (m, g, l0, c_theta)
    mm, gg = m.symbol, g.symbol

    q, qd = coordinates("theta l")
    theta, l = q
    # The mass in Fig. 1's frame (x right, y up, pivot at the origin); T and V follow from it (eqs 1, 2).
    p = sp.Matrix([l * sp.sin(theta), -l * sp.cos(theta)])
    v = p.jacobian(sp.Matrix(q)) * sp.Matrix(qd)
    T = sp.factor_terms(sp.trigsimp(sp.expand(mm * v.dot(v) / 2)))
    V = mm * gg * p[1]

    f = sp.Symbol("f", real=True)
    theta_dot = velocity_of(theta)
    return MechanicalModel(
        name="swing",
        title="Swing pumped through entrainment",
        source=SOURCE,
        parameters=params,
        q=q,
        qd=qd,
        kinetic=T,
        potential=V,
        inputs=(f,),
        B=sp.Matrix([[0], [1]]),  # f acts along the rod, on l (eq. 4)
        dissipation=sp.Matrix([-c_theta.symbol * theta_dot, 0]),
        outputs={"theta": theta, "theta_dot": theta_dot, "l": l},  # the piezo gyro measures θ̇ (§5.1)
        operating_point=OperatingPoint(
            state={theta: 0, l: l0.symbol, theta_dot: 0, velocity_of(l): 0},
            inputs={f: -mm * gg},  # the rod pulls the mass up with m g at rest
        ),
        notes=(
            "f is the radial force on the mass, positive outward (increasing l); at rest at l = l0 it is −m g. "
            "The paper imposes l(t) (eqs 8, 16, 31); issue 5 will drive l through an actuator model and compute "
            "the f that it takes from eq. 4 (the l row of the equations of motion).",
            "The rod is massless and the weight a point mass, as in the paper; the servo's inertia and the "
            "slight tilt of the weight's track (§5.1) are not modelled.",
            "The paper gives no m, l0 or damping: l0 = 0.1 m makes √(g/l0) = 9.905 rad/s match Table 1's 9.9; "
            "m = 0.2 kg is a servo-driven weight (m cancels from the θ equation and only scales f); "
            "c_theta = 2.0e-4 N m s/rad gives a damping ratio of 0.005 at l0.",
            "No control variables: x_c = q and S = I; outputs θ, θ̇ (the gyro of §5.1) and l.",
        ),
    )
