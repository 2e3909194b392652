"""The closed loop at equal accuracy (issue 13 item 2): each integrator's time to end within 1e-10 of a reference.

On a state-feedback model's first scenario with its continuous design.

Reference: SciPy ``solve_ivp`` DOP853 at rtol 1e-13 (atol 1e-15) on model.json's explicit reduced ODE with the
kind's law in NumPy (:func:`bench.closed_loop.scipy_closed_loop`'s right-hand side). Every method integrates the
same closed loop [x; w] from the scenario's x0 over its duration and is compared at t = T in the max norm. Each
method walks a ladder of settings from cheap to expensive; the first whose final state is within ``target`` of
the reference is timed (best of ``repeats``; SciPy's RK45, seconds per run, best of two), and its error and
right-hand-side evaluations are recorded. A method whose ladder never gets there is reported with its best error.

- ``underact_rk4`` / ``underact_dopri5`` / ``underact_dop853``: the generated ``<p>_sim_batch`` (one run,
  :mod:`underact.sim.batch`), reduced plant, timed as the C call alone; RK4 over steps h, DOPRI5 and DOP853 over rtol
  (atol = rtol · 1e-3), all unmonitored (``monitor_dt`` < 0: the state checked at the end only, the same
  computation as the peers'); and ``underact_dopri5_monitored`` / ``underact_dop853_monitored``, the chosen
  setting with check points at every step end (contact force, divergence, residuals and error metrics there,
  counted in ``rhs_evals``): what ``<p>_sim_batch`` costs in a sweep. ``underact_rk4_at_step_monitored``: RK4 at
  the scenario's own step, every step checked (what the driver and the firmware-rate runs do), whether or not it
  meets the target. The library is built by the generated Makefile with the bench's compiler and ``OPT`` (default
  gcc -O2, what a user's ``make`` gives), recorded in the section as ``underact_build``.
  The same two for the full constrained plant (``underact_full_*``, constrained models): the full plant agrees
  with the reduced reference to ~1e-13 (Baumgarte-stabilised constraints), so the same target applies.
- ``casadi_cvodes`` / ``casadi_rk``: ``casadi.integrator`` over the same explicit expressions as one SX graph
  (:func:`codegen.casadi_backend.to_sx`, as the kernel rows do), the law from :func:`bench.kinds` plug-ins'
  ``symbolic_law``; CVODES over reltol (abstol = reltol · 1e-2), ``rk`` over its number of finite elements.
- ``scipy_rk45`` / ``scipy_dop853``: ``solve_ivp`` over rtol (atol = rtol · 1e-3), lambdification excluded.

The ratios are speed-ups at equal error: ``closed_loop_vs_casadi_cvodes`` = CVODES's time over the fastest
underact row that meets the target (RK4, DOPRI5 or DOP853, reduced plant, unmonitored),
``closed_loop_vs_scipy`` = RK45's over the same. CasADi runs as the installed library (its own build flags) with
the SX graph evaluated by its virtual machine, as a user calling ``casadi.integrator`` gets it. Timings are
machine-dependent.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from underact.bench.closed_loop import reduced_ode
from underact.bench.kinds import ContinuousLaw, SymbolicLaw
from underact.codegen.artefacts import ModelArtefact
from underact.codegen.casadi_backend import to_sx
from underact.codegen.spec import CodegenSpec
from underact.sim.batch import BatchSimulator, Integrator, Plant, RunStatus

TARGET = 1e-10
#: The generated Makefile's warning flags (codegen/templates), part of every underact row's build.
MAKE_WARN = "-std=c99 -Wall -Wextra -Wpedantic -Werror"


@dataclass(frozen=True)
class Row:
    """One method at the first setting of its ladder that meets the target (or its last, ``met`` False)."""

    method: str
    setting: str
    seconds: float
    error: float
    rhs_evals: int | None
    met: bool


@dataclass(frozen=True)
class Problem:
    """The closed loop every method integrates."""

    x0: np.ndarray        # [x0; w0 = 0]
    duration: float
    reference: np.ndarray
    reference_s: float


def _best(fn: Callable[[], Any], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _ladder(method: str, settings: Sequence[tuple[str, Callable[[], tuple[np.ndarray, int | None]]]],
            reference: np.ndarray, target: float, repeats: int) -> Row:
    """Walk the settings; time the first that meets the target (or report the last)."""
    row: Row | None = None
    for i, (label, fn) in enumerate(settings):
        final, nfev = fn()
        err = float(np.max(np.abs(final - reference))) if np.all(np.isfinite(final)) else float("inf")
        if err <= target or i == len(settings) - 1:
            row = Row(method, label, _best(fn, repeats), err, nfev, err <= target)
            break
    if row is None:  # an empty ladder
        raise ValueError(f"{method}: no settings to try")
    return row


def _underact(sim: BatchSimulator, problem: Problem, plant: Plant, law: int, *, step: float, target: float,
              repeats: int) -> list[Row]:
    """RK4, DOPRI5 and DOP853 ladders, unmonitored (the integration alone, as the peers); adaptive ones monitored.

    A monitored row repeats the chosen setting with check points at every step end (contact force, divergence,
    metrics): what a sweep runs.
    """
    base = sim.defaults(1, plant="full" if plant == Plant.FULL else "reduced", law=law)
    base = base.replace(duration=problem.duration, window=problem.duration, monitor_dt=-1.0)
    tag = "underact_full" if plant == Plant.FULL else "underact"
    ok = (RunStatus.OK, RunStatus.UNMONITORED)

    def runner(runs: Any) -> Callable[[], tuple[np.ndarray, int | None]]:
        prepared = sim.prepare(runs)

        def go() -> tuple[np.ndarray, int | None]:
            prepared.call()
            r = prepared.result()
            if r.status[0] not in ok:
                return np.full(len(problem.x0), np.nan), int(r.rhs_evals[0])
            return np.concatenate([r.x_final[0], r.w_final[0]])[: len(problem.x0)], int(r.rhs_evals[0])
        return go

    steps = [h for h in (step / k for k in (1, 2, 4, 8)) if abs(problem.duration / h - round(problem.duration / h))
             < 1e-6]
    rk4 = [(f"h={h:g}", runner(base.replace(h=h))) for h in steps]
    ladders = {Integrator.DOPRI5: (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 1e-9, 1e-10),
               Integrator.DOP853: (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 1e-8, 1e-9, 1e-10)}
    rows = [_ladder(f"{tag}_rk4", rk4, problem.reference, target, repeats)]
    for integ, tols in ladders.items():
        name = f"{tag}_{integ.name.lower()}"
        ladder = [(f"rtol={r:g}", runner(base.replace(integrator=int(integ), rtol=r, atol=r * 1e-3))) for r in tols]
        chosen = _ladder(name, ladder, problem.reference, target, repeats)
        r = float(chosen.setting.split("=")[1])
        monitored = [(chosen.setting, runner(base.replace(integrator=int(integ), rtol=r, atol=r * 1e-3,
                                                         monitor_dt=0.0)))]
        rows += [chosen, _ladder(f"{name}_monitored", monitored, problem.reference, target, repeats)]
    # The fixed-step run at the scenario's own step with every step checked (the driver's and firmware's rate).
    at_step = [(f"h={step:g}", runner(base.replace(h=step, monitor_dt=0.0)))]
    rows.append(_ladder(f"{tag}_rk4_at_step_monitored", at_step, problem.reference, target, repeats))
    return rows


def casadi_ode(model: ModelArtefact, law: SymbolicLaw) -> tuple[Any, Any, Any]:
    """(state, time, ẋ) SX of the closed loop [x; w] on model.json's explicit reduced ODE, default parameters."""
    vals = model.parameter_values()
    xs, n = law.x, len(law.x)
    S = ca.SX.sym("s", n + len(law.w))
    T = ca.SX.sym("t")
    env: dict[sp.Symbol, Any] = {s: S[i] for i, s in enumerate(xs)}
    env |= {s: S[n + j] for j, s in enumerate(law.w)}
    env[law.t] = T
    memo: dict[sp.Basic, Any] = {}
    u = [to_sx(sp.sympify(e), env, memo) for e in law.u]
    env_u = env | {s: u[i] for i, s in enumerate(model.u)}
    kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(model.xd)
    rhs = kin.col_join(model.matrix("xc_ddot")).subs(vals)
    memo_u: dict[sp.Basic, Any] = {}
    f = [to_sx(e, env_u, memo_u) for e in rhs] + [to_sx(sp.sympify(e), env, memo) for e in law.w_dot]
    return S, T, ca.vertcat(*f)


