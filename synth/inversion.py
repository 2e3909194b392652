"""Periodic stable inversion: the bounded periodic x_d(t) and u_ff(t) that make the outputs follow the reference.

Beyond seed 001 (issue 15). Law 46 feeds back x − x_d with x_d = [r; ṙ], the reference placed at the output
coordinates and every other coordinate held at its operating value; but an underactuated plant cannot follow
that x_d: the remaining coordinates must move in step with the outputs. For a periodic reference r(t) this
module finds, for any model, the trajectory that the reduced dynamics (seed 001 eq. 30,
M_c ẍ + C_c ẋ + F_gc = B_c u, here in derive's explicit form ẍ = f(x, ẋ, u)) allow exactly:

    ẍ_d(t) = f(x_d(t), ẋ_d(t), u_ff(t)),   y(x_d(t)) = r_y(t),   x_d and u_ff periodic with the reference's period,

with r_y the outputs of law 46's x_d. The remaining coordinates' internal (zero) dynamics may be unstable —
a causal filter would then diverge — but a hyperbolic one has exactly one bounded periodic solution, found
here on the whole period at once (stable inversion). The discretisation is trigonometric collocation
(harmonic balance): every coordinate and input is a truncated Fourier series of N harmonics, represented by its
values at M = 2N + 1 equally spaced times; derivatives are exact for such series (the spectral differentiation
matrix), and the n + m equations above are imposed at the M times. The square system is solved by CasADi's
Newton rootfinder from the linear solution (one complex solve per harmonic), then N is raised until the
dynamics' residual on a 16× finer grid (between the collocation points, where truncation shows) is below the
tolerance: the convergence study written into design.md. The series themselves are :mod:`underact.synth.fourier`'s
(re-exported here).

The linear problem also decides existence: a harmonic k ω that is an invariant zero of (A, B, C) (an
eigenvalue of the internal dynamics on the imaginary axis) has no bounded solution, and is refused by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg
import sympy as sp

from underact.synth.casadi_bridge import Translator
from underact.synth.errors import InversionError
from underact.synth.fourier import (
    MAX_RATIO_DENOMINATOR,
    coefficients,
    derivative_coefficients,
    differentiation_matrix,
    evaluate,
    fundamental,
    shifted,
)
from underact.synth.linearise import LinearModel, nonlinear_rhs
from underact.synth.load import PlantModel

__all__ = ["CHECK_OVERSAMPLING", "LADDER", "MAX_RATIO_DENOMINATOR", "OPTIONS", "ConvergenceStep", "Inversion",
           "InversionError", "check_harmonics", "derivative_coefficients", "evaluate", "fundamental", "invert",
           "linear_solution", "requested", "shifted"]

#: Controller options of the lq_servo kind that this module reads (name → default); ``feedforward`` opts in.
OPTIONS = {"feedforward": 0.0, "feedforward_max_harmonics": 24.0, "feedforward_tolerance": 1e-9}
#: The harmonic counts tried, in order (those up to the model's maximum, from its reference's own harmonic count).
LADDER = (1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 48, 64)
#: Oversampling of the residual check grid against the collocation grid.
CHECK_OVERSAMPLING = 16
@dataclass(frozen=True, eq=False)
class ConvergenceStep:
    """One harmonic count of the convergence study."""

    harmonics: int
    residual: float           # max |ẍ − f(x, ẋ, u)| on the check grid
    output_residual: float    # max |y(x) − r_y| on the check grid
    newton_iterations: int


@dataclass(frozen=True, eq=False)
class Inversion:
    """The periodic solution as Fourier coefficients [c0, a1, b1, …, aN, bN] (s = c0 + Σ a_k cos kωt + b_k sin kωt).

    ``x`` holds the reduced state [x_c; ẋ_c] (velocities from the positions' series, exactly), ``u`` the inputs
    (the whole input u_ff, gravity compensation included).
    """

    omega: float
    harmonics: int
    x: np.ndarray                       # (2n, 2N + 1)
    u: np.ndarray                       # (m, 2N + 1)
    residual: float
    output_residual: float
    tolerance: float
    convergence: tuple[ConvergenceStep, ...]
    linear_x: np.ndarray                # the linear solution's coefficients, same layout
    linear_u: np.ndarray
    zeros: np.ndarray                   # invariant zeros of (A, B, C): the internal dynamics' eigenvalues
    reference_harmonics: int

    @property
    def period(self) -> float:
        """The period 2π/ω [s]."""
        return 2.0 * math.pi / self.omega

    def linear_difference(self) -> tuple[float, float]:
        """max |x_d − x_d,linear| and max |u_ff − u_ff,linear| over a period."""
        t = np.linspace(0.0, self.period, 512, endpoint=False)
        dx = evaluate(self.x, self.omega, t) - evaluate(self.linear_x, self.omega, t)
        du = evaluate(self.u, self.omega, t) - evaluate(self.linear_u, self.omega, t)
        return float(np.max(np.abs(dx))), float(np.max(np.abs(du)))


def requested(plant: PlantModel) -> bool:
    """Whether the model's controller opts in (``options={"feedforward": 1}``)."""
    c = plant.controller
    return c is not None and float(c.options.get("feedforward", 0.0)) != 0.0


def _option(plant: PlantModel, name: str) -> float:
    c = plant.controller
    return float(c.options.get(name, OPTIONS[name])) if c is not None else OPTIONS[name]


# The linear problem ------------------------------------------------------------------------------------------
def check_harmonics(lin: LinearModel, omega: float, harmonics: int) -> np.ndarray:
    """The invariant zeros of (A, B, C); refuses one on the imaginary axis at a harmonic j k ω (k = 0 … N).

    A zero there is an eigenvalue of the internal dynamics that the k-th harmonic of the reference excites at
    resonance: no bounded periodic solution exists. Returns the finite zeros.
    """
    A, B, C = lin.A, lin.B, lin.C
    n, m = B.shape
    p = C.shape[0]
    if p != m:
        raise InversionError(f"the inversion needs as many outputs as inputs (got {p} outputs, {m} inputs)")
    P = np.block([[A, B], [C, np.zeros((p, m))]])
    E = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((p, n + m))]])
    ev = scipy.linalg.eigvals(P, E)
    zeros = ev[np.isfinite(ev)]
    zeros = zeros[np.abs(zeros) < 1e12]
    scale = max(1.0, float(np.max(np.abs(A))))
    for k in range(harmonics + 1):
        s = 1j * k * omega
        hit = [z for z in zeros if abs(z - s) <= 1e-9 * max(scale, abs(s))]
        G = np.block([[s * np.eye(n) - A, -B], [C, np.zeros((p, m))]])
        sv = np.linalg.svd(G, compute_uv=False)
        if hit or sv[-1] <= 1e-12 * sv[0]:
            z = hit[0] if hit else s
            raise InversionError(
                f"the internal dynamics have an eigenvalue on the imaginary axis at harmonic {k} of the reference "
                f"(invariant zero {z.real:.6g}{z.imag:+.6g}j of (A, B, C) at {k} × {omega:.6g} rad/s; smallest "
                f"singular value {sv[-1]:.3g}): no bounded periodic solution exists; change the reference's "
                "frequency or the outputs")
    return zeros


