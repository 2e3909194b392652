"""LQR and discretisation anchors: closed forms, python-control against SciPy, Van Loan against quadrature."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg as sla

from underact.synth import discrete, lqr


def _random_system(seed: int, n: int = 4, m: int = 2) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, n)), rng.normal(size=(n, m))


@pytest.mark.parametrize(("q", "r"), [(1.0, 1.0), (100.0, 1.0), (2.0, 0.5)])
def test_scalar_integrator_matches_closed_form(q: float, r: float) -> None:
    # x' = u, J = ∫ q x² + r u² dt: S = √(q r), K = √(q / r), pole −√(q / r).
    K, S, E = lqr.lqr(np.zeros((1, 1)), np.ones((1, 1)), np.array([[q]]), np.array([[r]]))
    assert S[0, 0] == pytest.approx(np.sqrt(q * r), rel=1e-12)
    assert K[0, 0] == pytest.approx(np.sqrt(q / r), rel=1e-12)
    assert E[0] == pytest.approx(-np.sqrt(q / r), rel=1e-12)


@pytest.mark.parametrize(("q", "r"), [(1.0, 1.0), (100.0, 1.0)])
def test_scalar_discrete_integrator_matches_closed_form(q: float, r: float) -> None:
    # x[k+1] = x[k] + u[k]: S² − qS − qr = 0, K = S / (S + r).
    S = (q + np.sqrt(q * q + 4 * q * r)) / 2
    K, E = discrete.dlqr(np.eye(1), np.eye(1), np.array([[q]]), np.array([[r]]), np.zeros((1, 1)))
    assert K[0, 0] == pytest.approx(S / (S + r), rel=1e-12)
    assert E[0] == pytest.approx(1 - S / (S + r), rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_python_control_lqr_matches_scipy_riccati(seed: int) -> None:
    A, B = _random_system(seed)
    Q, R = np.diag([1.0, 2.0, 3.0, 4.0]), np.diag([1.0, 0.5])
    S = sla.solve_continuous_are(A, B, Q, R)
    K, S_c, E = control.lqr(A, B, Q, R, method="scipy")
    np.testing.assert_allclose(S_c, S, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ S), rtol=1e-10, atol=1e-12)
    # Our wrapper gives the same, and S solves the Riccati equation.
    K_w, S_w, _ = lqr.lqr(A, B, Q, R)
    np.testing.assert_allclose(K_w, K, rtol=1e-12, atol=1e-14)
    res = A.T @ S_w + S_w @ A - S_w @ B @ np.linalg.solve(R, B.T @ S_w) + Q
    assert np.max(np.abs(res)) < 1e-9 * np.max(np.abs(S_w))
    assert np.all(np.linalg.eigvals(A - B @ K_w).real < 0)


@pytest.mark.parametrize("seed", [3, 4])
def test_dlqr_with_cross_term_matches_scipy_discrete_riccati(seed: int) -> None:
    A, B = _random_system(seed)
    Q, R = np.diag([1.0, 2.0, 3.0, 4.0]), np.diag([1.0, 0.5])
    N = 0.1 * np.ones((4, 2))
    S = sla.solve_discrete_are(A, B, Q, R, s=N)
    K_ref = np.linalg.solve(B.T @ S @ B + R, B.T @ S @ A + N.T)
    K, E = discrete.dlqr(A, B, Q, R, N)
    np.testing.assert_allclose(K, K_ref, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(E)) < 1


def test_zoh_matches_python_control_sample_system() -> None:
    A, B = _random_system(5)
    sysc = control.ss(A, B, np.eye(4), np.zeros((4, 2)))
    sysd = control.sample_system(sysc, 0.02, method="zoh")
    Phi, Gam = discrete.zoh(A, B, 0.02)
    np.testing.assert_allclose(Phi, sysd.A, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(Gam, sysd.B, rtol=1e-12, atol=1e-14)


def test_sampled_cost_is_the_integral_of_the_continuous_cost() -> None:
    # Q_d, R_d, N_d against adaptive quadrature of e^{Fᵀt} W e^{Ft} over one interval (w and u held).
    A, B = _random_system(6, n=4, m=2)
    n, m, p, Ts = 4, 2, 2, 0.05
    Q, R = np.diag([1.0, 2.0, 3.0, 4.0, 10.0, 20.0]), np.diag([1.0, 3.0])
    Qd, Rd, Nd = discrete.sampled_cost(A, B, Q, R, p, Ts)
    F = np.zeros((n + p + m, n + p + m))
    F[:n, :n], F[:n, n + p:] = A, B
    W = sla.block_diag(Q, R)
    ref, _ = scipy.integrate.quad_vec(lambda t: sla.expm(F.T * t) @ W @ sla.expm(F * t), 0.0, Ts, epsabs=1e-14,
                                      epsrel=1e-12)
    k = n + p
    np.testing.assert_allclose(Qd, ref[:k, :k], rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(Rd, ref[k:, k:], rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(Nd, ref[:k, k:], rtol=1e-9, atol=1e-13)
    # The held integrator state contributes exactly Q_w·Ts.
    np.testing.assert_allclose(Qd[n:, n:], Q[n:, n:] * Ts, rtol=1e-12)


def test_implemented_plant_integrates_by_forward_euler() -> None:
    A, B = _random_system(7)
    C = np.eye(4)[:2]
    Phi_e, Gam_e = discrete.implemented_plant(A, B, C, 0.01)
    np.testing.assert_array_equal(Phi_e[4:, :4], -0.01 * C)
    np.testing.assert_array_equal(Phi_e[4:, 4:], np.eye(2))
    np.testing.assert_array_equal(Gam_e[4:], np.zeros((2, 2)))


def test_extended_system_is_eq_40() -> None:
    A, B = _random_system(8)
    C = np.eye(4)[:2]
    Ae, Be = lqr.extended(A, B, C)
    np.testing.assert_array_equal(Ae[:4, :4], A)
    np.testing.assert_array_equal(Ae[4:, :4], -C)
    np.testing.assert_array_equal(Ae[:, 4:], np.zeros((6, 2)))
    np.testing.assert_array_equal(Be, np.vstack([B, np.zeros((2, 2))]))
