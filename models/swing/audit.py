"""Paper audit of the swing (seed 000 eqs 1–12, 15, 17, 32, 35–36) against the derivation.

Every ``derived`` side is computed from the :class:`DerivedModel`: the residual M q̈ + h + F_g − B u − Q of the
equations of motion, the energy E and its rate along trajectories, and from them the unperturbed pendulum
(eqs 9–12) and the period-averaged energy rate of the pumped swing (eqs 35, 36, 15). Eqs 8, 13 and 14 are
definitions (the pumping law and two Fourier series) with nothing to derive; they enter eqs 15, 35 and 36.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import mpmath
import sympy as sp

from underact import DerivedModel, MechanicalModel, PaperEquation, acceleration_of

Value: TypeAlias = sp.Expr | sp.Matrix

# Symbols of §3–§4 that are not the model's: time, pumping amplitude/frequency/phase (eq. 8), amplitude θ_max
# and modulus k (eqs 10–11), Fourier coefficients (eqs 13–14), control-law constants (eqs 16, 31).
t = sp.Symbol("t", real=True)
omega, delta, gamma, beta = sp.symbols("omega delta gamma beta", positive=True)
phi, s_sw, a_1 = sp.symbols("phi s a_1", real=True)
theta_max, k = sp.symbols("theta_max k", positive=True)
b = sp.IndexedBase("b", real=True)
n = sp.Symbol("n", integer=True, positive=True)

#: eq. 15 is averaged with the series of eq. 14 truncated at this harmonic.
N_HARMONICS = 5
#: amplitudes θ_max [rad] at which the period of eq. 12 is compared with the quadrature of dθ/|θ̇|.
PERIOD_AMPLITUDES = (0.1, 1.0, 2.0, 3.0)


class sn(sp.Function):  # noqa: N801 - the paper's name
    """Jacobi elliptic sn(u, k), modulus k; d sn/du = cn dn (eq. 11)."""

    @classmethod
    def eval(cls, u: sp.Expr, kk: sp.Expr) -> sp.Expr | None:
        """sn(0, k) = 0."""
        return sp.S.Zero if u.is_zero else None

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        """d sn/du = cn·dn."""
        if argindex != 1:
            raise sp.ArgumentIndexError(self, argindex)
        return cn(*self.args) * dn(*self.args)


class cn(sp.Function):  # noqa: N801
    """Jacobi elliptic cn(u, k), with cn² = 1 − sn²."""


class dn(sp.Function):  # noqa: N801
    """Jacobi elliptic dn(u, k), with dn² = 1 − k² sn²."""


def _qdd(d: DerivedModel) -> sp.Matrix:
    return sp.Matrix([acceleration_of(s) for s in d.q])


def _residual(d: DerivedModel) -> sp.Matrix:
    """M q̈ + h + F_g − B u − Q: the equations of motion as 'left side − right side' (eqs 3, 4)."""
    return d.M * _qdd(d) + d.h + d.F_g - d.B * sp.Matrix(d.u) - d.Q


def _undamped(d: DerivedModel, e: Value) -> Value:
    return e.subs(d.model.symbol("c_theta"), 0)


def _half_angles(e: sp.Expr, *angles: sp.Symbol) -> sp.Expr:
    """cos a → 1 − 2 sin²(a/2), the form of eqs 7, 10, 35."""
    return sp.expand(e.subs({sp.cos(a): 1 - 2 * sp.sin(a / 2) ** 2 for a in angles}))


def _kinetic(d: DerivedModel) -> sp.Expr:
    qd = sp.Matrix(d.qd)
    return sp.expand((qd.T * d.M * qd)[0] / 2)


def _energy_rate(d: DerivedModel) -> sp.Expr:
    """dE/dt along any trajectory, accelerations free (eq. 6)."""
    E = d.energy
    return sp.expand(sum((E.diff(c) * v + E.diff(v) * acceleration_of(c) for c, v in zip(d.q, d.qd, strict=True)),
                         sp.Integer(0)))


def _energy_rate_on_eq3(d: DerivedModel) -> sp.Expr:
    """dE/dt with θ̈ from the undamped θ equation (eq. 7); l̈ stays, l(t) being imposed."""
    theta = d.model.symbol("theta")
    rate = _energy_rate(d).subs(acceleration_of(theta), _undamped(d, d.q_ddot[0]))
    return _half_angles(sp.expand(rate), theta)


def _averaged_integrand(d: DerivedModel) -> sp.Expr:
    """The terms of eq. 7 that depend on the swing's motion (eq. 35).

    The other terms, m l̇ l̈ and −m g l̇, are d/dt(m l̇²/2 − m g l) with l periodic, so their period mean is zero
    (eqs 33–34).
    """
    theta, th_dot = d.model.symbol("theta"), d.model.symbol("theta_dot")
    terms = sp.Add.make_args(_energy_rate_on_eq3(d))
    return sp.Add(*[a for a in terms if a.has(theta, th_dot)])


def _pendulum(d: DerivedModel) -> dict[sp.Symbol, sp.Expr]:
    """The unperturbed swing of eq. 9: l = l0, l̇ = 0, no damping."""
    l = d.model.symbol("l")
    return {l: d.model.symbol("l0"), d.model.symbol("l_dot"): sp.Integer(0), d.model.symbol("c_theta"): 0}


def _theta_dot_sq(d: DerivedModel) -> sp.Expr:
    """θ̇² of the unperturbed swing from the energy integral E(θ, θ̇) = E(θ_max, 0) (eq. 10)."""
    theta, th_dot = d.model.symbol("theta"), d.model.symbol("theta_dot")
    E = d.energy.subs(_pendulum(d))
    w = sp.Symbol("w", positive=True)
    (sol,) = sp.solve(sp.Eq(E.subs(th_dot, sp.sqrt(w)), E.subs({theta: theta_max, th_dot: 0})), w)
    return sp.factor_terms(_half_angles(sol, theta, theta_max))


def _eq11_speed_sq(d: DerivedModel) -> sp.Expr:
    """(d/dt sin(θ/2))² = cos²(θ/2) θ̇²/4 on the energy integral (eq. 10)."""
    theta = d.model.symbol("theta")
    return sp.cos(theta / 2) ** 2 * _theta_dot_sq(d) / 4


def _satisfies_eq10(d: DerivedModel, speed_sq: Value, s_of_t: Value) -> bool:
    """Whether s(t) = sin(θ/2) solves ṡ² = speed_sq(θ), with (d sn/du)² = (1 − sn²)(1 − k² sn²)."""
    theta = d.model.symbol("theta")
    lhs = sp.diff(s_of_t, t) ** 2
    lhs = lhs.replace(cn, lambda u, kk: sp.sqrt(1 - sn(u, kk) ** 2))
    lhs = lhs.replace(dn, lambda u, kk: sp.sqrt(1 - kk**2 * sn(u, kk) ** 2))
    rhs = speed_sq.subs(theta_max, 2 * sp.asin(k)).subs(theta, 2 * sp.asin(s_of_t))
    return bool(sp.simplify(sp.expand(lhs - rhs)) == 0)


def _period(d: DerivedModel) -> sp.Expr:
    """Period of the unperturbed swing: there and back, T = 2 ∫ dθ/|θ̇| over [−θ_max, θ_max] (eq. 12)."""
    theta = d.model.symbol("theta")
    return 2 * sp.Integral(1 / sp.sqrt(_theta_dot_sq(d)), (theta, -theta_max, theta_max))


def _quadrature(integral: sp.Integral) -> sp.Float:
    """∫_a^b F dx with x = (a + b)/2 + (b − a)/2 · sin u, which removes inverse-square-root end singularities.

    Gauss–Legendre on the smooth transformed integrand, at 30 significant digits.
    """
    (x, lo, hi), = integral.limits
    F = sp.lambdify(x, integral.function, modules="mpmath")
    with mpmath.workdps(30):
        c, r = (mpmath.mpf(sp.N(lo + hi, 30)) / 2, mpmath.mpf(sp.N(hi - lo, 30)) / 2)
        value = mpmath.quad(lambda u: F(c + r * mpmath.sin(u)) * r * mpmath.cos(u), [-mpmath.pi / 2, mpmath.pi / 2],
                            method="gauss-legendre")
        return sp.Float(value, 30)


def _same_period(d: DerivedModel, derived: Value, printed: Value) -> bool:
    """Two period expressions agree numerically at the default parameters and several amplitudes (1e-20)."""
    values = {s: sp.Float(v, 30) for s, v in d.model.parameter_values().items()}
    for amp in PERIOD_AMPLITUDES:
        a_max = sp.Float(amp, 30)
        a, p = (e.subs(values).subs({theta_max: a_max, k: sp.sin(a_max / 2)})
                .replace(lambda x: isinstance(x, sp.Integral), _quadrature) for e in (derived, printed))
        if abs(sp.N(a - p, 30)) > 1e-20 * abs(sp.N(p, 30)):
            return False
    return True


def _eq8(d: DerivedModel) -> dict[sp.Symbol, sp.Expr]:
    """l(t) of eq. 8 and its derivatives."""
    l_t = d.model.symbol("l0") + delta * sp.sin(2 * omega * t + phi)
    return {d.model.symbol("l"): l_t, d.model.symbol("l_dot"): l_t.diff(t),
            acceleration_of(d.model.symbol("l")): l_t.diff(t, 2)}


def _first_order_integrand(d: DerivedModel) -> sp.Expr:
    """Eq. 35's integrand with eq. 8, eq. 10 and eq. 14 substituted, to first order in δ (eq. 36, first line)."""
    theta, th_dot = d.model.symbol("theta"), d.model.symbol("theta_dot")
    e = _averaged_integrand(d).subs(th_dot, sp.sqrt(_theta_dot_sq(d))).subs(_eq8(d))
    e = delta * e.diff(delta).subs(delta, 0)
    return e.subs(sp.sin(theta / 2), sp.Sum(b[n] * sp.cos(n * omega * t), (n, 1, sp.oo)))


