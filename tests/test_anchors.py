"""Closed-form anchors: textbook models give their textbook mass matrix and linearisation."""

from __future__ import annotations

import sympy as sp

from derive.engine import derive
from tests.anchors import cart_pole, pendulum, rolling_disk


def _zero(m: sp.Matrix) -> bool:
    return all(sp.simplify(e) == 0 for e in m)


def test_pendulum_mass_matrix_and_linearisation() -> None:
    model = pendulum()
    d = derive(model)
    m, l, g = (model.symbol(n) for n in ("m", "l", "g"))
    (theta,) = model.q
    assert _zero(d.M - sp.Matrix([[m * l**2]]))
    assert _zero(d.F_g - sp.Matrix([[m * g * l * sp.sin(theta)]]))
    lin = d.linearisation
    assert lin is not None
    assert _zero(lin.A - sp.Matrix([[0, 1], [-g / l, 0]]))
    assert _zero(lin.B - sp.Matrix([[0], [1 / (m * l**2)]]))
    assert _zero(lin.C - sp.Matrix([[1, 0]]))


def test_pendulum_inverted_is_also_an_equilibrium_with_the_opposite_stiffness() -> None:
    d = derive(pendulum(theta0=sp.pi))
    model = d.model
    g, l = model.symbol("g"), model.symbol("l")
    assert d.linearisation is not None
    assert abs(float((d.linearisation.A[1, 0] - g / l).subs(model.parameter_values()))) < 1e-12


def test_cart_pole_mass_matrix_and_linearisation() -> None:
    model = cart_pole()
    d = derive(model)
    Mc, m, l, g = (model.symbol(n) for n in ("M_cart", "m", "l", "g"))
    _, theta = model.q
    assert _zero(d.M - sp.Matrix([[Mc + m, m * l * sp.cos(theta)], [m * l * sp.cos(theta), m * l**2]]))
    lin = d.linearisation
    assert lin is not None
    A_textbook = sp.Matrix([[0, 0, 1, 0], [0, 0, 0, 1], [0, -m * g / Mc, 0, 0], [0, (Mc + m) * g / (Mc * l), 0, 0]])
    B_textbook = sp.Matrix([0, 0, 1 / Mc, -1 / (Mc * l)])
    assert _zero(lin.A - A_textbook)
    assert _zero(lin.B - B_textbook)


def test_rolling_disk_reduced_inertia() -> None:
    model = rolling_disk()
    d = derive(model)
    m, r, J = (model.symbol(n) for n in ("m", "r", "J"))
    assert _zero(d.AS)
    assert _zero(d.M_c - sp.Matrix([[m * r**2 + J]]))
    # the multiplier is the rolling friction force: with torque tau, λ = m r tau / (m r² + J) (sign of A's row)
    tau = model.inputs[0]
    assert _zero(d.lam - sp.Matrix([[-m * r * tau / (m * r**2 + J)]]))