def linear_solution(lin: LinearModel, x_eq: np.ndarray, u_eq: np.ndarray, y_eq: np.ndarray, r_coeffs: np.ndarray,
                    omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of x and u of the linear model that make C δx follow r − y_eq exactly, harmonic by harmonic."""
    A, B, C = lin.A, lin.B, lin.C
    n, m = B.shape
    p = C.shape[0]
    n_h = (r_coeffs.shape[1] - 1) // 2
    X = np.zeros((n, 2 * n_h + 1))
    U = np.zeros((m, 2 * n_h + 1))
    X[:, 0], U[:, 0] = x_eq, u_eq
    for k in range(0, n_h + 1):
        s = 1j * k * omega
        G = np.block([[s * np.eye(n) - A, -B], [C, np.zeros((p, m))]])
        if k == 0:
            rhs = np.concatenate([lin.residual, r_coeffs[:, 0] - y_eq])
            sol = np.linalg.solve(G.real, rhs)
            X[:, 0] += sol[:n]
            U[:, 0] += sol[n:]
            continue
        Yk = r_coeffs[:, 2 * k - 1] - 1j * r_coeffs[:, 2 * k]  # s = Re(Y e^{jkωt})
        sol = np.linalg.solve(G, np.concatenate([np.zeros(n), Yk]))
        X[:, 2 * k - 1], X[:, 2 * k] = sol[:n].real, -sol[:n].imag
        U[:, 2 * k - 1], U[:, 2 * k] = sol[n:].real, -sol[n:].imag
    return X, U


# The nonlinear problem ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Problem:
    f: ca.Function          # (x, u) -> ẋ of the reduced model
    y: ca.Function          # x -> y
    r_y: Callable[[np.ndarray], np.ndarray]  # t -> r_y(t), (outputs, len(t))
    n: int                  # position coordinates
    m: int


def _problem(plant: PlantModel) -> _Problem:
    c = plant.controller
    if c is None or c.reference is None:
        raise InversionError("the controller option 'feedforward' needs a reference (Controller.reference); declare "
                             "one or drop the option")
    if len(plant.output_exprs) != len(plant.output_names) or not plant.output_exprs:
        raise InversionError("the inversion needs the outputs' expressions in model.json; run `underact derive`")
    if sp.Matrix(plant.x_kinematics) != sp.Matrix(plant.velocities):
        raise InversionError("the inversion needs velocities that are the positions' derivatives (ẋ_c); this model "
                             "declares quasi-velocities: drop the controller option 'feedforward'")
    n, m = len(plant.positions), len(plant.inputs)
    xs = ca.SX.sym("x", 2 * n)
    tr = Translator({s: float(v) for s, v in plant.values.items()} | {s: xs[i] for i, s in enumerate(plant.state)})
    y = ca.Function("y", [xs], [tr.matrix(sp.Matrix(plant.output_exprs))])
    ref = c.reference
    t = ref.time
    op = dict(zip(plant.state, plant.x_eq, strict=True))
    xd = [ref.r.get(s, sp.Float(op[s])) for s in plant.positions]
    xd += [sp.diff(e, t) for e in xd]
    vals = dict(plant.values) | dict(plant.reference_values)
    sub = dict(zip(plant.state, xd, strict=True))
    ry = [sp.sympify(e).xreplace(sub).xreplace(vals) for e in plant.output_exprs]
    fn = sp.lambdify([t], ry, modules="numpy")

    def r_y(tt: np.ndarray) -> np.ndarray:
        out = fn(tt)
        return np.array([np.broadcast_to(np.asarray(o, dtype=float), tt.shape) for o in out])

    return _Problem(f=nonlinear_rhs(plant), y=y, r_y=r_y, n=n, m=m)


def _reference_exprs(plant: PlantModel) -> tuple[sp.Symbol, dict[str, sp.Expr]]:
    """The reference's time symbol and its expressions with every value substituted."""
    c = plant.controller
    if c is None or c.reference is None:
        raise InversionError("the controller option 'feedforward' needs a reference; declare one or drop the option")
    vals = dict(plant.values) | dict(plant.reference_values)
    return c.reference.time, {s.name: sp.sympify(e).xreplace(vals) for s, e in c.reference.r.items()}


def _solve(pb: _Problem, omega: float, N: int, X0: np.ndarray, U0: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Newton on the collocation equations with N harmonics from the values X0 (n×M), U0 (m×M)."""
    n, m, M = pb.n, pb.m, 2 * N + 1
    T = 2 * math.pi / omega
    D = differentiation_matrix(M, T)
    tj = np.arange(M) * T / M
    X = ca.SX.sym("X", n, M)
    U = ca.SX.sym("U", m, M)
    Xd = ca.mtimes(X, ca.DM(D.T))
    Xdd = ca.mtimes(Xd, ca.DM(D.T))
    F = pb.f.map(M)
    xdot = F(ca.vertcat(X, Xd), U)[0]
    Y = pb.y.map(M)(ca.vertcat(X, Xd))
    g = ca.vertcat(ca.vec(Xdd - xdot[n:, :]), ca.vec(Y - ca.DM(pb.r_y(tj))))
    z = ca.vertcat(ca.vec(X), ca.vec(U))
    rf = ca.rootfinder("periodic_inversion", "newton", {"x": z, "g": g},
                       {"abstol": 1e-12, "max_iter": 60, "error_on_fail": False})
    z0 = np.concatenate([X0.ravel(order="F"), U0.ravel(order="F")])
    sol = np.array(rf(x0=z0)["x"].full()).ravel()
    iters = int(rf.stats().get("iter_count", -1))
    Xs = sol[:n * M].reshape((n, M), order="F")
    Us = sol[n * M:].reshape((m, M), order="F")
    return Xs, Us, iters


def _check(pb: _Problem, omega: float, Xc: np.ndarray, Uc: np.ndarray) -> tuple[float, float]:
    """max |ẍ − f| and max |y − r_y| on a grid CHECK_OVERSAMPLING times finer than the collocation grid."""
    M = Xc.shape[1]
    T = 2 * math.pi / omega
    tt = np.arange(CHECK_OVERSAMPLING * M) * T / (CHECK_OVERSAMPLING * M) + 0.5 * T / (CHECK_OVERSAMPLING * M)
    x, xd, xdd = (evaluate(Xc, omega, tt, derivative=d) for d in (0, 1, 2))
    u = evaluate(Uc, omega, tt)
    F = pb.f.map(len(tt))
    fx = np.array(F(np.vstack([x, xd]), u)[0].full())
    y = np.array(pb.y.map(len(tt))(np.vstack([x, xd])).full())
    dyn = float(np.max(np.abs(xdd - fx[pb.n:, :])))
    out = float(np.max(np.abs(y - pb.r_y(tt))))
    return dyn, out


def _values(coeffs: np.ndarray, omega: float, N: int) -> np.ndarray:
    M = 2 * N + 1
    T = 2 * math.pi / omega
    return evaluate(coeffs, omega, np.arange(M) * T / M)


def invert(plant: PlantModel, lin: LinearModel) -> Inversion:
    """The periodic inversion of the plant's reference (see the module docstring); ``lin`` at the operating point.

    ``lin`` is the full reduced state's linearisation (before any excluded coordinate is removed).
    """
    pb = _problem(plant)
    max_h = int(_option(plant, "feedforward_max_harmonics"))
    tol = _option(plant, "feedforward_tolerance")
    if not 1 <= max_h <= 64 or not (0.0 < tol < 1.0):
        raise InversionError(f"controller options feedforward_max_harmonics = {max_h} (need 1..64) and "
                             f"feedforward_tolerance = {tol:g} (need 0 < tol < 1); fix them in the model's Controller")
    t_sym, ref_exprs = _reference_exprs(plant)
    omega, h_ref = fundamental(ref_exprs, t_sym, max_harmonics=max_h)
    zeros = check_harmonics(lin, omega, max_h)
    n = pb.n
    x_eq, u_eq = plant.x_eq, plant.u_eq
    y_eq = np.array(pb.y(x_eq).full()).ravel()
    ladder = [N for N in LADDER if h_ref <= N <= max_h] or [max_h]
    steps: list[ConvergenceStep] = []
    prev: tuple[np.ndarray, np.ndarray] | None = None
    lin_x = lin_u = np.zeros(0)
    best: tuple[int, np.ndarray, np.ndarray, float, float] | None = None
    for N in ladder:
        M = 2 * N + 1
        T = 2 * math.pi / omega
        r_c = coefficients(pb.r_y(np.arange(M) * T / M))
        LX, LU = linear_solution(lin, x_eq, u_eq, y_eq, r_c, omega)
        if N == ladder[0]:
            lin_x, lin_u = LX, LU
        if prev is None:
            X0, U0 = _values(LX[:n], omega, N), _values(LU, omega, N)
        else:
            X0, U0 = _values(_pad(prev[0], N), omega, N), _values(_pad(prev[1], N), omega, N)
        Xs, Us, iters = _solve(pb, omega, N, X0, U0)
        Xc, Uc = coefficients(Xs), coefficients(Us)
        if not (np.all(np.isfinite(Xc)) and np.all(np.isfinite(Uc))):
            raise InversionError(f"the periodic inversion diverged at {N} harmonics (Newton gave non-finite values); "
                                 "the reference may be too fast or too large for this plant: reduce its amplitude")
        dyn, out = _check(pb, omega, Xc, Uc)
        steps.append(ConvergenceStep(harmonics=N, residual=dyn, output_residual=out, newton_iterations=iters))
        prev = (Xc, Uc)
        best = (N, Xc, Uc, dyn, out)
        if dyn <= tol and out <= tol:
            break
    if best is None:
        raise InversionError(f"no harmonic count to try between {h_ref} and {max_h}; raise feedforward_max_harmonics")
    N, Xc, Uc, dyn, out = best
    if not (dyn <= tol and out <= tol):
        raise InversionError(f"the periodic inversion did not converge: residual {dyn:.3g} (dynamics) and "
                             f"{out:.3g} (outputs) at {N} harmonics, the most tried, against the tolerance {tol:g}; "
                             "raise the controller option feedforward_max_harmonics (or feedforward_tolerance), or "
                             "reduce the reference's amplitude")
    x_full = np.vstack([Xc, derivative_coefficients(Xc, omega)])
    lx = _pad(lin_x, N)
    return Inversion(omega=omega, harmonics=N, x=x_full, u=Uc, residual=dyn, output_residual=out, tolerance=tol,
                     convergence=tuple(steps), linear_x=lx, linear_u=_pad(lin_u, N), zeros=zeros,
                     reference_harmonics=h_ref)


def _pad(c: np.ndarray, N: int) -> np.ndarray:
    """Coefficients truncated or zero-padded to N harmonics."""
    out = np.zeros((c.shape[0], 2 * N + 1))
    k = min(c.shape[1], 2 * N + 1)
    out[:, :k] = c[:, :k]
    return out
