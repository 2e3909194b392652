"""What a design built on a paper's printed linearisation does on the exact plant.

A model may declare printed linear models M̄ δẍ + K̄ δx = B̄ δu (``PrintedLinearisation`` in its model file; seed
001 eqs 32–33 for the ball–beam). Each is turned into state space (eq. 37), designed with the model's own
controller kind and weights, and that design is closed around the exact linearisation: a print that drops a
first-order term can give a design that is unstable on the real plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from underact.derive.spec import PrintedLinearisation
from underact.synth import lqr
from underact.synth.checks import RankCheck, servo_rank


@dataclass(frozen=True, eq=False)
class PrintedModelDesign:
    """One printed model, its own design, and that design on the exact plant."""

    name: str
    label: str
    note: str
    A: np.ndarray
    B: np.ndarray
    A_diff_from_exact: float
    servo_rank: RankCheck | None
    K_F: np.ndarray
    K_I: np.ndarray
    poles_on_printed_model: np.ndarray
    poles_on_exact_plant: np.ndarray

    @property
    def stable_on_exact_plant(self) -> bool:
        """All closed-loop eigenvalues on the exact plant in the open left half plane."""
        return bool(np.all(self.poles_on_exact_plant.real < 0))


def second_order_to_state(M: np.ndarray, K: np.ndarray, Bc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 37: A = [[0, I], [−M⁻¹K, 0]], B = [[0], [M⁻¹B̄_c]]."""
    k, m = Bc.shape
    A = np.block([[np.zeros((k, k)), np.eye(k)], [-np.linalg.solve(M, K), np.zeros((k, k))]])
    B = np.vstack([np.zeros((k, m)), np.linalg.solve(M, Bc)])
    return A, B


def _numeric(m: sp.Matrix, values: dict[sp.Symbol, float]) -> np.ndarray:
    v = m.xreplace({s: sp.Float(x, 30) for s, x in values.items()}).evalf(30)
    return np.array([[float(v[i, j]) for j in range(m.cols)] for i in range(m.rows)], dtype=float)


def compare(printed: tuple[PrintedLinearisation, ...], values: dict[sp.Symbol, float], A: np.ndarray,
            B: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray, *, servo: bool,
            state_names: tuple[str, ...], input_names: tuple[str, ...],
            output_names: tuple[str, ...]) -> tuple[PrintedModelDesign, ...]:
    """Each printed model: designed like the exact one (servo or state feedback), eigenvalues on the exact (A, B)."""
    out = []
    for pr in printed:
        Ap, Bp = second_order_to_state(*(_numeric(x, values) for x in (pr.mass, pr.stiffness, pr.input_matrix)))
        if servo:
            rank = servo_rank(Ap, Bp, C, state_names=state_names, input_names=input_names,
                              output_names=output_names)
            d = lqr.servo(Ap, Bp, C, Q, R)
            Ae, Be = lqr.extended(A, B, C)
            K_F, K_I, poles_p, poles_x = d.K_F, d.K_I, d.poles, np.linalg.eigvals(Ae - Be @ d.K)
        else:
            rank = None
            K, _, E = lqr.lqr(Ap, Bp, Q, R)
            K_F, K_I, poles_p, poles_x = K, np.zeros((K.shape[0], 0)), E, np.linalg.eigvals(A - B @ K)
        out.append(PrintedModelDesign(
            name=pr.name, label=pr.label, note=pr.note, A=Ap, B=Bp, A_diff_from_exact=float(np.max(np.abs(Ap - A))),
            servo_rank=rank, K_F=K_F, K_I=K_I, poles_on_printed_model=poles_p, poles_on_exact_plant=poles_x,
        ))
    return tuple(out)