def _casadi(model: ModelArtefact, law: SymbolicLaw, problem: Problem, *, target: float,
            repeats: int) -> list[Row]:
    S, T, f = casadi_ode(model, law)
    dae = {"x": S, "t": T, "ode": f}

    def runner(solver: str, opts: dict[str, Any]) -> Callable[[], tuple[np.ndarray, int | None]]:
        F = ca.integrator("F", solver, dae, 0.0, problem.duration, opts)

        def go() -> tuple[np.ndarray, int | None]:
            out = np.array(F(x0=problem.x0)["xf"], dtype=float).ravel()
            nfev = F.stats().get("nfevals")
            return out, (int(nfev) if nfev is not None else None)
        return go

    cv = [(f"reltol={r:g}", runner("cvodes", {"reltol": r, "abstol": r * 1e-2, "max_num_steps": 10**7}))
          for r in (1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12)]
    n0 = max(int(round(problem.duration / 1e-3)), 1)
    rk = [(f"N={k * n0}", runner("rk", {"number_of_finite_elements": k * n0})) for k in (1, 2, 4)]
    return [_ladder("casadi_cvodes", cv, problem.reference, target, repeats),
            _ladder("casadi_rk", rk, problem.reference, target, 1 if repeats == 1 else 2)]


def _scipy_rhs(model: ModelArtefact, law: ContinuousLaw) -> Callable[[float, np.ndarray], np.ndarray]:
    f = reduced_ode(model)
    nx = len(model.x) + len(model.xd)

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        u, wd = law.law(t, s[:nx], s[nx:])
        return np.concatenate([f(s[:nx], u), wd])
    return rhs


