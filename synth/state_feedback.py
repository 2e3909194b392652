"""Controller kind ``lqr``: state feedback u = u_eq − K (x − x_eq), continuous and discrete, any number of outputs.

Continuous: K minimises ∫ δxᵀ Q δx + δuᵀ R δu dt on the linearisation (python-control ``lqr``, SciPy's Riccati
solver). Discrete at each sample time Ts: the exact zero-order-hold plant Φ = e^{A Ts}, Γ, and the continuous
cost integrated exactly over each interval with u held (Van Loan 1978: Q_d, R_d and the cross term N_d), so
that the discrete design tends to the continuous one as Ts → 0. The continuous gains run with sample-and-hold are
evaluated too, with the sample time at which they first lose stability.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from underact.synth import discrete, lqr
from underact.synth.checks import ControllabilityCheck, check_equilibrium, check_weight, controllability
from underact.synth.discrete import SampledGains
from underact.synth.params import DesignParameters


@dataclass(frozen=True, eq=False)
class DiscreteLQR:
    """u[k] = u_eq − K δx[k] from dlqr on the ZOH plant at ``Ts``."""

    Ts: float
    K: np.ndarray
    poles: np.ndarray
    spectral_radius: float
    gain_change_from_continuous: float


@dataclass(frozen=True, eq=False)
class StateFeedback:
    """The ``lqr`` kind's result on one linear model."""

    equilibrium_residual: float
    controllability: ControllabilityCheck
    Q: np.ndarray
    R: np.ndarray
    K: np.ndarray
    S: np.ndarray
    poles: np.ndarray
    discrete: tuple[DiscreteLQR, ...]
    sampled: tuple[SampledGains, ...]
    first_unstable_sample_time: float | None


def discrete_lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Ts: float,
                 K_continuous: np.ndarray) -> DiscreteLQR:
    """dlqr on the exact ZOH plant with the exactly sampled cost (see the module docstring)."""
    Phi, Gam = discrete.zoh(A, B, Ts)
    Qd, Rd, Nd = discrete.sampled_cost(A, B, Q, R, 0, Ts)
    K, poles = discrete.dlqr(Phi, Gam, Qd, Rd, Nd)
    rho = float(np.max(np.abs(np.linalg.eigvals(Phi - Gam @ K))))
    change = float(np.max(np.abs(K - K_continuous)) / max(float(np.max(np.abs(K_continuous))), 1e-300))
    return DiscreteLQR(Ts=Ts, K=K, poles=poles, spectral_radius=rho, gain_change_from_continuous=change)


def synthesise(A: np.ndarray, B: np.ndarray, residual: np.ndarray, *, state_names: Sequence[str],
               params: DesignParameters) -> StateFeedback:
    """Checks (weights, equilibrium, controllability by PBH) and the continuous and discrete designs."""
    n, m = B.shape
    Q, R = np.array(params.Q, dtype=float), np.array(params.R, dtype=float)
    check_weight("Q", Q, size=n, definite=False, tolerance=params.weight_tolerance)
    check_weight("R", R, size=m, definite=True, tolerance=params.weight_tolerance)
    res = check_equilibrium(residual, state_names, params.equilibrium_tolerance)
    ctrb = controllability(A, B, state_names=state_names)
    K, S, _ = lqr.lqr(A, B, Q, R)
    C0 = np.zeros((0, n))
    return StateFeedback(
        equilibrium_residual=res, controllability=ctrb, Q=Q, R=R, K=K, S=S, poles=np.linalg.eigvals(A - B @ K),
        discrete=tuple(discrete_lqr(A, B, Q, R, ts, K) for ts in params.sample_times),
        sampled=tuple(discrete.sampled_continuous(A, B, C0, K, ts) for ts in params.sample_times),
        first_unstable_sample_time=discrete.first_unstable_sample_time(A, B, C0, K),
    )


def to_json(s: StateFeedback, w: Any) -> dict[str, Any]:
    """The kind's part of design.json (``w`` is :class:`underact.synth.serialise.Writer`)."""
    ct = s.controllability
    return {
        "checks": {
            "equilibrium_residual": {"max_abs": w.num(s.equilibrium_residual)},
            "controllable": {"method": "PBH: sigma_min([lambda I - A, B]) at each distinct eigenvalue of A",
                             "controllable": True, "eigenvalues": w.cplx(ct.eigenvalues, sort=False),
                             "sigma_min": w.vec(ct.sigma_min), "min_sigma_min": w.num(float(np.min(ct.sigma_min))),
                             "tolerance_rule": "max(rows, cols) * eps * sigma_max"},
        },
        "continuous": {"Q": w.mat(s.Q), "R": w.mat(s.R), "K": w.mat(s.K), "poles": w.cplx(s.poles),
                       "max_real_part": w.num(float(np.max(s.poles.real))),
                       "law": "u = u_eq - K (x - x_eq)",
                       "first_unstable_sample_time": (None if s.first_unstable_sample_time is None
                                                      else w.num(s.first_unstable_sample_time))},
        "discrete": {repr(d.Ts): {"Ts": w.num(d.Ts), "plant": "exact zero-order hold",
                                  "weights": "exact discretisation of the continuous cost (Van Loan), cross term",
                                  "K": w.mat(d.K), "poles": w.cplx(d.poles),
                                  "poles_s_equivalent": w.cplx(np.log(d.poles.astype(complex)) / d.Ts),
                                  "spectral_radius": w.num(d.spectral_radius),
                                  "gain_change_from_continuous": w.num(d.gain_change_from_continuous)}
                     for d in s.discrete},
        "continuous_gains_sampled": {
            repr(g.Ts): {"spectral_radius": w.num(g.spectral_radius), "stable": g.stable,
                         "dominant_eigenvalue": w.cplx([g.dominant_eigenvalue])[0]}
            for g in s.sampled
        },
    }