def _truncate(e: Value) -> Value:
    """Infinite series of eqs 13–14 cut at N_HARMONICS, and evaluated."""
    return e.replace(lambda x: isinstance(x, sp.Sum), lambda x: sp.Sum(x.function, (n, 1, N_HARMONICS))).doit()


def _laurent(e: sp.Expr) -> tuple[sp.Expr, sp.Symbol]:
    """A trigonometric polynomial in ωt as a Laurent polynomial in z = exp(iωt) (cos nωt = (zⁿ + z⁻ⁿ)/2)."""
    tau, z = sp.Symbol("tau", real=True), sp.Symbol("z")
    e = sp.expand_trig(sp.expand(e.subs(t, tau / omega)))
    poly = sp.expand(e.subs({sp.cos(tau): (z + 1 / z) / 2, sp.sin(tau): (z - 1 / z) / (2 * sp.I)}))
    if poly.has(tau) or poly.has(t):
        raise ValueError(f"not a trigonometric polynomial in ωt with integer harmonics: {e}")
    return poly, z


def _period_mean(e: sp.Expr) -> sp.Expr:
    """⟨e⟩ over one period 2π/ω: the z⁰ coefficient of the Laurent polynomial."""
    poly, z = _laurent(e)
    return sp.factor(sp.Add(*[a for a in sp.Add.make_args(poly) if not a.has(z)]))


