"""The swing of seed 000: derived equations against closed forms and numerics, its paper audit, and its declarations
(controller, servo actuator, scenarios) through model.json and derive's checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.special import ellipj, ellipk, ellipkm1

from underact.derive import audit, registry, spec_check, spec_json
from underact.derive.engine import DerivedModel, derive
from underact.derive.errors import ModelError
from underact.derive.model import MechanicalModel, PaperEquation, acceleration_of, parameter
from underact.derive.serialise import to_json
from underact.derive.spec import Impulse

swing_audit = registry.submodule("swing", "audit")


@pytest.fixture(scope="module")
def model() -> MechanicalModel:
    return registry.load("swing")


@pytest.fixture(scope="module")
def d(model: MechanicalModel) -> DerivedModel:
    return derive(model)


@pytest.fixture(scope="module")
def rows(d: DerivedModel) -> dict[str, audit.AuditRow]:
    return {r.label: r for r in audit.run(d)}


def _entry(model: MechanicalModel, prefix: str) -> PaperEquation:
    (e,) = [e for e in model.audit if e.label.startswith(prefix)]
    return e


def _syms(model: MechanicalModel, names: str) -> list[sp.Symbol]:
    return [model.symbol(s) for s in names.split()]


def _zero(e: sp.Basic) -> bool:
    return all(sp.simplify(x) == 0 for x in sp.Matrix([e]))


def test_equations_of_motion_match_hand_derivation(model: MechanicalModel, d: DerivedModel) -> None:
    m, g, c, theta, l, th_d, l_d, f = _syms(model, "m g c_theta theta l theta_dot l_dot f")
    # T = ½ m (l̇² + l² θ̇²), V = −m g l cos θ, worked by hand from Fig. 1.
    assert _zero(d.M - sp.Matrix([[m * l**2, 0], [0, m]]))
    assert _zero(d.h - sp.Matrix([2 * m * l * l_d * th_d, -m * l * th_d**2]))
    assert _zero(d.F_g - sp.Matrix([m * g * l * sp.sin(theta), -m * g * sp.cos(theta)]))
    assert _zero(d.Q - sp.Matrix([-c * th_d, 0]))
    assert _zero(d.B - sp.Matrix([0, 1]))
    assert sp.simplify(d.energy - (m * (l_d**2 + l**2 * th_d**2) / 2 - m * g * l * sp.cos(theta))) == 0
    expected = sp.Matrix([-(2 * l_d * th_d) / l - g * sp.sin(theta) / l - c * th_d / (m * l**2),
                          l * th_d**2 + g * sp.cos(theta) + f / m])
    assert _zero(d.xc_ddot - expected)


def test_power_balance(model: MechanicalModel, d: DerivedModel) -> None:
    """dE/dt along the derived dynamics is the actuator's power f l̇ minus the pivot's dissipation c θ̇²."""
    c, th_d, l_d, f = _syms(model, "c_theta theta_dot l_dot f")
    rate = sum((d.energy.diff(q) * v + d.energy.diff(v) * a for q, v, a in zip(d.x, d.xd, d.xc_ddot, strict=True)),
               sp.Integer(0))
    assert sp.simplify(rate - (f * l_d - c * th_d**2)) == 0


def test_energy_conserved_unforced_undamped(model: MechanicalModel, d: DerivedModel) -> None:
    # f = 0 and c_theta = 0. Honest caveat: with no radial force the rod holds nothing, so the weight is a free
    # particle under gravity written in polar coordinates; from this state (below the pivot, moving
    # tangentially) its distance from the pivot grows monotonically (to ~120 m in 5 s), l never reaches 0, and E
    # is still exactly conserved, which exercises every Coriolis, centripetal and gravity term.
    values = model.parameter_values() | {model.symbol("c_theta"): 0.0}
    X = [*d.x, *d.xd]
    acc = sp.lambdify(X, d.xc_ddot.subs(values).subs(model.symbol("f"), 0), "numpy")
    energy = sp.lambdify(X, d.energy_c.subs(values), "numpy")
    x0 = np.array([0.5, 0.1, 1.0, 0.0])

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:], np.ravel(acc(*x))])

    sol = solve_ivp(rhs, (0.0, 5.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, 5, 501))
    assert sol.success
    assert sol.y[1].min() > 0
    e = energy(*sol.y)
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-9


def test_linearisation_matches_finite_differences(model: MechanicalModel, d: DerivedModel) -> None:
    lin = d.linearisation
    assert lin is not None
    values = model.parameter_values()
    X, u = [*d.x, *d.xd], list(d.u)
    acc = sp.lambdify([X, u], d.xc_ddot.subs(values), "numpy")

    def rhs(x: np.ndarray, uu: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:], np.ravel(acc(x, uu))])

    x_eq = np.array(lin.x_eq.subs(values), dtype=float).ravel()
    u_eq = np.array(lin.u_eq.subs(values), dtype=float).ravel()
    np.testing.assert_allclose(rhs(x_eq, u_eq), 0.0, atol=1e-12)  # an equilibrium
    h = 1e-6
    A_fd = np.column_stack([(rhs(x_eq + h * e, u_eq) - rhs(x_eq - h * e, u_eq)) / (2 * h) for e in np.eye(4)])
    B_fd = np.column_stack([(rhs(x_eq, u_eq + h * e) - rhs(x_eq, u_eq - h * e)) / (2 * h) for e in np.eye(1)])
    A = np.array(lin.A.subs(values), dtype=float)
    B = np.array(lin.B.subs(values), dtype=float)
    assert np.max(np.abs(A - A_fd)) < 1e-7
    assert np.max(np.abs(B - B_fd)) < 1e-7
    # The anchor: a damped pendulum of frequency √(g/l0) in θ, a double integrator f/m in l.
    g, l0, m, c = (values[model.symbol(s)] for s in ("g", "l0", "m", "c_theta"))
    expected = np.zeros((4, 4))
    expected[0, 2] = expected[1, 3] = 1.0
    expected[2, 0], expected[2, 2] = -g / l0, -c / (m * l0**2)
    np.testing.assert_allclose(A, expected, rtol=1e-15)


EXPECTED_VERDICTS = {
    "eq. 1 ": "differs", "eq. 2 ": "agrees", "eq. 3 ": "agrees", "eq. 4 ": "differs", "eq. 5 ": "differs",
    "eq. 6 ": "differs", "eq. 7 ": "differs", "eq. 9 ": "agrees", "eq. 10 ": "agrees", "eq. 11 ": "agrees",
    "eq. 12 ": "agrees", "eq. 15 ": "differs", "eq. 17 ": "agrees", "eq. 32 ": "agrees", "eq. 35 ": "differs",
    "eq. 36 ": "differs",
}


def test_audit_verdicts(rows: dict[str, audit.AuditRow]) -> None:
    got: dict[str, set[str]] = {}
    for label, r in rows.items():
        got.setdefault(label.split("(")[0], set()).add(r.verdict)
    assert got == {k: {v} for k, v in EXPECTED_VERDICTS.items()}
    assert all(r.note for r in rows.values() if not r.agrees)


@pytest.mark.parametrize(("prefix", "wrong"), [
    ("eq. 11 ", lambda p: 2 * p),  # twice the amplitude
    ("eq. 11 ", lambda p: p.subs(swing_audit.t, 2 * swing_audit.t)),  # twice the frequency
    ("eq. 12 ", lambda p: p * sp.pi / 2),  # 2π√(l0/g) K(k) instead of 4√(l0/g) K(k)
])
def test_custom_comparisons_detect_errors(model: MechanicalModel, d: DerivedModel, prefix: str, wrong) -> None:
    e = _entry(model, prefix)
    assert audit.check(e, d).agrees
    bad = dataclasses.replace(e, printed=wrong(e.printed), note="mutated")
    assert not audit.check(bad, d).agrees


def test_eq36_agrees_once_the_square_of_the_series_is_kept(model: MechanicalModel, d: DerivedModel) -> None:
    A = swing_audit
    e = _entry(model, "eq. 36 ")
    series = sp.Sum(A.b[A.n] * sp.cos(A.n * A.omega * A.t), (A.n, 1, sp.oo))
    squares = sp.Sum(A.b[A.n] ** 2 * sp.cos(A.n * A.omega * A.t) ** 2, (A.n, 1, sp.oo))
    fixed = dataclasses.replace(e, printed=e.printed.subs(squares, series**2))
    assert not audit.check(e, d).agrees
    assert audit.check(fixed, d).agrees


def _pendulum_fourier(theta_max: float, harmonics: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Cosine coefficients of sin(θ/2) and sin²(θ/2) of the exact pendulum with θ(0) = θ_max, and K, nome q."""
    m_ = np.sin(theta_max / 2) ** 2
    K = ellipk(m_)
    q = np.exp(-np.pi * ellipkm1(m_) / K)
    N = 256
    u = 4 * K * np.arange(N) / N  # one period of u = √(g/l0) t
    sn, _, _, _ = ellipj(u + K, m_)  # θ = θ_max at t = 0, the origin of eqs 13-14
    s = np.sqrt(m_) * sn
    coeff = 2 * np.fft.rfft(s).real / N
    coeff2 = 2 * np.fft.rfft(s**2).real / N
    return coeff[: harmonics + 1], coeff2[: harmonics + 1], float(K), float(q)


