"""Discrete-time LQ servo for a controller running at sample time Ts, and the continuous gains sampled at Ts.

Plant: the exact zero-order-hold discretisation of ẋ = Ax + Bu, x[k+1] = Φ x[k] + Γ u[k].

Integrator: the one the controller can run from its samples, w[k+1] = w[k] + Ts (r[k] − C x[k]) (forward
rectangle). It keeps w in the units of the continuous w = ∫(r − y) dt, so K_I is comparable across Ts and with
the continuous design, and the design model is exactly the loop that the generated controller closes. The exact
ZOH of the whole extended system (eq. 40), whose w is the true integral of the intersample output, is designed
too as a cross-check; its gains are evaluated on the implemented loop.

Weights: the exact discretisation of the continuous cost ∫ x_eᵀ Q x_e + uᵀ R u dt (eq. 42) over each sample
interval, with u and the controller's w held and x following the plant (Van Loan, IEEE TAC 23(3), 1978). This gives
Q_d, R_d and a cross term N_d, and dlqr on (Φ_e, Γ_e, Q_d, R_d, N_d) tends to the continuous design as Ts → 0.
Q·Ts and R·Ts are its first-order approximation and drop N_d, which at Ts = 20 ms is not small.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla


@dataclass(frozen=True, eq=False)
class DiscreteServo:
    """u[k] = −K_F x[k] − K_I w[k] from dlqr at sample time Ts, with the cross-checks described above."""

    Ts: float
    Phi_e: np.ndarray
    Gamma_e: np.ndarray
    Q_d: np.ndarray
    R_d: np.ndarray
    N_d: np.ndarray
    K_F: np.ndarray
    K_I: np.ndarray
    poles: np.ndarray
    spectral_radius: float
    gain_change_from_continuous: float
    exact_integrator_gain_difference: float
    exact_integrator_spectral_radius: float


@dataclass(frozen=True, eq=False)
class SampledGains:
    """The continuous [K_F, K_I] run at Ts with sample-and-hold, on the linear model."""

    Ts: float
    spectral_radius: float
    dominant_eigenvalue: complex

    @property
    def stable(self) -> bool:
        """Spectral radius below one."""
        return self.spectral_radius < 1.0


def _van_loan(F: np.ndarray, W: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(∫₀ᵀˢ e^{Fᵀt} W e^{Ft} dt, e^{F Ts}) by one matrix exponential (Van Loan 1978)."""
    n = F.shape[0]
    E = sla.expm(np.block([[-F.T, W], [np.zeros((n, n)), F]]) * Ts)
    Phi = E[n:, n:]
    G = Phi.T @ E[:n, n:]
    return (G + G.T) / 2, Phi


def zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ = e^{A Ts}, Γ = ∫₀ᵀˢ e^{At} dt B."""
    n, m = B.shape
    E = sla.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * Ts)
    return E[:n, :n], E[:n, n:]


def implemented_plant(A: np.ndarray, B: np.ndarray, C: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """[x; w][k+1] = Φ_e [x; w][k] + Γ_e u[k] with the controller's integrator w[k+1] = w[k] − Ts C x[k]."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Phi, Gam = zoh(A, B, Ts)
    Phi_e = np.block([[Phi, np.zeros((n, p))], [-Ts * C, np.eye(p)]])
    return Phi_e, np.vstack([Gam, np.zeros((p, m))])