def _scipy(rhs: Callable[[float, np.ndarray], np.ndarray], problem: Problem, *, target: float,
           repeats: int) -> list[Row]:
    def runner(method: str, rtol: float) -> Callable[[], tuple[np.ndarray, int | None]]:
        def go() -> tuple[np.ndarray, int | None]:
            sol = solve_ivp(rhs, (0.0, problem.duration), problem.x0, method=method, rtol=rtol, atol=rtol * 1e-3)
            return np.asarray(sol.y[:, -1]), int(sol.nfev)
        return go

    r = 1 if repeats == 1 else 2
    return [_ladder("scipy_rk45", [(f"rtol={t:g}", runner("RK45", t)) for t in (1e-9, 1e-10, 1e-11)],
                    problem.reference, target, r),
            _ladder("scipy_dop853", [(f"rtol={t:g}", runner("DOP853", t)) for t in (1e-9, 1e-10, 1e-11, 1e-12)],
                    problem.reference, target, r)]


def run(model: ModelArtefact, spec: CodegenSpec, law: ContinuousLaw, symbolic: SymbolicLaw, law_number: int,
        src: Path, work: Path, *, duration: float | None = None, repeats: int = 5, target: float = TARGET,
        cc: str = "gcc", opt: str = "-O2") -> dict[str, Any]:
    """Every method on the first scenario; the section of bench.json (rows, reference, ratios).

    ``cc`` and ``opt`` build the generated library (the generated Makefile's ``CC`` and ``OPT``).
    """
    sc = spec.scenarios[0]
    T = sc.duration if duration is None else duration
    rhs = _scipy_rhs(model, law)
    x0 = np.concatenate([np.array(sc.x0, dtype=float), np.zeros(law.n_w)])
    t0 = time.perf_counter()
    ref = solve_ivp(rhs, (0.0, T), x0, method="DOP853", rtol=1e-13, atol=1e-15)
    problem = Problem(x0, T, np.asarray(ref.y[:, -1]), time.perf_counter() - t0)
    sim = BatchSimulator.load(model.name, build=work / "lib", src=src, cc=cc, opt=opt)
    rows = _underact(sim, problem, Plant.REDUCED, law_number, step=sc.step, target=target, repeats=repeats)
    if spec.constrained:
        rows += _underact(sim, problem, Plant.FULL, law_number, step=sc.step, target=target, repeats=repeats)
    rows += _casadi(model, symbolic, problem, target=target, repeats=repeats)
    rows += _scipy(rhs, problem, target=target, repeats=repeats)
    by = {r.method: r for r in rows}
    fastest = min((by[f"underact_{k}"] for k in ("rk4", "dopri5", "dop853")), key=lambda r: (not r.met, r.seconds))
    ratios = {"closed_loop_vs_casadi_cvodes": by["casadi_cvodes"].seconds / fastest.seconds,
              "closed_loop_vs_scipy": by["scipy_rk45"].seconds / fastest.seconds}
    met_all = fastest.met and by["casadi_cvodes"].met and by["scipy_rk45"].met
    return {"scenario": sc.name, "duration_s": T, "target_error": target, "reference": "DOP853 rtol 1e-13",
            "reference_s": problem.reference_s, "rows": [asdict(r) for r in rows], "underact_fastest": fastest.method,
            "ratios": ratios, "ratios_at_equal_error": met_all,
            "underact_build": {"cc": cc, "flags": f"{MAKE_WARN} {opt} -fPIC (the generated Makefile's CFLAGS)"}}
