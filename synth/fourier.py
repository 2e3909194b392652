"""Truncated Fourier series s = c0 + Σ a_k cos kωt + b_k sin kωt, as rows of coefficients [c0, a1, b1, …, aN, bN].

The representation of :mod:`underact.synth.inversion`'s periodic stable inversion, and what its consumers (the
controller tables, the simulations' references) evaluate: values, derivatives, coefficients from equally spaced
samples, the spectral differentiation matrix, a shifted or interval-averaged series, and the fundamental frequency
of a reference that is a sum of products of sines and cosines.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import sympy as sp

from underact.synth.errors import InversionError

#: Largest denominator accepted when the reference's frequencies are put over a common fundamental.
MAX_RATIO_DENOMINATOR = 64


# Fourier series ---------------------------------------------------------------------------------------------
def evaluate(coeffs: np.ndarray, omega: float, t: np.ndarray, *, derivative: int = 0) -> np.ndarray:
    """Rows of [c0, a1, b1, …] evaluated (or differentiated ``derivative`` times) at the times t: (rows, len(t))."""
    c = np.atleast_2d(coeffs)
    n_h = (c.shape[1] - 1) // 2
    out = np.zeros((c.shape[0], len(t)))
    if derivative == 0:
        out += c[:, :1]
    for k in range(1, n_h + 1):
        a, b = c[:, 2 * k - 1:2 * k], c[:, 2 * k:2 * k + 1]
        w = k * omega
        ph = w * np.asarray(t)[None, :]
        # d^j/dt^j of a cos + b sin: rotate (a, b) by j quarter turns, scale by w^j.
        ca_, sb = a, b
        for _ in range(derivative):
            ca_, sb = w * sb, -w * ca_
        out += ca_ * np.cos(ph) + sb * np.sin(ph)
    return out


def coefficients(values: np.ndarray) -> np.ndarray:
    """Values at M = 2N + 1 equally spaced times of one period → [c0, a1, b1, …, aN, bN] per row."""
    v = np.atleast_2d(values)
    M = v.shape[1]
    F = np.fft.rfft(v, axis=1) / M
    n_h = (M - 1) // 2
    out = np.zeros((v.shape[0], 2 * n_h + 1))
    out[:, 0] = F[:, 0].real
    out[:, 1::2] = 2.0 * F[:, 1:n_h + 1].real
    out[:, 2::2] = -2.0 * F[:, 1:n_h + 1].imag
    return out


def derivative_coefficients(coeffs: np.ndarray, omega: float) -> np.ndarray:
    """The coefficients of the time derivative of each row."""
    c = np.atleast_2d(coeffs)
    out = np.zeros_like(c)
    for k in range(1, (c.shape[1] - 1) // 2 + 1):
        out[:, 2 * k - 1] = k * omega * c[:, 2 * k]
        out[:, 2 * k] = -k * omega * c[:, 2 * k - 1]
    return out


def differentiation_matrix(M: int, period: float) -> np.ndarray:
    """D with (D v)_j = v'(t_j) for the trigonometric interpolant of v at t_j = j T/M (M odd)."""
    if M % 2 == 0:
        raise ValueError("the collocation grid needs an odd number of points")
    j = np.arange(M)
    d = j[:, None] - j[None, :]
    with np.errstate(divide="ignore"):
        D = np.where(d == 0, 0.0, 0.5 * (-1.0) ** d / np.sin(np.pi * d / M))
    return D * (2.0 * np.pi / period)


