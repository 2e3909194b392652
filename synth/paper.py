"""What a design built on the paper's printed linearisation does on the exact plant (audit of seed 001 §3.3).

Seed 001 eqs 32–33 print M̄_c ẍ_c + K̄_c x_c = B̄_c ū with K̄_c rows α_F: [0, 0, 0, −m_F g] and φ_F: [0, 0, 0,
m_F g r_O]. That drops the products of the state with the gravity-compensation input u_g of eq. 34 (B_c depends
on φ_F); the exact Jacobian has α_F: [0, 0, 0, m_O g] and φ_F: [0, 0, m_O g, −m_O g r_O]. The eq. 32 list prints
m̄_c11 = m_F I₂, appendix C (and the derivation) (m_F + m_O) I₂; both variants are designed with the same Q, R and
closed around the exact linear plant.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from synth import lqr
from synth.checks import RankCheck, servo_rank


@dataclass(frozen=True, eq=False)
class PrintedModelDesign:
    """One variant of the printed model, its own design, and that design on the exact plant."""

    name: str
    m_c11: str
    A: np.ndarray
    B: np.ndarray
    A_diff_from_exact: float
    servo_rank: RankCheck
    K_F: np.ndarray
    K_I: np.ndarray
    poles_on_printed_model: np.ndarray
    poles_on_exact_plant: np.ndarray

    @property
    def stable_on_exact_plant(self) -> bool:
        """All closed-loop eigenvalues on the exact plant in the open left half plane."""
        return bool(np.all(self.poles_on_exact_plant.real < 0))


def ball_beam_printed(p: Mapping[str, float], *, m_c11: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M̄_c, K̄_c, B̄_c of seed 001 eqs 32–33 as printed (x_c = [p_Ox, p_Oy, α_F, φ_F])."""
    mF, rO, g, JF, JO = p["m_F"], p["r_O"], p["g"], p["J_F"], p["J_O"]
    M = np.array([
        [m_c11, 0.0, -mF, mF * rO],
        [0.0, m_c11, 0.0, 0.0],
        [-mF, 0.0, mF + JO / rO**2, -(mF * rO + JO / rO)],
        [mF * rO, 0.0, -(mF * rO + JO / rO), mF * rO**2 + JF + JO],
    ])
    K = np.zeros((4, 4))
    K[2, 3] = -mF * g
    K[3, 3] = mF * g * rO
    Bc = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [rO, 0.0, 1.0]])
    return M, K, Bc


def second_order_to_state(M: np.ndarray, K: np.ndarray, Bc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 37: A = [[0, I], [−M⁻¹K, 0]], B = [[0], [M⁻¹B̄_c]]."""
    k, m = Bc.shape
    A = np.block([[np.zeros((k, k)), np.eye(k)], [-np.linalg.solve(M, K), np.zeros((k, k))]])
    B = np.vstack([np.zeros((k, m)), np.linalg.solve(M, Bc)])
    return A, B


def compare(p: Mapping[str, float], A: np.ndarray, B: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray, *,
            state_names: tuple[str, ...], input_names: tuple[str, ...],
            output_names: tuple[str, ...]) -> tuple[PrintedModelDesign, ...]:
    """Both printed variants: design on the printed model, eigenvalues of that design on the exact (A, B, C)."""
    variants = (("appendix_C_mass", "(m_F + m_O) I2", p["m_F"] + p["m_O"]),
                ("eq32_list_mass", "m_F I2", p["m_F"]))
    Ae, Be = lqr.extended(A, B, C)
    out = []
    for name, label, m11 in variants:
        Ap, Bp = second_order_to_state(*ball_beam_printed(p, m_c11=m11))
        rank = servo_rank(Ap, Bp, C, state_names=state_names, input_names=input_names, output_names=output_names)
        d = lqr.servo(Ap, Bp, C, Q, R)
        out.append(PrintedModelDesign(
            name=name, m_c11=label, A=Ap, B=Bp, A_diff_from_exact=float(np.max(np.abs(Ap - A))), servo_rank=rank,
            K_F=d.K_F, K_I=d.K_I, poles_on_printed_model=d.poles,
            poles_on_exact_plant=np.linalg.eigvals(Ae - Be @ d.K),
        ))
    return tuple(out)


#: Models whose paper prints a linearisation that this module can rebuild.
PRINTED = {"ball_beam"}