def test_eq15_closed_forms_and_average(model: MechanicalModel, d: DerivedModel) -> None:
    theta_max = 1.0
    bn, c, K, q = _pendulum_fourier(theta_max, 7)
    assert np.max(np.abs(bn[0::2])) < 1e-14  # sin(θ/2) has odd harmonics only
    assert bn[1] == pytest.approx(2 * np.pi / K * np.sqrt(q) / (1 - q), rel=1e-13)
    assert c[2] == pytest.approx(2 * np.pi**2 * q / (K**2 * (1 - q**2)), rel=1e-12)
    assert c[2] == pytest.approx(bn[1] ** 2 / 2 + sum(bn[i] * bn[i + 2] for i in (1, 3, 5)), rel=1e-12)
    # With eq. 11's origin (θ = 0 at t = 0) the cos 2ωt coefficient of sin²(θ/2), hence ⟨Ė⟩, changes sign.
    u = 4 * K * np.arange(256) / 256
    s2 = np.sin(theta_max / 2) ** 2 * ellipj(u, np.sin(theta_max / 2) ** 2)[0] ** 2
    assert 2 * np.fft.rfft(s2).real[2] / 256 == pytest.approx(-c[2], rel=1e-12)
    # The audit's derived ⟨Ė⟩ (series to n = 5) against 6 m g δ ω c₂ cos φ, and the paper's against it.
    rng = np.random.default_rng(20261213)
    m, g = (model.parameter_values()[model.symbol(s)] for s in ("m", "g"))
    delta, omega, phi = rng.uniform(0.001, 0.01), rng.uniform(5.0, 10.0), rng.uniform(-np.pi, np.pi)
    e15 = _entry(model, "eq. 15 ")
    subs = {swing_audit.b[i]: bn[i] for i in range(1, 6)} | {
        model.symbol("m"): m, model.symbol("g"): g, swing_audit.delta: delta, swing_audit.omega: omega,
        swing_audit.phi: phi}
    derived = float(e15.derived(d).subs(subs))
    printed = float(e15.printed.subs(subs))
    exact = 6 * m * g * delta * omega * c[2] * np.cos(phi)
    assert derived == pytest.approx(exact, rel=1e-8)
    assert derived / printed == pytest.approx((1 - q) / (1 + q), rel=1e-8)