def shifted(coeffs: np.ndarray, omega: float, lead: float, *, average_over: float = 0.0) -> np.ndarray:
    """Coefficients of s(t + lead), each harmonic scaled by sinc(k ω h/2) when ``average_over`` = h > 0.

    With lead = h/2 and average_over = h this is the mean of s over [t, t + h]: what a zero-order hold should
    apply over the interval so that its integral matches the continuous input's.
    """
    c = np.atleast_2d(coeffs).copy()
    for k in range(1, (c.shape[1] - 1) // 2 + 1):
        a, b = c[:, 2 * k - 1].copy(), c[:, 2 * k].copy()
        ph = k * omega * lead
        g = 1.0
        if average_over > 0.0:
            x = 0.5 * k * omega * average_over
            g = math.sin(x) / x
        c[:, 2 * k - 1] = g * (a * math.cos(ph) + b * math.sin(ph))
        c[:, 2 * k] = g * (b * math.cos(ph) - a * math.sin(ph))
    return c


def fundamental(exprs: dict[str, sp.Expr], t: sp.Symbol, *, max_harmonics: int) -> tuple[float, int]:
    """(ω, highest harmonic) of references that are sums of products of sines and cosines of ω_i t + φ_i.

    Refuses a reference with no time dependence, one that depends on time other than through sines and cosines
    of linear arguments (not periodic), and frequencies with no common fundamental within ``max_harmonics``.
    """
    freqs: list[float] = []
    for name, e in exprs.items():
        e = sp.sympify(e)
        rep: dict[sp.Basic, sp.Basic] = {}
        for f in e.atoms(sp.sin, sp.cos):
            arg = sp.expand(f.args[0])
            if t not in arg.free_symbols:
                continue
            poly = sp.Poly(arg, t) if arg.is_polynomial(t) else None
            if poly is None or poly.degree() != 1 or poly.coeffs()[0].free_symbols:
                raise InversionError(f"the reference of {name}, {sp.sstr(e)}, is not periodic in {t}: the argument "
                                     f"{sp.sstr(arg)} is not linear in {t}; declare a sum of sines and cosines of "
                                     "c·t + φ, or drop the controller option 'feedforward'")
            freqs.append(abs(float(poly.coeffs()[0])))
            rep[f] = sp.Dummy()
        rest = e.xreplace(rep)
        if t in rest.free_symbols:
            raise InversionError(f"the reference of {name}, {sp.sstr(e)}, is not periodic in {t} (it depends on {t} "
                                 "outside sines and cosines); declare a periodic reference, or drop the controller "
                                 "option 'feedforward'")
    freqs = [w for w in freqs if w > 0.0]
    if not freqs:
        raise InversionError("the reference does not depend on time, so it has no period; a constant reference "
                             "needs no feed-forward (law 46 holds it): drop the controller option 'feedforward'")
    w_min = min(freqs)
    den = 1
    for w in freqs:
        fr = Fraction(w / w_min).limit_denominator(MAX_RATIO_DENOMINATOR)
        if abs(float(fr) - w / w_min) > 1e-9 * (w / w_min):
            raise InversionError(f"the reference's frequencies {sorted(set(freqs))} rad/s have no common period "
                                 f"(ratio {w / w_min:.12g} is not a fraction with denominator <= "
                                 f"{MAX_RATIO_DENOMINATOR}); use commensurate frequencies")
        den = den * fr.denominator // math.gcd(den, fr.denominator)
    omega = w_min / den
    highest = max(round(w / omega) for w in freqs)
    # Products of sines and cosines reach higher harmonics than their arguments: measure the content.
    M = 8 * max(highest, max_harmonics) + 1
    tt = np.arange(M) * (2 * math.pi / omega) / M
    for e in exprs.values():
        vals = np.broadcast_to(np.asarray(sp.lambdify([t], e, modules="numpy")(tt), dtype=float), tt.shape)
        F = np.abs(np.fft.rfft(vals)) / M
        big = np.nonzero(F[1:] > 1e-12 * max(float(np.max(F)), 1e-300))[0]
        if big.size:
            highest = max(highest, int(big[-1]) + 1)
    if highest > max_harmonics:
        raise InversionError(f"the reference's period {2 * math.pi / omega:.6g} s needs harmonic {highest} of "
                             f"{omega:.6g} rad/s, beyond feedforward_max_harmonics = {max_harmonics}: the solver "
                             "cannot resolve it; raise that option or use commensurate frequencies with a shorter "
                             "common period")
    return omega, highest