def sampled_cost(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, p: int,
                 Ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Q_d, R_d, N_d: the continuous cost over one interval with u and w held (x_e = [x; w], p integrators)."""
    n, m = B.shape
    F = np.zeros((n + p + m, n + p + m))
    F[:n, :n] = A
    F[:n, n + p:] = B
    W, _ = _van_loan(F, sla.block_diag(Q, R), Ts)
    k = n + p
    return W[:k, :k], W[k:, k:], W[:k, k:]


def dlqr(Ad: np.ndarray, Bd: np.ndarray, Q: np.ndarray, R: np.ndarray,
         N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """python-control's ``dlqr`` pinned to SciPy's Riccati solver: (K, closed-loop eigenvalues)."""
    K, _, E = control.dlqr(Ad, Bd, Q, R, N, method="scipy")
    return np.asarray(K, dtype=float), np.asarray(E, dtype=complex)


def _rho(M: np.ndarray) -> tuple[float, complex]:
    lam = np.linalg.eigvals(M)
    i = int(np.argmax(np.abs(lam)))
    return float(np.abs(lam[i])), complex(lam[i])


def servo(A: np.ndarray, B: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray, Ts: float,
          K_continuous: np.ndarray) -> DiscreteServo:
    """The discrete LQ servo at ``Ts`` (see the module docstring for the discretisation choices)."""
    n, p = A.shape[0], C.shape[0]
    Phi_e, Gam_e = implemented_plant(A, B, C, Ts)
    Qd, Rd, Nd = sampled_cost(A, B, Q, R, p, Ts)
    K, poles = dlqr(Phi_e, Gam_e, Qd, Rd, Nd)
    # Cross-check: the exact ZOH of the extended system, ẇ = −Cx integrated between samples (lqrd's model).
    Ae = np.block([[A, np.zeros((n, p))], [-C, np.zeros((p, p))]])
    Be = np.vstack([B, np.zeros((p, B.shape[1]))])
    F = np.block([[Ae, Be], [np.zeros((B.shape[1], n + p + B.shape[1]))]])
    W, E = _van_loan(F, sla.block_diag(Q, R), Ts)
    k = n + p
    K_x, _ = dlqr(E[:k, :k], E[:k, k:], W[:k, :k], W[k:, k:], W[:k, k:])
    scale = float(np.max(np.abs(K)))
    return DiscreteServo(
        Ts=Ts, Phi_e=Phi_e, Gamma_e=Gam_e, Q_d=Qd, R_d=Rd, N_d=Nd, K_F=K[:, :n], K_I=K[:, n:], poles=poles,
        spectral_radius=_rho(Phi_e - Gam_e @ K)[0],
        gain_change_from_continuous=float(np.max(np.abs(K - K_continuous)) / np.max(np.abs(K_continuous))),
        exact_integrator_gain_difference=float(np.max(np.abs(K_x - K)) / scale),
        exact_integrator_spectral_radius=_rho(Phi_e - Gam_e @ K_x)[0],
    )


def sampled_continuous(A: np.ndarray, B: np.ndarray, C: np.ndarray, K: np.ndarray, Ts: float) -> SampledGains:
    """Continuous gains with sample-and-hold at ``Ts`` and the controller's integrator, on the linear model."""
    Phi_e, Gam_e = implemented_plant(A, B, C, Ts)
    rho, lam = _rho(Phi_e - Gam_e @ K)
    return SampledGains(Ts=Ts, spectral_radius=rho, dominant_eigenvalue=lam)


def first_unstable_sample_time(A: np.ndarray, B: np.ndarray, C: np.ndarray, K: np.ndarray, *,
                               lo: float = 1e-5, hi: float = 0.1, points: int = 200) -> float | None:
    """The smallest Ts at which the sampled continuous gains lose stability, or None if stable up to ``hi``.

    A geometric scan of ``points`` sample times from ``lo`` to ``hi`` finds the first unstable one; bisection
    (60 halvings) between it and the last stable one locates the boundary. Rounded to 6 significant digits.
    """
    grid = np.geomspace(lo, hi, points)
    prev = None
    for ts in grid:
        if not sampled_continuous(A, B, C, K, float(ts)).stable:
            if prev is None:
                return float(ts)
            a, b = prev, float(ts)
            for _ in range(60):
                mid = 0.5 * (a + b)
                a, b = (mid, b) if sampled_continuous(A, B, C, K, mid).stable else (a, mid)
            return float(f"{b:.6g}")
        prev = float(ts)
    return None
