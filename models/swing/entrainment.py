"""Entrainment of the van der Pol observer (seed 000 §4.1, eqs 18–29): the paper's harmonic balance against simulation.

The generic predictions (eq. 24's locked amplitude, the locking boundary of eq. 27 with it, the phase of eq. 21)
are :mod:`underact.synth.oscillator.harmonic`. Here are the paper's own approximations and the checks of its printed
equations:

* eq. 28, the ε → 0 limit of eq. 24: β² = K²a₁²ω²/(Ω² − ω²)² (unbounded at ω = Ω), and the locking boundary
  with it, √(2/3)|Ω² − ω²|/(ω² a₁);
* eq. 29, the phase with eq. 28's β and the −1 in B dropped;
* the simulated locking region of eq. 18 forced by K θ̇, θ = a₁ cos ωt (the Arnold tongue), on a grid of ω/Ω and K;
* the symbolic harmonic balance of eq. 18 with eq. 19 against the printed eqs 21–26 and 29.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from underact import Oscillator, fmt

#: the amplitude of the swing's fundamental a₁ [rad] used for the tongue (the forcing is K a₁ ω).
TONGUE_A1 = 0.05
TONGUE_RATIOS = tuple(float(r) for r in np.round(np.linspace(0.6, 1.4, 33), 6))
TONGUE_GAINS = tuple(float(k) for k in np.round(np.linspace(0.5, 16.0, 32), 6))
SIM_DT = 0.004
SIM_TRANSIENT_PERIODS = 80
SIM_MEASURE_PERIODS = 60
#: locked when the part of x that is not periodic with the forcing period is below this fraction (rms).
LOCK_RESIDUAL = 0.05
HARMONICS = 9


def beta_eq28(osc: Oscillator, omega: float, a1: float) -> float:
    """Eq. 28: β = K a₁ ω/|Ω² − ω²|."""
    return osc.K * a1 * omega / abs(osc.Omega ** 2 - omega ** 2)


def k_lock_eq28(osc: Oscillator, omega: float, a1: float) -> float:
    """The same with β from eq. 28."""
    return math.sqrt(2.0 / 3.0) * abs(osc.Omega ** 2 - omega ** 2) / (omega ** 2 * a1)


def psi_eq29(osc: Oscillator, omega: float, a1: float) -> float:
    """Eq. 29 as printed, on the branch of eq. 21 (ψ → π/2 as ω → Ω, ψ ∈ (0, π))."""
    if omega == osc.Omega:
        return math.pi / 2
    tan = 3 * osc.eps * osc.K ** 2 * a1 ** 2 * omega ** 5 / (4 * (omega ** 2 - osc.Omega ** 2) ** 3)
    return math.atan2(abs(tan), math.copysign(1.0, tan)) if tan != 0 else math.pi / 2


def simulate_grid(osc: Oscillator, ratios: tuple[float, ...], gains: tuple[float, ...],
                  a1: float, *, progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 18 driven by K θ̇, θ = a₁ cos ωt, every (ω/Ω, K) at once (RK4, step SIM_DT, from x = 0.1, ẋ = 0).

    With ``progress``, a progress bar on stderr (:func:`underact.fmt.progress`; the full tongue takes seconds).

    Returns (locked [gains × ratios] bool, psi [gains × ratios], the phase of x's fundamental, x ≈ β sin(ωt + ψ)).
    The measurement window is a whole number of forcing periods; x is projected on the harmonics of ω and the
    rms of the remainder, relative to the rms of x, decides locking.
    """
    W, G = np.meshgrid(np.asarray(ratios) * osc.Omega, np.asarray(gains))
    x = np.full(W.shape, 0.1)
    v = np.zeros(W.shape)

    def acc(t: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return osc.eps * (1 - v * v) * v - osc.Omega ** 2 * x - G * a1 * W * np.sin(W * t)

    # per-column step so that each ω gets a whole number of periods: a common dt, per-ω sample counts
    t_end = (SIM_TRANSIENT_PERIODS + SIM_MEASURE_PERIODS) * 2 * math.pi / np.min(W)
    n = int(math.ceil(t_end / SIM_DT))
    period = 2 * math.pi / W
    t0_meas = t_end - SIM_MEASURE_PERIODS * period
    sums = np.zeros((2 * HARMONICS + 1, *W.shape))
    cnt = np.zeros(W.shape)
    sq = np.zeros(W.shape)
    t = 0.0
    h = SIM_DT
    steps = fmt.progress(range(n), desc=f"Arnold tongue, {W.size} (ω, K) points", total=n, unit="RK4 step") \
        if progress else range(n)
    for _ in steps:
        k1v = acc(t, x, v)
        k1x = v
        k2v = acc(t + h / 2, x + h / 2 * k1x, v + h / 2 * k1v)
        k2x = v + h / 2 * k1v
        k3v = acc(t + h / 2, x + h / 2 * k2x, v + h / 2 * k2v)
        k3x = v + h / 2 * k2v
        k4v = acc(t + h, x + h * k3x, v + h * k3v)
        k4x = v + h * k3v
        x = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        t += h
        mask = t > t0_meas
        if mask.any():
            cnt += mask
            sq += mask * x * x
            sums[0] += mask * x
            for j in range(1, HARMONICS + 1):
                sums[2 * j - 1] += mask * x * np.sin(j * W * t)
                sums[2 * j] += mask * x * np.cos(j * W * t)
    mean_sq = sq / cnt
    coef = sums / cnt
    periodic = coef[0] ** 2 + 2 * np.sum(coef[1:] ** 2, axis=0)  # amplitudes are 2·coef
    residual = np.sqrt(np.maximum(mean_sq - periodic, 0.0) / mean_sq)
    locked = residual < LOCK_RESIDUAL
    # x ≈ β sin(ωt + ψ) = β (sin ωt cos ψ + cos ωt sin ψ): coefficients (2/N Σ x sin, 2/N Σ x cos) = β(cos ψ, sin ψ)
    psi = np.arctan2(coef[2], coef[1])
    return locked, psi


def audit_eqs_22_25() -> dict[str, bool]:
    """Symbolic harmonic balance of eq. 18 with eq. 19 (incommensurate Ω, ω), against the printed eqs 22–26.

    Fundamental components of ẋ³ for ẋ = U cos a + V cos b: (¾U³ + (3/2)UV²) cos a + (¾V³ + (3/2)U²V) cos b.
    """
    al, be, Om, om, ep, K, a1 = sp.symbols("alpha beta Omega omega epsilon K a_1", positive=True)
    U, V = al * Om, be * om
    # ε-term at Ω: −ε(U − ¾U³ − (3/2)UV²) cos a; the Ω²x − ẍ part is zero at the free frequency.
    A_derived = sp.expand((U - sp.Rational(3, 4) * U ** 3 - sp.Rational(3, 2) * U * V ** 2) / Om)
    A_printed = al * (1 - sp.Rational(3, 2) * be ** 2 * om ** 2 - sp.Rational(3, 4) * al ** 2 * Om ** 2)
    B_derived = sp.expand(-ep * (V - sp.Rational(3, 4) * V ** 3 - sp.Rational(3, 2) * U * U * V))
    B_printed = be * ep * om * (-1 + sp.Rational(3, 4) * be ** 2 * om ** 2 + sp.Rational(3, 2) * al ** 2 * Om ** 2)
    C_printed = be * (Om ** 2 - om ** 2)
    # ω-part of eq. 18: B cos b + C sin b = −K a₁ ω sin ωt, b = ωt + ψ → two equations in cos ψ, sin ψ
    cps, sps = sp.symbols("cpsi spsi", real=True)
    sol = sp.solve([B_printed * cps + C_printed * sps, -B_printed * sps + C_printed * cps + K * a1 * om],
                   [cps, sps], dict=True)[0]
    F = K * a1 * om
    eq21_c = sp.simplify(sol[cps] - (-F * C_printed / (B_printed ** 2 + C_printed ** 2))) == 0
    eq21_s = sp.simplify(sol[sps] - (F * B_printed / (B_printed ** 2 + C_printed ** 2))) == 0
    D = (Om ** 2 - om ** 2) / om
    E = 1 - (3 * be ** 2 * om ** 2 + 6 * al ** 2 * Om ** 2) / 4
    eq24 = sp.simplify(sp.expand(B_printed ** 2 + C_printed ** 2 - F ** 2)
                       - sp.expand(om ** 2 * (be ** 2 * (D ** 2 + ep ** 2 * E ** 2) - K ** 2 * a1 ** 2))) == 0
    eq23 = sp.simplify(A_printed - al * (1 - (6 * be ** 2 * om ** 2 + 3 * al ** 2 * Om ** 2) / 4)) == 0
    a2 = sp.Symbol("a2", positive=True)
    eq26 = sp.simplify(sp.solve(sp.Eq((A_printed / al).subs(al ** 2, a2), 0), a2)[0]
                       - (4 - 6 * be ** 2 * om ** 2) / (3 * Om ** 2)) == 0
    # eq. 29: tan ψ = −B/C with eq. 28's β and the −1 in B dropped (α = 0)
    beta28 = K * a1 * om / (Om ** 2 - om ** 2)
    tan_approx = (-(be * ep * om * sp.Rational(3, 4) * be ** 2 * om ** 2) / C_printed).subs(be, beta28)
    tan_printed = 3 * ep * K ** 2 * a1 ** 2 * om ** 5 / (4 * (om ** 2 - Om ** 2) ** 3)
    eq29 = sp.simplify(tan_approx - tan_printed) == 0
    return {
        "eq22_A": sp.simplify(A_derived - A_printed) == 0,
        "eq22_B": sp.simplify(B_derived - B_printed) == 0,
        "eq21_cos": bool(eq21_c), "eq21_sin": bool(eq21_s), "eq23": bool(eq23), "eq24_25": bool(eq24),
        "eq26": bool(eq26), "eq29_from_eq28_and_dropped_linear_term": bool(eq29),
    }
