"""The swing controller's design values (seed 000 Table 1 and §5.1) and the values the paper leaves open.

Every number the generated C uses as a default comes from here through design.json; each carries its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Choice:
    """One design value: number, unit, and where it comes from."""

    value: float
    unit: str
    reason: str


def choices(*, l0: float, g: float) -> dict[str, Choice]:
    """The design values; ``l0`` and ``g`` are the derived plant's (model.json)."""
    w0 = math.sqrt(g / l0)
    f0 = w0 / (2 * math.pi)
    return {
        "K": Choice(8.0, "1/s", "Table 1: input gain of eq. 18 (drive K θ̇)"),
        "eps": Choice(1.3, "s", "Table 1: ε of eq. 18 (ẋ² enters dimensionless with ẋ in rad/s units)"),
        "Omega": Choice(9.9, "rad/s", "Table 1 (printed ω_k): natural frequency of eq. 18; model.json's "
                        f"√(g/l0) = {w0:.4f} rad/s"),
        "control_period": Choice(0.02, "s", "§5.1: 20 ms control period; eq. 18 advanced one period per step "
                                 "with RK-Gill, θ̇ held over the period (zero-order hold)"),
        "gamma": Choice(0.03, "m s", "eq. 31's gain. Free (unforced) eq. 18 oscillates with ẋ amplitude 2/√3, "
                        "x amplitude 0.117, at Ω, so at rest x ẋ swings ±0.068 and l ± 2.0 mm: enough to start; "
                        "locked at a₁ ≈ 1 rad the cubic of eq. 24 gives β ≈ 0.44, β²ω/2 ≈ 0.95, γβ²ω/2 ≈ 28 mm > "
                        "stroke, so large swings are pumped by a full-stroke square wave. A trade-off measured on "
                        "the C simulation (γ = 0.025/0.03/0.04/0.05/0.06): over the top after 24.6/20.8/17.0/15.1/"
                        "14.4 s, damping (s = −1, from 120°) residual 1.2/1.8/5.4/8.3/13.8°: a larger γ saturates "
                        "the servo's rate limit also at small swings, and the lag it adds stalls the damping"),
        "stroke": Choice(0.01, "m", "half-stroke of the weight, l ∈ [l0 − 10 mm, l0 + 10 mm] (δ/l0 = 0.1, the "
                         "small-δ assumption of eq. 8 still roughly holds); a 20 mm servo horn's ±30°"),
        "servo_wn": Choice(2 * math.pi * 10.0, "rad/s", "hobby servo, second-order lag, 10 Hz natural frequency "
                           "(critically damped): phase lag 2·atan(2ω0/ωn) ≈ 35° at the pumping frequency 2ω0"),
        "servo_zeta": Choice(1.0, "1", "critically damped: the response to a clipped command stays in the stroke "
                             "(non-negative impulse response)"),
        "servo_rate": Choice(0.35, "m/s", "rate limit on the servo's internal set point: 0.06 s/60° on a 20 mm "
                             "horn (a fast digital servo) = 0.35 m/s; full-stroke pumping at 2ω0 needs 0.40 m/s "
                             "peak, so the limit is active at large swings"),
        "plant_step": Choice(0.001, "s", "RK4 step of the plant in simulation: 20 steps per control period"),
        "tilt_deg": Choice(0.0, "deg", "§5.1's tilted track is not used: on model.json's massless rod a tilt cannot "
                           "exert a torque about the frictionless pivot (the rod carries no moment), so the start is a "
                           "stated perturbation θ(0) = 0.01 rad instead. The C keeps tan τ for a first-order model "
                           "(tangential force f tan τ, torque l f tan τ): its equilibrium is θ = −τ, so from θ = 0 it "
                           "starts exactly like θ(0) = τ, but it is not conservative — during revolutions its torque "
                           "≈ −m l² θ̇² tan τ spins the swing up without bound (diverges for tan τ ≥ 0.01)"),
        "open_loop_freq": Choice(2 * f0, "Hz", f"scenario (a): twice the small-amplitude frequency "
                                 f"{f0:.4f} Hz of model.json's l0 (the paper pumped at 2.5 Hz for its robot)"),
        "open_loop_delta": Choice(0.005, "m", "scenario (a): half the stroke, so the servo follows without "
                                  "saturating"),
    }
