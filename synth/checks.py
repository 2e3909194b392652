"""Preconditions of the LQ servo design, each by SVD with a stated tolerance (never ``assert``).

Rank tolerance, everywhere: tol = max(rows, cols) · eps · σ_max (the convention of numpy's ``matrix_rank`` and
MATLAB's ``rank``); a singular value at or below it counts as zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from underact.synth.errors import (
    DimensionError,
    NotAnEquilibriumError,
    ServoRankError,
    UncontrollableError,
    WeightError,
)


@dataclass(frozen=True, eq=False)
class RankCheck:
    """Rank of a square matrix by SVD: singular values (descending), det, condition number, tolerance."""

    rank: int
    size: int
    singular_values: np.ndarray
    det: float
    cond: float
    tolerance: float


@dataclass(frozen=True, eq=False)
class ControllabilityCheck:
    """PBH test of (A_e, B_e): for each distinct eigenvalue λ of A_e, σ_min([λI − A_e, B_e]) > tolerance."""

    eigenvalues: np.ndarray
    sigma_min: np.ndarray
    tolerances: np.ndarray

    @property
    def margin(self) -> float:
        """min over λ of σ_min / tolerance (> 1 means controllable)."""
        return float(np.min(self.sigma_min / self.tolerances))


def rank_tolerance(s: np.ndarray, shape: tuple[int, int]) -> float:
    """max(shape) · eps · σ_max."""
    return float(max(shape) * np.finfo(float).eps * (s[0] if s.size else 0.0))


def require_shape(what: str, m: np.ndarray, expected: tuple[int, int]) -> None:
    """Refuse a matrix of the wrong shape, naming expected and actual."""
    if m.shape != expected:
        raise DimensionError(what, expected=expected, actual=tuple(m.shape))


def check_weight(name: str, W: np.ndarray, *, size: int, definite: bool, tolerance: float) -> None:
    """Q = Qᵀ ≥ 0 (``definite=False``) or R = Rᵀ > 0 (``definite=True``), seed 001 eq. 42."""
    require_shape(name, W, (size, size))
    scale = max(1.0, float(np.max(np.abs(W))))
    tol = tolerance * scale
    asym = float(np.max(np.abs(W - W.T)))
    lam = float(np.min(np.linalg.eigvalsh((W + W.T) / 2)))
    if asym > tol or (lam <= tol if definite else lam < -tol):
        raise WeightError(name, asymmetry=asym, min_eigenvalue=lam, tolerance=tol, definite=definite)


def check_equilibrium(residual: np.ndarray, names: Sequence[str], tolerance: float) -> float:
    """max |f(x_eq, u_eq)|, refused above ``tolerance``."""
    worst = float(np.max(np.abs(residual))) if residual.size else 0.0
    if worst > tolerance:
        raise NotAnEquilibriumError.numeric([float(r) for r in residual], names, tolerance)
    return worst


def servo_rank(A: np.ndarray, B: np.ndarray, C: np.ndarray, *, state_names: Sequence[str],
               input_names: Sequence[str], output_names: Sequence[str]) -> RankCheck:
    """Seed 001 eq. 41: [[A, B], [C, 0]] must be nonsingular (no transmission zero at s = 0)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    require_shape("A", A, (n, n))
    require_shape("B", B, (n, m))
    require_shape("C", C, (p, n))
    if p != m:
        raise DimensionError("[[A, B], [C, 0]] (eq. 41)", expected=(n + m, n + m), actual=(n + p, n + m),
                             fix=f"the servo needs as many outputs as inputs ({m}); the model declares {p}")
    M = np.block([[A, B], [C, np.zeros((p, m))]])
    U, s, Vt = np.linalg.svd(M)
    tol = rank_tolerance(s, M.shape)
    rank = int(np.sum(s > tol))
    if rank < M.shape[0]:
        u, v = U[:, -1], Vt[-1, :]
        raise ServoRankError(sigma_min=float(s[-1]), tolerance=tol, rank=rank, size=M.shape[0],
                             output_direction=list(u[n:]), output_names=output_names,
                             input_direction=list(v[n:]), input_names=input_names,
                             state_direction=list(v[:n]), state_names=state_names)
    return RankCheck(rank=rank, size=M.shape[0], singular_values=s, det=float(np.linalg.det(M)),
                     cond=float(s[0] / s[-1]), tolerance=tol)


def controllability(Ae: np.ndarray, Be: np.ndarray, *, state_names: Sequence[str]) -> ControllabilityCheck:
    """PBH rank test of the extended system (eq. 40) at every distinct eigenvalue of A_e.

    The Kalman matrix [B, AB, …, A¹⁰B] is not used: its columns grow like |λ|ᵏ, so its singular values span more
    decades than a double resolves and a rank read from them means little.
    """
    n = Ae.shape[0]
    lam = np.linalg.eigvals(Ae)
    distinct: list[complex] = []
    for z in sorted(lam, key=lambda c: (round(c.real, 9), round(c.imag, 9))):
        if not any(abs(z - d) <= 1e-9 * max(1.0, abs(d)) for d in distinct):
            distinct.append(complex(z))
    sig, tols = [], []
    for z in distinct:
        P = np.hstack([z * np.eye(n) - Ae, Be.astype(complex)])
        U, s, _ = np.linalg.svd(P)
        tol = rank_tolerance(s, P.shape)
        if s[-1] <= tol:
            raise UncontrollableError(eigenvalue=z, sigma_min=float(s[-1]), tolerance=tol,
                                      mode=list(np.abs(U[:, -1])), state_names=state_names)
        sig.append(float(s[-1]))
        tols.append(tol)
    return ControllabilityCheck(eigenvalues=np.array(distinct), sigma_min=np.array(sig), tolerances=np.array(tols))