def _same_trig_polynomial(d: DerivedModel, a: Value, b_: Value) -> bool:
    """Whether two series-truncated trigonometric polynomials in ωt are identical (every z-coefficient)."""
    poly, _ = _laurent(_truncate(a) - _truncate(b_))
    return bool(sp.expand(poly) == 0)


def _eq15_note() -> str:
    ratios = []
    for deg in (30, 90, 150):
        kk = mpmath.sin(mpmath.radians(deg) / 2)
        q = mpmath.qfrom(k=kk)
        ratios.append(f"{float((1 - q) / (1 + q)):.3f} at θ_max = {deg}°")
    return (
        "Derived: ⟨Ė⟩ = 6 m g δ ω c₂ cos φ, with c₂ the cos 2ωt coefficient of sin²(θ/2) = (Σ b_n cos nωt)², "
        "c₂ = b₁²/2 + Σ b_n b_{n+2} (the even b_n vanish: θ(t + T/2) = −θ(t)); shown to n = 5. The appendix (eq. 36) "
        "squares the series without its cross terms and keeps b₁²/2 only. Closed form with the nome q of k: "
        "b₁ = (2π/K) q^{1/2}/(1 − q), c₂ = 2π² q/(K²(1 − q²)), so derived/printed = (1 − q)/(1 + q): "
        f"{', '.join(ratios)}. Eq. 15 is exact only for small swings and overstates the pumping gain at large "
        "ones; the sign, and so φ = 0 pumps and φ = π damps, stands. That sign is for the time origin of "
        "eqs 13–14 (θ = θ_max at t = 0); with eq. 11's origin (θ = 0 at t = 0) it flips to −cos φ."
    )


