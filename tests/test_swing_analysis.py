"""The swing's analysis (seed 000): eq. 15 on the derived plant, harmonic balance of eqs 18–29, and the oscillator
kind's design of it (synth.oscillator)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from underact.derive import registry
from underact.derive.spec import Controller
from underact.kinds.oscillator import design as kind
from underact.synth.errors import SynthError
from underact.synth.load import PlantModel, load
from underact.synth.oscillator import harmonic

entrainment = registry.submodule("swing", "entrainment")
eq15 = registry.submodule("swing", "eq15")
_plant = registry.submodule("swing", "plant")
SwingPlant, swing_plant = _plant.SwingPlant, _plant.swing_plant  # type: ignore[union-attr]

ROOT = Path(__file__).resolve().parent.parent
OSC = harmonic.Oscillator(K=8.0, eps=1.3, Omega=9.9)


@pytest.fixture(scope="module")
def model_plant() -> PlantModel:
    return load(ROOT / "generated" / "swing" / "model.json", "swing")


@pytest.fixture(scope="module")
def plant(model_plant: PlantModel) -> SwingPlant:
    return swing_plant(model_plant)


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
    assert all(entrainment.audit_eqs_22_25().values())


def test_lock_boundary_closed_form_at_resonance() -> None:
    """K_lock(ω = Ω) = ε/(√6 ω a₁) from eq. 24 at β² = 2/(3ω²)."""
    a1 = 0.05
    assert harmonic.k_lock(OSC, OSC.Omega, a1) == pytest.approx(OSC.eps / (math.sqrt(6) * OSC.Omega * a1))
    beta = harmonic.beta_locked(OSC, OSC.Omega, a1 * 2)
    assert beta ** 2 * (OSC.eps * (1 - 0.75 * beta ** 2 * OSC.Omega ** 2)) ** 2 == pytest.approx((OSC.K * 0.1) ** 2)
    assert harmonic.psi_exact(OSC, OSC.Omega, a1) == pytest.approx(math.pi / 2)
    assert entrainment.k_lock_eq28(OSC, OSC.Omega, a1) == 0.0  # eq. 28 predicts locking for any K at resonance


def test_simulated_locking_and_phase_agree_with_harmonic_balance() -> None:
    """Points well inside and outside the predicted tongue; the locked phase against eq. 21 with eq. 24."""
    ratios, gains = (0.7, 0.95, 1.3), (2.0, 12.0)
    locked, psi = entrainment.simulate_grid(OSC, ratios, gains, 0.05)
    for i, k in enumerate(gains):
        for j, r in enumerate(ratios):
            kl = harmonic.k_lock(OSC, r * OSC.Omega, 0.05)
            if k > 1.3 * kl or k < 0.7 * kl:
                assert bool(locked[i, j]) == (k > kl), (k, r, kl)
    assert locked[1, 1]
    osc12 = harmonic.Oscillator(K=12.0, eps=OSC.eps, Omega=OSC.Omega)
    assert float(psi[1, 1]) == pytest.approx(harmonic.psi_exact(osc12, 0.95 * OSC.Omega, 0.05), abs=0.1)


def test_gill_step_is_fourth_order_and_exact_for_constant_input() -> None:
    free = harmonic.Oscillator(K=0.0, eps=0.0, Omega=9.9)
    errs = []
    for n in (200, 400, 800):
        z = (1.0, 0.0)
        for _ in range(n):
            z = harmonic.gill_step(free, z, 0.0, 2.0 / n)
        errs.append(math.hypot(z[0] - math.cos(9.9 * 2.0), z[1] + 9.9 * math.sin(9.9 * 2.0)))
    assert 15.0 < errs[0] / errs[1] < 17.0 and 15.5 < errs[1] / errs[2] < 16.5, errs
    # |R(iΩh)| of the stability function is the per-step amplitude change of the free linear oscillator
    h = 0.02
    z = harmonic.gill_step(free, (1.0, 0.0), 0.0, h)
    r = harmonic.rk4_stability(complex(0.0, 9.9 * h))
    assert math.hypot(z[0], z[1] / 9.9) == pytest.approx(abs(r), rel=1e-12)


def test_oscillator_design_values(model_plant: PlantModel) -> None:
    """The generic design: declared options, the plant's mode, the command's limits, the predictions' anchors."""
    doc = kind.design(model_plant)
    p = model_plant.parameters
    c = doc["controller"]
    assert doc["kind"] == "oscillator" and doc["defaults"] == []
    assert [n for n, _ in c["laws"]] == ["PUMP", "DAMP"]  # the open loop is the simulation driver's
    assert (c["observer"]["K"], c["observer"]["eps"], c["observer"]["Omega"]) == (8.0, 1.3, 9.9)  # Table 1
    assert c["observer"]["observe"] == {"theta_dot": 1.0} and c["sample_times"] == [0.02]
    assert c["command"]["limits"] == [p["l0"] - 0.01, p["l0"] + 0.01] and c["command"]["center"] == p["l0"]
    (mode,) = doc["modes"]
    w0 = math.sqrt(p["g"] / p["l0"])
    assert mode["omega_n"] == pytest.approx(w0, rel=1e-11)
    assert mode["zeta"] == pytest.approx(p["c_theta"] / (2 * p["m"] * p["l0"] ** 2 * w0), rel=1e-10)
    fo = doc["predictions"]["free_oscillation"]
    assert fo["x_dot_amplitude"] == pytest.approx(2 / math.sqrt(3)) and fo["command_amplitude"] == pytest.approx(
        0.03 * 2 / (3 * 9.9), rel=1e-10)  # γ·(2/(√3Ω))·(2/√3)/2: l ± 2.0 mm at rest (the γ choice)
    big = doc["predictions"]["modes"][0]["amplitudes"][-2]  # a₁ = 1 rad: β ≈ 0.45, γβ²ω/2 ≈ 30 mm > stroke
    assert big["a1"] == 1.0 and big["locked"] and big["saturates_stroke"]
    assert dict(c["integrator"]["coefficients"]) == dict(harmonic.GILL)


def test_oscillator_defaults_and_refusals(model_plant: PlantModel) -> None:
    bare = dataclasses.replace(model_plant, controller=Controller(kind="oscillator", sample_times=(0.01,)))
    doc = kind.design(bare)
    o = doc["controller"]["options"]
    assert o["Omega"] == doc["modes"][0]["omega_n"] and o["observe.theta_dot"] == 1.0 and o["K"] == 8.0
    assert o["open_loop_amplitude"] == 0.005 and "Omega = the first mode's natural frequency" in doc["defaults"]
    with pytest.raises(SynthError, match="one servoed coordinate"):
        kind.design(dataclasses.replace(model_plant, actuators=()))
    with pytest.raises(SynthError, match="observe.psi"):
        kind.design(dataclasses.replace(model_plant, controller=Controller(kind="oscillator",
                                                                          options={"observe.psi": 1.0})))
