"""Bad declarations are refused with a named exception whose message says what is wrong and how to fix it."""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from tests.anchors import cart_pole, pendulum, rolling_disk
from underact.derive import errors
from underact.derive.engine import derive
from underact.derive.model import ControlVariables, OperatingPoint


def test_control_map_outside_the_constraint_null_space_names_the_entries() -> None:
    with pytest.raises(errors.ConstraintNullSpaceError) as e:
        derive(rolling_disk(sign=-1))
    assert e.value.entries == [(0, 0, "-2*r")]
    assert "(A·S)[0,0] = -2*r" in str(e.value) and "correct q(x_c)" in str(e.value)


def test_singular_mass_matrix() -> None:
    m = cart_pole()
    x_d = m.qd[0]
    massless_cart = dataclasses.replace(m, kinetic=m.kinetic.subs(x_d, 0))  # T no longer contains ẋ
    with pytest.raises(errors.SingularMassMatrixError, match="singular.*null direction.*give it a mass"):
        derive(massless_cart)


def test_unbound_symbol_is_named() -> None:
    m = pendulum()
    k = sp.Symbol("k_spring", positive=True)
    with pytest.raises(errors.UnboundSymbolError, match="k_spring.*declare each as a Parameter") as e:
        derive(dataclasses.replace(m, potential=m.potential + k * m.q[0] ** 2 / 2))
    assert e.value.names == ["k_spring"]


def test_input_matrix_of_the_wrong_shape() -> None:
    m = cart_pole()
    with pytest.raises(errors.DimensionError, match=r"B has shape \(1, 1\), expected \(2, 1\)") as e:
        derive(dataclasses.replace(m, B=sp.Matrix([[1]])))
    assert e.value.expected == (2, 1) and e.value.actual == (1, 1)


def test_wrong_number_of_control_variables() -> None:
    m = rolling_disk()
    x, phi = m.q
    cv = ControlVariables(x=(x, phi), q_of_x=sp.Matrix([x, phi]))
    with pytest.raises(errors.DimensionError, match="leave 1 degrees of freedom"):
        derive(dataclasses.replace(m, control=cv))


def test_operating_point_that_is_not_an_equilibrium() -> None:
    with pytest.raises(errors.NotAnEquilibriumError, match="theta_ddot.*gravity compensation"):
        derive(pendulum(theta0=sp.pi / 4))


def test_equilibrium_held_by_an_input_is_accepted() -> None:
    m = pendulum(theta0=sp.pi / 4)
    tau = m.inputs[0]
    mm, g, l = (m.symbol(n) for n in ("m", "g", "l"))
    op = OperatingPoint(state=dict(m.operating_point.state), inputs={tau: mm * g * l * sp.sin(sp.pi / 4)})
    assert derive(dataclasses.replace(m, operating_point=op)).linearisation is not None


def test_operating_point_missing_a_value() -> None:
    m = pendulum()
    op = OperatingPoint(state={m.q[0]: 0}, inputs={m.inputs[0]: 0})
    with pytest.raises(errors.ModelError, match="no value for theta_dot"):
        derive(dataclasses.replace(m, operating_point=op))


def test_constrained_model_without_control_variables() -> None:
    with pytest.raises(errors.ModelError, match="needs control variables"):
        derive(dataclasses.replace(rolling_disk(), control=None))


def test_kinetic_energy_not_quadratic_in_velocities() -> None:
    m = pendulum()
    with pytest.raises(errors.ModelError, match="not a quadratic form"):
        derive(dataclasses.replace(m, kinetic=m.kinetic + m.qd[0]))
