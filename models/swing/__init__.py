"""Swing pumped through entrainment (seed 000, Kajiwara et al.): a point mass on a rod of time-varying length.

Coordinates q = [θ, l] (Fig. 1): θ the angle from the downward vertical, l the distance from the pivot to the
mass. The rod length is driven by a hobby servo (§5.1) that exerts the radial force f on the mass; the simulation
computes f from the l row of the equations of motion (eq. 4, corrected) given the servo's acceleration. The pivot
has light viscous damping, which the paper does not model.

The controller is the ``oscillator`` kind: the van der Pol equation of eq. 18 driven by the measured θ̇ (the gyro
of §5.1) is the frequency observer, advanced one 20 ms control period per step by Runge–Kutta–Gill (§5.1), and
eq. 31, l = l0 − s γ x ẋ, is the rod-length command (s = +1 pumps, −1 damps). Table 1 gives K, ε and Ω; the
values the paper leaves open are chosen below, each with its reason. The gyro bound (option
``measurement_bound``: a sample beyond it is rejected and the last command held) is 4 × 2√(g/(l0 − stroke)),
four times the swing's rate at the bottom when it just clears the top at the shortest rod (:func:`gyro_bound_source`).

The package's other modules are the paper's own studies, which the later stages call through the plug-ins of
:mod:`.paper` (see :data:`underact.derive.registry.HOOKS`): ``audit`` (the printed equations against
the derivation), ``plant`` (model.json's θ row and energy, numerically), ``eq15`` (eq. 15 measured on the derived
plant), ``entrainment`` (eqs 18–29: the paper's approximations and the simulated Arnold tongue), ``studies``
(both as design.json's ``studies``), ``runs`` (the scenarios of Figs 3a–d, 4a–b, the robustness and start
studies) and ``figures``.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from underact import (
    Choice,
    Controller,
    MechanicalModel,
    OperatingPoint,
    Quantity,
    Scenario,
    ServoActuator,
    Sweep,
    coordinates,
    parameter,
    velocity_of,
)

SOURCE = ("seed 000: H. Kajiwara, Y. Hashimoto, T. Matsuda, T. Tsuchiya, 'Control of Swing Using Entrainment' "
          "(J. Robotics Society of Japan)")

#: The stated initial perturbation from rest [rad] (0.57°): θ = 0 is an equilibrium for any l(t).
THETA0 = 0.01
#: Control period of §5.1 [s] and the plant's RK4 step in simulation [s] (20 steps per period).
CONTROL_PERIOD = 0.02
PLANT_STEP = 0.001
#: The gyro bound (option ``measurement_bound``) as a multiple of the swing's fastest rate just over the top.
GYRO_BOUND_FACTOR = 4.0
#: The largest |θ̇| [rad/s] any sample of the shipped scenarios and studies has (b_pump 30.99, gyro_noise 30.89 as
#: measured, the disturbance study 31.04), rounded up: what the bound is checked against (tests/test_swing_codegen).
LARGEST_SIMULATED_THETA_DOT = 31.1


def over_the_top_rate(g: float, l0: float, stroke: float) -> float:
    """θ̇ [rad/s] at the bottom of a swing that just clears the top at the shortest rod l0 − stroke: 2√(g/l).

    Energy from rest at θ = π to θ = 0 at fixed l: ½ m l² θ̇² = 2 m g l; the shortest rod gives the largest rate.
    """
    return 2.0 * math.sqrt(g / (l0 - stroke))


def gyro_bound_source(g: float, l0: float, stroke: float) -> str:
    """The justification of ``measurement_bound``, with its numbers computed from the parameters."""
    w = over_the_top_rate(g, l0, stroke)
    b = GYRO_BOUND_FACTOR * w
    top = LARGEST_SIMULATED_THETA_DOT
    return (f"a gyro sample with |θ̇| above it is rejected as physically impossible (a spike, a saturated or "
            f"disconnected sensor). {GYRO_BOUND_FACTOR:g} × 2√(g/(l0 − stroke)) = {GYRO_BOUND_FACTOR:g} × "
            f"2√({g:g}/{l0 - stroke:g}) = {GYRO_BOUND_FACTOR:g} × {w:.2f} = {b:.1f} rad/s: 2√(g/l) is θ̇ at the "
            f"bottom of a swing that just clears the top at rod length l (½ m l² θ̇² = 2 m g l), largest at the "
            f"shortest rod; pumping adds energy revolution after revolution, and the shipped runs reach "
            f"at most {top:g} rad/s ({top / w:.2f} × it: b_pump, gyro_noise with its noise and bias, the "
            f"disturbance study), so the bound is {b / top:.1f} × the largest sample they take; it also rejects "
            f"the single 100 rad/s spike that used to leave eq. 18 NaN")


OPTION_SOURCES = {
    "K": "Table 1: input gain of eq. 18 (drive K θ̇)",
    "eps": "Table 1: ε of eq. 18 (ẋ² enters dimensionless with ẋ in rad/s units)",
    "Omega": "Table 1 (printed ω_k): natural frequency of eq. 18; √(g/l0) = 9.9045 rad/s for the l0 below",
    "observe.theta_dot": "§5.1: the piezo gyro measures θ̇, the input of eq. 18",
    "gamma": "eq. 31's gain. Free (unforced) eq. 18 oscillates with ẋ amplitude 2/√3, x amplitude 0.117, at Ω, so "
             "at rest x ẋ swings ±0.068 and l ± 2.0 mm: enough to start; locked at a₁ ≈ 1 rad the cubic of eq. 24 "
             "gives β ≈ 0.44, β²ω/2 ≈ 0.95, γβ²ω/2 ≈ 28 mm > stroke, so large swings are pumped by a full-stroke "
             "square wave. A trade-off measured on the C simulation (γ = 0.025/0.03/0.04/0.05/0.06): over the top "
             "after 24.6/20.8/17.0/15.1/14.4 s, damping (s = −1, from 120°) residual 1.2/1.8/5.4/8.3/13.8°: a larger "
             "γ saturates the servo's rate limit also at small swings, and the lag it adds stalls the damping",
    "x0": "the oscillator's initial state x(0) = 0.01, ẋ(0) = 0: eq. 18 self-excites from it (§4.2), so the "
          "weight moves although the swing is at rest",
    "x_dot0": "see x0",
    "open_loop_frequency_hz": "scenario (a): twice the small-amplitude frequency √(g/l0)/(2π) = 1.5764 Hz (the "
                              "paper pumped at 2.5 Hz for its robot)",
    "open_loop_amplitude": "scenario (a): half the stroke, so the servo follows without saturating",
}


def _scenarios(theta: sp.Symbol, omega: float, servo: ServoActuator) -> tuple[Scenario, ...]:
    th_d = velocity_of(theta)
    wn, rate = servo.natural_frequency, servo.rate_limit

    def robust(name: str, why: str, **kw: Any) -> Scenario:
        return Scenario(name=f"f_{name}", initial={theta: THETA0}, duration=60.0, step=PLANT_STEP, law="PUMP",
                        description=f"robustness (not in the paper): {why}, pumping from θ(0) = 0.01 rad", **kw)

    # The first is the one run by default (and recorded for the firmware replay): pumping from rest.
    return (
        Scenario(name="b_pump", initial={theta: THETA0}, duration=40.0, step=PLANT_STEP, law="PUMP",
                 description="Figs 3b–d: entrainment pumping (s = +1) from θ(0) = 0.01 rad at rest"),
        Scenario(name="a_open", initial={theta: math.radians(5.0)}, duration=40.0, step=PLANT_STEP, law="OPEN_LOOP",
                 description="Fig. 3a: open-loop pumping at twice the small-amplitude frequency, from 5°"),
        Scenario(name="d_damp", initial={theta: math.radians(120.0)}, duration=30.0, step=PLANT_STEP, law="DAMP",
                 description="Fig. 4a: damping (s = −1) from 120° at rest"),
        robust("Omega_minus20", "Ω of eq. 18 20 % below Table 1's", controller_options={"Omega": 0.8 * omega}),
        robust("Omega_minus10", "Ω 10 % below", controller_options={"Omega": 0.9 * omega}),
        robust("Omega_plus10", "Ω 10 % above", controller_options={"Omega": 1.1 * omega}),
        robust("Omega_plus20", "Ω 20 % above", controller_options={"Omega": 1.2 * omega}),
        robust("gyro_noise", "gyro noise 0.05 rad/s (white, per sample) and bias 0.02 rad/s",
               measurement_noise={th_d: 0.05}, measurement_bias={th_d: 0.02}, seed=2026),
        robust("slow_servo", "a servo of half the natural frequency and half the rate limit",
               parameter_overrides={wn.symbol: float(wn.value) / 2, rate.symbol: float(rate.value) / 2}),
    )


#: The locking sweep's grid: the observer's Ω over 0.6–1.4 × Table 1's, and the swing's initial amplitude [rad].
LOCKING_OMEGA_FACTORS = tuple(round(0.6 + 0.05 * i, 2) for i in range(17))
LOCKING_AMPLITUDES = (0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 2.5)


def _locking_sweep(theta: sp.Symbol) -> Sweep:
    """Entrainment of the observer by the free swing over Ω mismatch × amplitude (the weight held at l0)."""
    return Sweep(
        name="locking",
        controller_options={"Omega": Choice(LOCKING_OMEGA_FACTORS, relative=True),
                            "open_loop_amplitude": Choice((0.0,))},
        initial={theta: Choice(LOCKING_AMPLITUDES)}, runs=None, scenario="b_pump", law="OPEN_LOOP", duration=20.0,
        units={"theta": "rad", "theta_dot": "rad/s", "l": "m"},
        description="eq. 18 driven by the gyro's θ̇ of the freely swinging, lightly damped pendulum (law OPEN_LOOP "
                    "with zero amplitude: the weight stays at l0), 20 s from rest at each amplitude, the observer's "
                    "Ω from 0.6 to 1.4 × Table 1's; locked when the observer's x keeps the swing's frequency over "
                    "the last 10 s (the model's sweep_metrics plug-in), drawn over eq. 27 with β of eq. 24",
    )


def model() -> MechanicalModel:
    """The swing of seed 000 §2 (eqs 1–4) with its servo (§5.1) and the entrainment controller (§4, Table 1)."""
    m_value, g_value, l0_value, stroke_value = 0.2, 9.81, 0.1, 0.01
    m = parameter("m", m_value, "kg", "mass of the weight (a point mass)",
                  "not given; a weight a hobby servo moves (§5.1): holding it takes m g = 1.96 N, a full "
                  "revolution (Fig. 3(b)) about 5 m g = 9.8 N at the bottom, 0.2 N m on a 2 cm servo horn, within "
                  "a standard servo's ~0.3 N m")
    g = parameter("g", g_value, "m/s^2", "gravitational acceleration", "standard value (the paper gives none)")
    l0 = parameter("l0", l0_value, "m", "mean rod length l_0 (eq. 8)",
                   "not given; √(g/l0) = √(9.81/0.1) = 9.905 rad/s ≈ 9.9 rad/s, the oscillator frequency of "
                   "Table 1, which §4.1 (after eq. 28) sets close to the swing's small-amplitude frequency")
    c_theta = parameter("c_theta", 2.0e-4, "N m s/rad", "viscous damping at the pivot",
                        "not in the paper (eq. 3 is undamped); light damping: ζ = c/(2 m l0² √(g/l0)) = "
                        "2.0e-4/(2·0.2·0.1²·9.905) = 0.0050 at l = l0, an amplitude time constant "
                        "1/(ζ√(g/l0)) ≈ 20 s")
    params = (m, g, l0, c_theta)
    mm, gg = m.symbol, g.symbol

    q, qd = coordinates("theta l")
    theta, l = q
    # The mass in Fig. 1's frame (x right, y up, pivot at the origin); T and V follow from it (eqs 1, 2).
    p = sp.Matrix([l * sp.sin(theta), -l * sp.cos(theta)])
    v = p.jacobian(sp.Matrix(q)) * sp.Matrix(qd)
    T = sp.factor_terms(sp.trigsimp(sp.expand(mm * v.dot(v) / 2)))
    V = mm * gg * p[1]

    f = sp.Symbol("f", real=True)
    theta_dot = velocity_of(theta)
    servo = ServoActuator(
        coordinate=l, input=f,
        natural_frequency=parameter("servo_wn", 2 * math.pi * 10.0, "rad/s", "servo natural frequency",
                                    "hobby servo (§5.1), second-order lag, 10 Hz natural frequency: phase lag "
                                    "2·atan(2ω0/ωn) ≈ 35° at the pumping frequency 2ω0"),
        damping=parameter("servo_zeta", 1.0, "1", "servo damping ratio",
                          "critically damped: the response to a clipped command stays in the stroke "
                          "(non-negative impulse response)"),
        rate_limit=parameter("servo_rate", 0.35, "m/s", "rate limit of the servo's set point",
                             "0.06 s/60° on a 20 mm horn (a fast digital servo) = 0.35 m/s; full-stroke pumping at "
                             "2ω0 needs 0.40 m/s peak, so the limit is active at large swings"),
        stroke=parameter("stroke", stroke_value, "m", "half-stroke of the weight about l0",
                         "l ∈ [l0 − 10 mm, l0 + 10 mm] (δ/l0 = 0.1, the small-δ assumption of eq. 8 still roughly "
                         "holds); a 20 mm servo horn's ±30°"),
        description="the hobby servo of §5.1 moving the weight along the rod; f is what it exerts (eq. 4)",
    )
    omega_table = 9.9
    f0 = math.sqrt(g_value / l0_value) / (2 * math.pi)
    controller = Controller(
        kind="oscillator", sample_times=(CONTROL_PERIOD,),
        options={"K": 8.0, "eps": 1.3, "Omega": omega_table, "gamma": 0.03, "observe.theta_dot": 1.0,
                 "x0": 0.01, "x_dot0": 0.0, "open_loop_frequency_hz": 2 * f0, "open_loop_amplitude": 0.005,
                 "measurement_bound": GYRO_BOUND_FACTOR * over_the_top_rate(g_value, l0_value, stroke_value)},
        source="; ".join(f"{k}: {v}" for k, v in (OPTION_SOURCES | {
            "measurement_bound": gyro_bound_source(g_value, l0_value, stroke_value)}).items())
        + "; sample time: §5.1's 20 ms control period, eq. 18 advanced one period per step by RK-Gill with θ̇ held",
    )
    return MechanicalModel(
        name="swing", title="Swing pumped through entrainment",
        source=SOURCE, parameters=params, q=q, qd=qd, kinetic=T, potential=V, inputs=(f,),
        B=sp.Matrix([[0], [1]]),  # f acts along the rod, on l (eq. 4)
        dissipation=sp.Matrix([-c_theta.symbol * theta_dot, 0]),
        outputs={"theta": theta, "theta_dot": theta_dot, "l": l},  # the piezo gyro measures θ̇ (§5.1)
        quantities={"theta": Quantity("rad", "swing angle from the downward vertical"),
                    "l": Quantity("m", "distance of the weight from the pivot"),
                    "f": Quantity("N", "radial force on the weight, positive outward (eq. 4)")},
        operating_point=OperatingPoint(
            state={theta: 0, l: l0.symbol, theta_dot: 0, velocity_of(l): 0},
            inputs={f: -mm * gg},  # the rod pulls the mass up with m g at rest
        ),
        controller=controller,
        scenarios=_scenarios(theta, omega_table, servo),
        sweeps=(_locking_sweep(theta),),
        actuators=(servo,),
        notes=(
            "f is the radial force on the mass, positive outward (increasing l); at rest at l = l0 it is −m g. "
            "The paper imposes l(t) (eqs 8, 16, 31); here the servo drives l and the simulation computes the f it "
            "takes from the l row of the equations of motion (eq. 4 corrected).",
            "The rod is massless and the weight a point mass, as in the paper; the servo's inertia and the "
            "slight tilt of the weight's track (§5.1) are not modelled: on a massless rod a tilted track cannot "
            "exert a torque about the frictionless pivot, so the swing starts from a stated θ(0) = 0.01 rad.",
            "The paper gives no m, l0 or damping: l0 = 0.1 m makes √(g/l0) = 9.905 rad/s match Table 1's 9.9; "
            "m = 0.2 kg is a servo-driven weight (m cancels from the θ equation and only scales f); "
            "c_theta = 2.0e-4 N m s/rad gives a damping ratio of 0.005 at l0.",
            "No control variables: x_c = q and S = I; outputs θ, θ̇ (the gyro of §5.1) and l.",
        ),
    )
