"""The swing's analysis (seed 000, issue 5): eq. 15 on the derived plant, harmonic balance of eqs 18–29."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from synth.oscillator import entrain, eq15
from synth.oscillator.plant import SwingPlant, load_plant

ROOT = Path(__file__).resolve().parent.parent
OSC = entrain.Oscillator(K=8.0, eps=1.3, Omega=9.9)


@pytest.fixture(scope="module")
def plant() -> SwingPlant:
    return load_plant(ROOT / "generated" / "swing" / "model.json")


def test_fourier_closed_form_matches_fft(plant: SwingPlant) -> None:
    for deg in (10.0, 120.0):
        b1, c2 = eq15.fourier_c2(math.radians(deg))
        nb1, nc2 = eq15.fourier_numeric(plant, math.radians(deg))
        assert b1 == pytest.approx(nb1, rel=1e-10) and c2 == pytest.approx(nc2, rel=1e-10)


def test_eq15_exact_form_and_second_order_residual(plant: SwingPlant) -> None:
    """measured/exact → 1 with a residual O(δ): halving δ halves it; printed eq. 15 is off by (1 − q)/(1 + q)."""
    th = math.radians(60.0)
    b1, c2 = eq15.fourier_c2(th)
    w = 2 * math.pi / eq15.period(plant, th)
    res = []
    for d in (1e-4, 5e-5):
        meas = eq15.measure(plant, th, 0.0, delta_over_l0=d)
        exact = 6 * plant.m * plant.g * d * plant.l0 * w * c2
        res.append(meas / exact - 1)
    assert abs(res[0]) < 2e-3 and 1.8 < res[0] / res[1] < 2.2
    assert 2 * c2 / (b1 * b1) == pytest.approx(0.9651, rel=2e-3)  # exact/printed at 60° (= (1 − q)/(1 + q))


def test_eq15_sign_flips_with_eq11_origin(plant: SwingPlant) -> None:
    th = math.radians(30.0)
    a = eq15.measure(plant, th, 0.0)
    b = eq15.measure(plant, th, 0.0, origin_turning_point=False)
    assert a > 0 and b / a == pytest.approx(-1.0, abs=5e-3)


def test_harmonic_balance_audit() -> None:
    assert all(entrain.audit_eqs_22_25().values())


def test_lock_boundary_closed_form_at_resonance() -> None:
    """K_lock(ω = Ω) = ε/(√6 ω a₁) from eq. 24 at β² = 2/(3ω²)."""
    a1 = 0.05
    assert entrain.k_lock(OSC, OSC.Omega, a1) == pytest.approx(OSC.eps / (math.sqrt(6) * OSC.Omega * a1))
    beta = entrain.beta_locked(OSC, OSC.Omega, a1 * 2)
    assert beta ** 2 * (OSC.eps * (1 - 0.75 * beta ** 2 * OSC.Omega ** 2)) ** 2 == pytest.approx((OSC.K * 0.1) ** 2)
    assert entrain.psi_exact(OSC, OSC.Omega, a1) == pytest.approx(math.pi / 2)


def test_simulated_locking_and_phase_agree_with_harmonic_balance() -> None:
    """Points well inside and outside the predicted tongue; the locked phase against eq. 21 with eq. 24."""
    ratios, gains = (0.7, 0.95, 1.3), (2.0, 12.0)
    locked, psi = entrain.simulate_grid(OSC, ratios, gains, 0.05)
    for i, k in enumerate(gains):
        for j, r in enumerate(ratios):
            kl = entrain.k_lock(OSC, r * OSC.Omega, 0.05)
            if k > 1.3 * kl or k < 0.7 * kl:
                assert bool(locked[i, j]) == (k > kl), (k, r, kl)
    assert locked[1, 1]
    osc12 = entrain.Oscillator(K=12.0, eps=OSC.eps, Omega=OSC.Omega)
    assert float(psi[1, 1]) == pytest.approx(entrain.psi_exact(osc12, 0.95 * OSC.Omega, 0.05), abs=0.1)
