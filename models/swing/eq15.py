"""Eq. 15 (seed 000 §3) checked on the derived plant: the period-averaged energy rate of the swing pumped by eq. 8.

Time origin: t = 0 at the turning point θ = θ_max, θ̇ = 0 — the origin of the cosine series of eqs 13–14 (at
eq. 11's origin, θ = 0 at t = 0, the sign of cos φ flips). The undamped derived plant (model.json, c_theta = 0)
is integrated over one period T(θ_max) of the unperturbed swing (eq. 12) with l(t) = l0 + δ sin(2ωt + φ),
ω = 2π/T, and the measured ⟨Ė⟩ = (E(T) − E(0))/T is compared with

* the printed eq. 15: 3 m g δ ω b₁² cos φ;
* the exact first-order form: 6 m g δ ω c₂ cos φ, c₂ = b₁²/2 + Σ b_n b_{n+2} = 2π² q/(K(k)²(1 − q²)), q the nome
  of k = sin(θ_max/2).

The residual of the ratio to the exact form is O(δ/l0) (second order in δ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath
import numpy as np
from scipy.integrate import solve_ivp

from underact import fmt

from .plant import SwingPlant

#: pumping amplitude as a fraction of l0 (small: the residual is second order in δ).
DELTA_OVER_L0 = 1e-4
AMPLITUDES_DEG = (3.0, 10.0, 30.0, 60.0, 90.0, 120.0, 150.0, 170.0)
PHASES_RAD = (0.0, math.pi / 3, 2 * math.pi / 3, math.pi)
RTOL = 1e-12


@dataclass(frozen=True)
class Eq15Row:
    """One check: amplitude, phase, measured and predicted rates, and the ratios."""

    theta_max_deg: float
    phi_rad: float
    measured: float
    exact: float
    printed: float
    ratio: float  # measured / exact first-order form
    ratio_printed: float  # measured / printed eq. 15


def period(plant: SwingPlant, theta_max: float) -> float:
    """Eq. 12: T = 4 √(l0/g) K(k), k = sin(θ_max/2)."""
    k = math.sin(theta_max / 2)
    return float(4 * math.sqrt(plant.l0 / plant.g) * mpmath.ellipk(k * k))


def fourier_c2(theta_max: float) -> tuple[float, float]:
    """(b₁, c₂) in closed form from the nome q of k: b₁ = 2π q^½/(K(1 − q)), c₂ = 2π² q/(K²(1 − q²))."""
    k = mpmath.sin(mpmath.mpf(theta_max) / 2)
    q = mpmath.qfrom(k=k)
    kk = mpmath.ellipk(k * k)
    b1 = 2 * mpmath.pi * mpmath.sqrt(q) / (kk * (1 - q))
    c2 = 2 * mpmath.pi ** 2 * q / (kk ** 2 * (1 - q * q))
    return float(b1), float(c2)


def fourier_numeric(plant: SwingPlant, theta_max: float, n: int = 256) -> tuple[float, float]:
    """(b₁, c₂) from the FFT of sin(θ/2) and sin²(θ/2) sampled on the unperturbed swing (cross-check)."""
    T = period(plant, theta_max)
    ts = np.linspace(0.0, T, n, endpoint=False)

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], plant.theta_ddot(y[0], y[1], plant.l0, 0.0, 0.0)]

    sol = solve_ivp(rhs, (0.0, T), [theta_max, 0.0], t_eval=ts, rtol=RTOL, atol=1e-14, method="DOP853")
    s = np.sin(sol.y[0] / 2)
    b1 = 2 * float(np.real(np.fft.rfft(s)[1])) / n
    c2 = 2 * float(np.real(np.fft.rfft(s * s)[2])) / n
    return b1, c2


def measure(plant: SwingPlant, theta_max: float, phi: float, *, origin_turning_point: bool = True,
            delta_over_l0: float = DELTA_OVER_L0) -> float:
    """Measured (E(T) − E(0))/T on the undamped derived plant.

    With ``origin_turning_point=False`` the swing starts at θ = 0 (eq. 11's origin) with the same energy.
    """
    T = period(plant, theta_max)
    w = 2 * math.pi / T
    d = delta_over_l0 * plant.l0

    def ell(t: float) -> tuple[float, float]:
        return plant.l0 + d * math.sin(2 * w * t + phi), 2 * w * d * math.cos(2 * w * t + phi)

    def rhs(t: float, y: np.ndarray) -> list[float]:
        lv, ld = ell(t)
        return [y[1], plant.theta_ddot(y[0], y[1], lv, ld, 0.0)]

    if origin_turning_point:
        y0 = [theta_max, 0.0]
    else:
        y0 = [0.0, 2 * math.sin(theta_max / 2) * math.sqrt(plant.g / plant.l0)]
    # l(0) ≠ l0: start with the same θ, θ̇ (the energy includes m l̇²/2 and −m g l cos θ at l(0)).
    sol = solve_ivp(rhs, (0.0, T), y0, rtol=RTOL, atol=1e-14, method="DOP853")
    l0v, l0d = ell(0.0)
    lT, lTd = ell(T)
    e0 = plant.energy(y0[0], y0[1], l0v, l0d)
    e1 = plant.energy(float(sol.y[0, -1]), float(sol.y[1, -1]), lT, lTd)
    return (e1 - e0) / T


def table(plant: SwingPlant) -> tuple[Eq15Row, ...]:
    """Every amplitude × phase of the check."""
    rows = []
    d = DELTA_OVER_L0 * plant.l0
    for deg in fmt.progress(AMPLITUDES_DEG, desc="eq. 15 on the derived plant", unit="amplitude"):
        th = math.radians(deg)
        w = 2 * math.pi / period(plant, th)
        b1, c2 = fourier_c2(th)
        for phi in PHASES_RAD:
            meas = measure(plant, th, phi)
            exact = 6 * plant.m * plant.g * d * w * c2 * math.cos(phi)
            printed = 3 * plant.m * plant.g * d * w * b1 * b1 * math.cos(phi)
            rows.append(Eq15Row(theta_max_deg=deg, phi_rad=phi, measured=meas, exact=exact, printed=printed,
                                ratio=meas / exact, ratio_printed=meas / printed))
    return tuple(rows)
