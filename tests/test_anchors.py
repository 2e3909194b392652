"""Closed-form anchors: textbook models give their textbook mass matrix and linearisation."""

from __future__ import annotations

import sympy as sp

from tests.anchors import cart_pole, pendulum, rolling_disk
from underact.derive.engine import derive, solve_linear
from underact.derive.trig import canonical, is_zero, reduce_poly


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


# The canonical trigonometric reduction behind the engine's simplification and the audit's verdicts.

a, b, x = sp.symbols("a b x", real=True)


def _rotation(t: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[sp.cos(t), -sp.sin(t)], [sp.sin(t), sp.cos(t)]])


def test_canonical_reduction_proves_identities() -> None:
    assert reduce_poly(sp.sin(a + b) ** 2 + sp.cos(a + b) ** 2 - 1) == 0
    assert reduce_poly(sp.cos(2 * x) - (sp.cos(x) ** 4 - sp.sin(x) ** 4)) == 0
    assert canonical(sp.sin(2 * x) / (1 + sp.cos(2 * x)) - sp.sin(x) / sp.cos(x)) == 0  # the numerator reduces to 0
    assert is_zero(_rotation(a) * _rotation(b) - _rotation(a + b))  # R(a)R(b) = R(a + b), entry by entry


def test_canonical_reduction_is_a_unique_representative() -> None:
    # two spellings of one function, one representative: expanded, single arguments, no sine squared
    r = reduce_poly(sp.sin(2 * x) * sp.sin(x))
    assert r == reduce_poly(2 * sp.sin(x) ** 2 * sp.cos(x)) == 2 * sp.cos(x) - 2 * sp.cos(x) ** 3


def test_is_zero_refuses_false_identities() -> None:
    assert not is_zero(sp.sin(x) ** 2 - sp.cos(x) ** 2)
    assert not is_zero(sp.sin(a + b) - sp.sin(a) - sp.sin(b))
    assert not is_zero(_rotation(a) * _rotation(b) - _rotation(a - b))
    assert not is_zero(sp.sqrt(x**2) - x)  # x is real, not positive: |x| − x ≠ 0 for x < 0


def test_is_zero_with_dependent_arguments_falls_back_to_a_proof() -> None:
    # sin x and sin(x/2) are not independent generators: the representative is nonzero, the identity still holds
    e = sp.sin(x) - 2 * sp.sin(x / 2) * sp.cos(x / 2)
    assert reduce_poly(e) != 0
    assert is_zero(e)


def test_solve_linear_symmetric_and_general() -> None:
    """M⁻¹b by the simplified adjugate, for a symmetric (upper-triangle cofactors) and a general trigonometric M."""
    sym = sp.Matrix([[2 + sp.cos(a) ** 2, sp.sin(a) * sp.cos(b), 1],
                     [sp.sin(a) * sp.cos(b), 3, sp.sin(b)],
                     [1, sp.sin(b), 4 + sp.sin(a + b)]])
    gen = sym + sp.Matrix([[0, x, 0], [0, 0, 0], [sp.cos(a), 0, 0]])
    rhs = sp.Matrix([x, sp.sin(a), 1])
    for M in (sym, gen):
        assert is_zero(M * solve_linear(M, rhs) - rhs)