def entries(model: MechanicalModel) -> tuple[PaperEquation, ...]:
    """The audit entries of seed 000 (§2, §3, §4 and appendix A), printed sides transcribed literally."""
    m, g, l0 = model.symbol("m"), model.symbol("g"), model.symbol("l0")
    theta, l, f = model.symbol("theta"), model.symbol("l"), model.symbol("f")
    th_d, l_d = model.symbol("theta_dot"), model.symbol("l_dot")
    th_dd, l_dd = acceleration_of(theta), acceleration_of(l)
    half = sp.Rational(1, 2)
    series_sq = sp.Sum(b[n] ** 2 * sp.cos(n * omega * t) ** 2, (n, 1, sp.oo))
    pump = sp.cos(2 * omega * t + phi)
    x_plus, x_minus = beta * sp.cos(omega * t), -beta * sp.cos(omega * t)
    theta_t = a_1 * sp.cos(omega * t)  # eq. 13, fundamental only (§4)

    def eq31(x: sp.Expr) -> Callable[[DerivedModel], sp.Expr]:
        return lambda d: l0 - s_sw * gamma * x * x.diff(t)

    return (
        PaperEquation(
            "eq. 1 (kinetic energy T)", half * m * l_d**2 + half * m * th_d**2, _kinetic,
            "The θ̇² term lacks l²: ½ m θ̇² is not even an energy (kg/s²). The mass moves at speed √(l̇² + l²θ̇²). "
            "A typesetting error: eq. 3 follows only from the correct T."),
        PaperEquation("eq. 2 (potential energy U)", -m * g * l * sp.cos(theta), lambda d: d.energy - _kinetic(d)),
        PaperEquation(
            "eq. 3 (θ equation, left − right side)", l * th_dd + 2 * l_d * th_d + g * sp.sin(theta),
            lambda d: sp.expand(_undamped(d, _residual(d)[0]) / (m * l)),
            "The θ row of the equations of motion divided by m l, without the pivot damping the model adds "
            "(−c_θ θ̇/(m l) on the right)."),
        PaperEquation(
            "eq. 4 (radial equation, left − right side)", m * l_dd - m * th_d**2 - m * g * sp.cos(theta) - f,
            lambda d: _residual(d)[1],
            "The centripetal term is m l θ̇², not m θ̇² (which is not a force). The force the actuator must supply "
            "(issue 5) includes the centripetal load m l θ̇², up to about 4 m g at the bottom of a full revolution."),
        PaperEquation(
            "eq. 5 (total energy E)", half * m * l_d**2 + half * m * th_d**2 - m * g * l * sp.cos(theta),
            lambda d: d.energy,
            "Inherits eq. 1's typo (½ m θ̇² for ½ m l² θ̇²). The printed E is not conserved by the free swing, so "
            "its rate must be recomputed (eqs 6–7)."),
        PaperEquation(
            "eq. 6 (dE/dt)",
            m * l_d * l_dd + m * l_d * th_d**2 + sp.Mul(m, th_d, th_d, l_d, evaluate=False)
            - m * g * l * th_d * sp.cos(theta) + m * g * l * th_d * sp.sin(theta),
            _energy_rate,
            "Garbled, and not the derivative of the printed eq. 5 either: the second term lacks l, the third "
            "(m θ̇ θ̇ l̇) should be m l² θ̇ θ̈, the fourth has l θ̇ where l̇ belongs (−m g l̇ cos θ)."),
        PaperEquation(
            "eq. 7 (dE/dt on solutions of eq. 3)",
            m * l_d * l_dd - m * l_d * th_d**2 - m * g * l * th_d + 2 * m * g * l * th_d * sp.sin(theta / 2) ** 2,
            _energy_rate_on_eq3,
            "As printed, the second term lacks l and the gravity terms carry l θ̇ where l̇ belongs. Derived: "
            "Ė = m l̇ l̈ − m l l̇ θ̇² − m g l̇ cos θ, which by eq. 4 is f l̇, the actuator's power (minus c_θ θ̇² "
            "with damping). The appendix computes with the corrected form (eq. 36)."),
        PaperEquation(
            "eq. 9 (unperturbed pendulum, θ̈)", -g / l0 * sp.sin(theta),
            lambda d: sp.simplify(d.q_ddot[0].subs(_pendulum(d))),
            "The θ equation at l = l0, l̇ = 0, without damping."),
        PaperEquation(
            "eq. 10 (energy integral, θ̇²)",
            4 * g / l0 * (sp.sin(theta_max / 2) ** 2 - sp.sin(theta / 2) ** 2), _theta_dot_sq,
            "From the engine's energy at l = l0: E(θ, θ̇) = E(θ_max, 0)."),
        PaperEquation(
            "eq. 11 (sin(θ/2) = k sn(√(g/l0) t, k), k = sin(θ_max/2))", k * sn(sp.sqrt(g / l0) * t, k),
            _eq11_speed_sq,
            "Checked as a solution of eq. 10: with s = sin(θ/2), ṡ² = cos²(θ/2) θ̇²/4 = (g/l0)(1 − s²)(k² − s²), "
            "which k sn satisfies by (d sn/du)² = (1 − sn²)(1 − k² sn²). Its time origin is θ(0) = 0, whereas "
            "the cosine series of eqs 13–14 put θ = θ_max at t = 0: eq. 11 is odd in t, eq. 14 even. The two "
            "differ by a quarter period, which flips the sign of cos φ in eq. 15 (whose sign holds for eq. 14's "
            "origin).",
            _satisfies_eq10),
        PaperEquation(
            "eq. 12 (period T)",
            4 * sp.sqrt(l0 / g) * sp.Integral(1 / sp.sqrt(1 - k**2 * sp.sin(phi) ** 2), (phi, 0, sp.pi / 2)),
            _period,
            "T = 4√(l0/g) K(k). Checked numerically (to 1e-20) against the quadrature of dθ/|θ̇| with θ̇ from "
            f"eq. 10, at θ_max = {', '.join(map(str, PERIOD_AMPLITUDES))} rad.",
            _same_period),
        PaperEquation(
            "eq. 15 (mean energy rate ⟨Ė⟩, series to n = 5)", 3 * m * g * delta * omega * b[1] ** 2 * sp.cos(phi),
            lambda d: _period_mean(_truncate(_first_order_integrand(d))), _eq15_note()),
        PaperEquation(
            "eq. 17 (eq. 16, l = l0 − sγθθ̇, with θ = a₁ cos ωt)",
            l0 + s_sw * gamma * omega * a_1**2 / 2 * sp.sin(2 * omega * t),
            lambda d: l0 - s_sw * gamma * theta_t * theta_t.diff(t)),
        PaperEquation(
            "eq. 32 (eq. 31, l = l0 − sγxẋ, with x = +β cos ωt)",
            l0 + s_sw * gamma * omega * beta**2 / 2 * sp.sin(2 * omega * t), eq31(x_plus)),
        PaperEquation(
            "eq. 32 (eq. 31 with x = −β cos ωt)",
            l0 + s_sw * gamma * omega * beta**2 / 2 * sp.sin(2 * omega * t), eq31(x_minus),
            "Either phase of eq. 30 gives eq. 32, as the paper says."),
        PaperEquation(
            "eq. 35 (integrand of ⟨Ė⟩)", -m * l * th_d**2 + 2 * m * g * l * sp.sin(theta / 2) ** 2,
            _averaged_integrand,
            "Both terms lost their factor l̇ (as printed they are forces, not powers); derived from eq. 7 by "
            "dropping m l̇ l̈ − m g l̇ = d/dt(m l̇²/2 − m g l), whose mean vanishes. Eq. 36 restores l̇ = "
            "2δω cos(2ωt + φ), so this is a typo without consequence. (Eq. 33 likewise writes ⟨l̈⟩ for "
            "⟨l̇ l̈⟩ = [l̇²/2]/T.)"),
        PaperEquation(
            "eq. 36 (first line: integrand to first order in δ)",
            -8 * m * g * delta * omega * pump * (sp.sin(theta_max / 2) ** 2 - series_sq)
            + 4 * m * g * delta * omega * pump * series_sq,
            _first_order_integrand,
            "The structure −8mgδω cos(2ωt+φ)(sin²(θ_max/2) − sin²(θ/2)) + 4mgδω cos(2ωt+φ) sin²(θ/2) is right "
            "to first order in δ (l ≈ l0), but sin²(θ/2) = (Σ b_n cos nωt)² is replaced by Σ b_n² cos² nωt, "
            "dropping the cross terms b_n b_m (n ≠ m); compared with both series cut at n = 5. The later lines "
            "of eq. 36 follow from this one algebraically, so the error passes to eq. 15 (b_n b_{n+2} terms).",
            _same_trig_polynomial),
    )
