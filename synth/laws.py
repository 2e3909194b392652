"""The two feedback laws of seed 001: eq. 44 and eq. 46, and what eq. 46 as printed would do.

Eq. 44: u = u_g − K_F x − K_I w, ẇ = r − y.
Eq. 46, derived: u = u_g − K_F (x − x_d) − K_I w with x_d = [r; 0; ṙ; 0] (the references placed at the output
coordinates of x_c and of ẋ_c). K_F x_d enters as an input, so the closed-loop matrix A_e − B_e [K_F, K_I] is that
of eq. 44: same poles, only the reference feedforward changes. The paper prints the integral term of eq. 46 as
−∫(r − y) dt, i.e. K_I replaced by the identity, which mixes units (w in the outputs' units·s, u in N and N·m)
and is measured here on the linear model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from underact.synth.errors import SynthError
from underact.synth.lqr import ContinuousServo


@dataclass(frozen=True, eq=False)
class ReferenceResponse:
    """Diagonal of the closed-loop transfer r → y at one frequency, for each law."""

    frequency_hz: float
    gain_eq44: np.ndarray
    phase_deg_eq44: np.ndarray
    gain_eq46: np.ndarray
    phase_deg_eq46: np.ndarray
    dc_error_eq44: float
    dc_error_eq46: float


@dataclass(frozen=True, eq=False)
class LawAnalysis:
    """Eq. 46 as derived versus as printed, and the reference responses of eqs 44 and 46."""

    printed_eq46_poles: np.ndarray
    printed_eq46_stable: bool
    response: ReferenceResponse


def reads_positions(C: np.ndarray) -> bool:
    """Whether the outputs are position coordinates only (C = [C_p, 0]), which eq. 46's x_d = [r; ṙ] needs."""
    return not np.any(C[:, C.shape[1] // 2:] != 0)


def reference_maps(C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E_p, E_v with x_d = E_p r + E_v ṙ: each output's position coordinate and its velocity."""
    p, n = C.shape
    half = n // 2
    if np.any(C[:, half:] != 0):
        raise SynthError("eq. 46 needs outputs that are position coordinates (C = [C_p, 0]); this C reads "
                         "velocities, so x_d = [r; ṙ] is not defined. Use eq. 44 or declare position outputs")
    Ep = np.vstack([C[:, :half].T, np.zeros((half, p))])
    Ev = np.vstack([np.zeros((half, p)), C[:, :half].T])
    return Ep, Ev


def _transfer(Acl: np.ndarray, G0: np.ndarray, G1: np.ndarray, Ce: np.ndarray, s: complex) -> np.ndarray:
    """Ce (sI − Acl)⁻¹ (G0 + s G1)."""
    return Ce @ np.linalg.solve(s * np.eye(Acl.shape[0]) - Acl, G0 + s * G1)


def analyse(C: np.ndarray, design: ContinuousServo, *, frequency_hz: float) -> LawAnalysis:
    """Closed-loop poles of the printed eq. 46 and the r → y responses of eqs 44 and 46 at ``frequency_hz``."""
    p, n = C.shape
    Ae, Be = design.Ae, design.Be
    printed = np.linalg.eigvals(Ae - Be @ np.hstack([design.K_F, np.eye(p)]))
    Acl = Ae - Be @ design.K
    Ce = np.hstack([C, np.zeros((p, p))])
    Gr = np.vstack([np.zeros((n, p)), np.eye(p)])
    Ep, Ev = reference_maps(C)
    ff0, ff1 = Be @ design.K_F @ Ep, Be @ design.K_F @ Ev
    zero = np.zeros_like(Gr)
    s = 2j * np.pi * frequency_hz
    T44, T46 = _transfer(Acl, Gr, zero, Ce, s), _transfer(Acl, Gr + ff0, ff1, Ce, s)
    eye = np.eye(p)
    dc44 = float(np.max(np.abs(_transfer(Acl, Gr, zero, Ce, 0j) - eye)))
    dc46 = float(np.max(np.abs(_transfer(Acl, Gr + ff0, ff1, Ce, 0j) - eye)))
    response = ReferenceResponse(
        frequency_hz=frequency_hz,
        gain_eq44=np.abs(np.diag(T44)), phase_deg_eq44=np.degrees(np.angle(np.diag(T44))),
        gain_eq46=np.abs(np.diag(T46)), phase_deg_eq46=np.degrees(np.angle(np.diag(T46))),
        dc_error_eq44=dc44, dc_error_eq46=dc46,
    )
    return LawAnalysis(printed_eq46_poles=printed, printed_eq46_stable=bool(np.all(printed.real < 0)),
                       response=response)