def test_eq36_later_lines_follow_from_the_first(model: MechanicalModel, d: DerivedModel) -> None:
    """The appendix's own algebra after its first line is right: the error is in that line (see the audit)."""
    m, g = model.symbol("m"), model.symbol("g")
    A = swing_audit
    b, n, w, t, ph, dl = A.b, A.n, A.omega, A.t, A.phi, A.delta
    k2 = sp.sin(A.theta_max / 2) ** 2
    pump = sp.cos(2 * w * t + ph)
    line2 = (-8 * m * g * dl * w * k2 * pump
             + 12 * m * g * dl * w * pump * sp.Sum(b[n] ** 2 * sp.cos(n * w * t) ** 2, (n, 1, sp.oo)))
    line3 = (2 * m * g * dl * w * (3 * sp.Sum(b[n] ** 2, (n, 1, sp.oo)) - 4 * k2) * pump
             + 6 * m * g * dl * w * sp.Sum(b[n] ** 2 * sp.cos(2 * n * w * t), (n, 1, sp.oo)) * sp.cos(2 * w * t)
             * sp.cos(ph)
             - 6 * m * g * dl * w * sp.Sum(b[n] ** 2 * sp.cos(2 * n * w * t), (n, 1, sp.oo)) * sp.sin(2 * w * t)
             * sp.sin(ph))
    line1 = _entry(model, "eq. 36 ").printed
    assert A._same_trig_polynomial(d, line1, line2)
    assert A._same_trig_polynomial(d, line1, line3)
    # and their mean is eq. 15 as printed
    assert sp.simplify(A._period_mean(A._truncate(line3)) - _entry(model, "eq. 15 ").printed) == 0


