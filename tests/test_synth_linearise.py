"""SymPy → CasADi: the CasADi Jacobian = derive's symbolic Jacobian = central differences of the nonlinear ODE."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from underact.synth.casadi_bridge import Translator
from underact.synth.errors import ModelFileError
from underact.synth.linearise import LinearModel, linearise, nonlinear_rhs
from underact.synth.load import PlantModel, load

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "generated" / "ball_beam" / "model.json"


@functools.cache
def plant() -> PlantModel:
    return load(MODEL, "ball_beam")


@functools.cache
def linear() -> LinearModel:
    return linearise(plant())


@functools.cache
def numpy_rhs() -> Callable[..., Any]:
    """The nonlinear ODE as derive wrote it, evaluated by NumPy (independent of CasADi and of the conditioning)."""
    p = plant()
    xdd = p.xc_ddot.xreplace({s: float(v) for s, v in p.values.items()})
    return sp.lambdify([sp.Matrix(p.state), sp.Matrix(p.inputs)], xdd, "numpy")


def _f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    xdd = np.asarray(numpy_rhs()(x.reshape(-1, 1), u.reshape(-1, 1)), dtype=float).ravel()
    return np.concatenate([x[4:], xdd])


def _central(x: np.ndarray, u: np.ndarray, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    A = np.column_stack([(_f(x + h * e, u) - _f(x - h * e, u)) / (2 * h) for e in np.eye(x.size)])
    B = np.column_stack([(_f(x, u + h * e) - _f(x, u - h * e)) / (2 * h) for e in np.eye(u.size)])
    return A, B


def test_casadi_matches_symbolic_linearisation() -> None:
    lin = linear()
    assert lin.A_diff < 1e-12
    assert lin.B_diff < 1e-12


def test_raw_translation_is_measured_and_worse() -> None:
    # xc_ddot exactly as written loses digits to cancellation; the conditioned form must not be worse.
    lin = linear()
    assert lin.A_diff <= lin.A_raw_diff
    assert lin.A_raw_diff < 1e-9


def test_casadi_matches_central_differences_at_the_operating_point() -> None:
    p, lin = plant(), linear()
    A_fd, B_fd = _central(p.x_eq, p.u_eq)
    np.testing.assert_allclose(lin.A, A_fd, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(lin.B, B_fd, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(lin.A_symbolic, A_fd, rtol=1e-7, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_casadi_jacobian_matches_central_differences_away_from_the_operating_point(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = plant()
    x = 0.1 * rng.normal(size=8)
    u = p.u_eq + rng.normal(size=3)
    xdot, A, B = (np.array(v.full()) for v in nonlinear_rhs(p)(x, u))
    np.testing.assert_allclose(xdot.ravel(), _f(x, u), rtol=1e-10, atol=1e-10)
    A_fd, B_fd = _central(x, u)
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-5)


def test_operating_point_is_gravity_compensation() -> None:
    p = plant()
    g, m_F, m_O = p.parameters["g"], p.parameters["m_F"], p.parameters["m_O"]
    np.testing.assert_array_equal(p.x_eq, np.zeros(8))
    np.testing.assert_allclose(p.u_eq, [0.0, (m_F + m_O) * g, 0.0], rtol=1e-15)
    assert np.max(np.abs(linear().residual)) < 1e-12


def test_exact_stiffness_not_the_papers() -> None:
    # A = [[0, I], [−M⁻¹K, 0]], so K = −M·A₂₁. α_F row: [0, 0, 0, m_O g]; φ_F row: [0, 0, m_O g, −m_O g r_O]
    # (the paper prints −m_F g and m_F g r_O in the last column).
    p, lin = plant(), linear()
    K = -_mass_matrix(p) @ lin.A[4:, :4]
    g, m_O, r_O = p.parameters["g"], p.parameters["m_O"], p.parameters["r_O"]
    K_exact = np.zeros((4, 4))
    K_exact[2, 3] = m_O * g
    K_exact[3, 2], K_exact[3, 3] = m_O * g, -m_O * g * r_O
    np.testing.assert_allclose(K, K_exact, rtol=1e-12, atol=1e-12)


def _mass_matrix(p: PlantModel) -> np.ndarray:
    P = p.parameters
    mF, mO, rO, JF, JO = P["m_F"], P["m_O"], P["r_O"], P["J_F"], P["J_O"]
    m22 = (JO + mF * rO**2) / rO**2
    m23 = -(JO + mF * rO**2) / rO
    return np.array([[mF + mO, 0, -mF, mF * rO], [0, mF + mO, 0, 0], [-mF, 0, m22, m23],
                     [mF * rO, 0, m23, JF + JO + mF * rO**2]])


def test_translator_numbers_and_functions() -> None:
    a, b = sp.symbols("a b", real=True)
    x = ca.SX.sym("x", 2)
    tr = Translator({a: x[0], b: x[1]})
    e = sp.Rational(1, 3) * sp.sin(a) ** 2 + sp.cos(b) / a + sp.sqrt(b) + sp.pi * a ** -2 + sp.exp(a * b)
    f = ca.Function("f", [x], [tr(e)])
    va, vb = 0.7, 1.3
    ref = float(e.subs({a: va, b: vb}).evalf(30))
    assert float(f([va, vb])) == pytest.approx(ref, rel=1e-15)


def test_translator_refuses_unknown_functions_and_unbound_symbols() -> None:
    a, b = sp.symbols("a b", real=True)
    tr = Translator({a: ca.SX.sym("a")})
    with pytest.raises(ModelFileError, match="gamma"):
        tr(sp.gamma(a))
    with pytest.raises(ModelFileError, match="'b'"):
        tr(a + b)


def test_missing_model_file_names_make_derive(tmp_path: Path) -> None:
    with pytest.raises(ModelFileError, match="underact derive"):
        load(tmp_path / "nope" / "model.json", "nope")
