"""Continuous LQ optimal servo (seed 001 §3.4): the extended system eq. 40 and the gains [K_F, K_I] of eq. 43."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np


@dataclass(frozen=True, eq=False)
class ContinuousServo:
    """ū = −K_F x − K_I w with w = ∫(r − y) dt (eq. 43) minimising ∫ x_eᵀ Q x_e + ūᵀ R ū dt (eq. 42)."""

    Ae: np.ndarray
    Be: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    K_F: np.ndarray
    K_I: np.ndarray
    S: np.ndarray
    poles: np.ndarray

    @property
    def K(self) -> np.ndarray:
        """[K_F, K_I]."""
        return np.hstack([self.K_F, self.K_I])


def extended(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 40: A_e = [[A, 0], [−C, 0]], B_e = [[B], [0]] for x_e = [x; w], ẇ = r − y (r = 0 for the design)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Ae = np.block([[A, np.zeros((n, p))], [-C, np.zeros((p, p))]])
    Be = np.vstack([B, np.zeros((p, m))])
    return Ae, Be


def lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """python-control's ``lqr`` pinned to SciPy's Riccati solver, so the result does not depend on slycot."""
    K, S, E = control.lqr(A, B, Q, R, method="scipy")
    return np.asarray(K, dtype=float), np.asarray(S, dtype=float), np.asarray(E, dtype=complex)


def servo(A: np.ndarray, B: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray) -> ContinuousServo:
    """The LQ servo of eqs 40–43 on the linear model (A, B, C)."""
    Ae, Be = extended(A, B, C)
    K, S, _ = lqr(Ae, Be, Q, R)
    n = A.shape[0]
    return ContinuousServo(Ae=Ae, Be=Be, Q=Q, R=R, K_F=K[:, :n], K_I=K[:, n:], S=S,
                           poles=np.linalg.eigvals(Ae - Be @ K))