def test_eq7_is_actuator_power_on_solutions(model: MechanicalModel, d: DerivedModel) -> None:
    """The derived eq. 7 equals f l̇ once l̈ is taken from the radial equation (eq. 4, derived)."""
    l, th_d, l_d, f = _syms(model, "l theta_dot l_dot f")
    e7 = _entry(model, "eq. 7 ").derived(d)
    l_dd = d.xc_ddot[1]
    assert sp.simplify(e7.subs(acceleration_of(l), l_dd) - f * l_d) == 0
    assert th_d in e7.free_symbols


def test_declarations_round_trip_through_model_json(model: MechanicalModel, d: DerivedModel) -> None:
    doc = to_json(d, [], inputs={})
    state = {s.name: s for s in (*d.x, *d.xd)}
    (servo,) = spec_json.read_actuators(doc, state)
    assert servo == model.actuators[0]
    assert spec_json.read_scenarios(doc, state) == model.scenarios
    c = spec_json.read_controller(doc, state)
    assert c is not None and c.kind == "oscillator" and c.sample_times == (0.02,)
    assert dict(c.options) == dict(model.controller.options)  # type: ignore[union-attr]
    assert {sc.name for sc in model.scenarios} >= {"a_open", "b_pump", "d_damp", "f_gyro_noise", "f_slow_servo"}
    # optional scenario fields are written only when used
    assert set(doc["scenarios"][0]) == {"name", "initial", "duration", "step", "description", "law"}


def _with(model: MechanicalModel, **kw: object) -> MechanicalModel:
    return dataclasses.replace(model, **kw)  # type: ignore[arg-type]


def test_actuator_checks(model: MechanicalModel, d: DerivedModel) -> None:
    spec_check.check(d)
    servo = model.actuators[0]
    theta, theta_dot, f = model.symbol("theta"), model.symbol("theta_dot"), model.symbol("f")
    bad = {
        "not a position coordinate": dataclasses.replace(servo, coordinate=theta_dot),
        "not an input": dataclasses.replace(servo, input=sp.Symbol("g_force", real=True)),
        "already used by the model": dataclasses.replace(servo, stroke=parameter("m", 0.01, "m", "clash")),
        "finite positive": dataclasses.replace(servo, rate_limit=parameter("servo_rate", -1.0, "m/s", "negative",
                                                                           positive=False)),
        "act on the row of theta alone": dataclasses.replace(servo, coordinate=theta),
    }
    for match, act in bad.items():
        with pytest.raises(ModelError, match=match):
            spec_check.check(dataclasses.replace(d, model=_with(model, actuators=(act,))))
    assert f in model.inputs


def test_actuator_input_must_act_on_its_row_alone(model: MechanicalModel) -> None:
    """f on both rows (B = [1, 1]ᵀ): the servo's acceleration no longer determines it."""
    d2 = derive(_with(model, B=sp.Matrix([[1], [1]]), audit=(), scenarios=(), operating_point=None))
    with pytest.raises(ModelError, match="alone"):
        spec_check.check(d2)


def test_scenario_option_checks(model: MechanicalModel, d: DerivedModel) -> None:
    sc = model.scenarios[0]
    th_d = model.symbol("theta_dot")
    bad = {
        "not options of the model's controller": dataclasses.replace(sc, controller_options={"Omega_typo": 1.0}),
        "must lie in": dataclasses.replace(sc, impulses=(Impulse(99.0, th_d, 1.0),)),
        "parameter_overrides names": dataclasses.replace(sc, parameter_overrides={sp.Symbol("zz"): 1.0}),
        "upper-case": dataclasses.replace(sc, law="pump"),
        "standard deviation": dataclasses.replace(sc, measurement_noise={th_d: -1.0}),
    }
    for match, s2 in bad.items():
        with pytest.raises(ModelError, match=match):
            spec_check.check(dataclasses.replace(d, model=_with(model, scenarios=(s2,))))
