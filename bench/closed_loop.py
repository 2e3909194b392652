"""Closed-loop speed: a state-feedback model's first scenario, underact's compiled driver against SciPy (item 2).

underact: the generated driver (:func:`sim.run.build_driver`, :func:`sim.kinds.state_feedback.execute`), reduced
plant, the continuous design (the law, and the integrators' ẇ where the kind has them, at every Runge–Kutta
stage), RK4 at the scenario's step. Its time is the processor time of the stepping loop, which the driver measures
itself (``loop_cpu_s``, by ``clock()``), best of ``repeats`` runs, in two configurations: ``lean`` (contact force
and residuals only at the last step: the same computation as SciPy's) and ``monitored`` (the driver's default,
which ``underact sim`` runs: every step). The process wall time, start included, is recorded too. SciPy:
``solve_ivp`` (RK45, rtol 1e-9, atol 1e-12) on model.json's lambdified explicit reduced ODE (``x_kinematics``,
``xc_ddot``) with the same continuous law in NumPy (the kind's plug-in, :mod:`underact.bench.kinds`), best of two runs,
its lambdification timed apart and left out. A tighter DOP853 run (rtol 1e-12, atol 1e-14) says which of the two
is nearer the exact solution: fixed-step RK4 and adaptive RK45 at 1e-9 both carry their own truncation error, so
their final states differ by the larger of the two.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from underact.bench.kinds import ContinuousLaw
from underact.codegen.artefacts import ModelArtefact
from underact.codegen.spec import CodegenSpec
from underact.sim import metrics as sim_metrics
from underact.sim.kinds.state_feedback import Run, execute
from underact.sim.run import build_driver


@dataclass(frozen=True)
class ClosedLoop:
    """Seconds and final states [x; w] at t = T of each integration."""

    scenario: str
    law: str
    duration_s: float
    step_s: float
    steps_c: int
    c_loop_s: float
    c_loop_monitored_s: float
    c_process_s: float
    c_start_s: float
    scipy_s: float
    scipy_setup_s: float
    scipy_nfev: int
    tight_s: float
    final_c: tuple[float, ...]
    final_scipy: tuple[float, ...]
    final_tight: tuple[float, ...]
    c_duration_s: float
    c_status: str

    @property
    def speedup(self) -> float:
        """SciPy's integration time over the C loop's (lean: the same computation)."""
        return self.scipy_s / max(self.c_loop_s, 1e-9)

    @property
    def speedup_monitored(self) -> float:
        """The same against the driver's default loop (contact force and residuals at every step)."""
        return self.scipy_s / max(self.c_loop_monitored_s, 1e-9)

    @property
    def speedup_process(self) -> float:
        """SciPy's integration time over the C process's whole wall time (start, parsing, output)."""
        return self.scipy_s / self.c_process_s

    def differences(self) -> dict[str, float] | None:
        """Max-norm differences of the final states (None when SciPy ran a shorter horizon than the C)."""
        if abs(self.duration_s - self.c_duration_s) > 1e-9 * max(1.0, self.duration_s):
            return None
        c, s, t = (np.array(v) for v in (self.final_c, self.final_scipy, self.final_tight))
        return {"c_vs_scipy": float(np.max(np.abs(c - s))), "c_vs_tight": float(np.max(np.abs(c - t))),
                "scipy_vs_tight": float(np.max(np.abs(s - t)))}


@dataclass(frozen=True)
class CRun:
    """Best loop processor seconds (lean, monitored), best process wall seconds, process start, steps, final."""

    loop_s: float
    loop_monitored_s: float
    process_s: float
    start_s: float
    steps: int
    final: tuple[float, ...]
    status: str
    t_end: float


def c_run(model: ModelArtefact, run: Run, src: Path, work: Path, *, n_w: int, repeats: int) -> CRun:
    """Run the driver ``repeats`` times in each configuration, and once more writing the final row."""
    exe = build_driver(model.name, work.resolve(), src=src)
    csv = work / "closed_loop.csv"
    best = {0: float("inf"), 1: float("inf")}
    wall = float("inf")
    for _ in range(repeats):
        for monitor in (0, 1):
            t0 = time.perf_counter()
            status = execute(exe, run, None, log_every=10**9, monitor_every=monitor)
            if monitor == 0:
                wall = min(wall, time.perf_counter() - t0)
            best[monitor] = min(best[monitor], float(status["loop_cpu_s"]))
    start = float("inf")
    for _ in range(repeats):  # no arguments: the usage message, i.e. process start and exit
        t0 = time.perf_counter()
        subprocess.run([str(exe)], capture_output=True, check=False)
        start = min(start, time.perf_counter() - t0)
    status = execute(exe, run, csv, log_every=10**9, monitor_every=0)  # the last row only
    cols = sim_metrics.load_csv(csv)
    names = [f"x.{s.name}" for s in (*model.x, *model.xd)] + [f"w.{k}" for k, _ in model.outputs][:n_w]
    final = tuple(float(np.asarray(cols[n])[-1]) for n in names)
    return CRun(best[0], best[1], wall, start, int(status["steps"]), final, str(status["status"]),
                float(status["t_end"]))


def reduced_ode(model: ModelArtefact) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """ẋ = [x_kinematics; xc_ddot](x, u) of model.json, default parameters, lambdified once to ``math`` code."""
    vals = model.parameter_values()
    xs = [*model.x, *model.xd]
    us = sp.symbols(f"u0:{len(model.u)}", real=True)
    kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(model.xd)
    rhs = kin.col_join(model.matrix("xc_ddot")).subs(vals).subs(dict(zip(model.u, us, strict=True)))
    f = sp.lambdify([*xs, *us], list(rhs), modules="math", cse=True)
    return lambda x, u: np.array(f(*x, *u), dtype=float)


def scipy_closed_loop(model: ModelArtefact, law: ContinuousLaw, x0: np.ndarray, duration: float, *, rtol: float,
                      atol: float, method: str) -> Any:
    """The continuous closed loop [x; w] on the explicit reduced ODE, integrated by ``solve_ivp``."""
    f = reduced_ode(model)
    nx = len(x0)

    def rhs(t: float, s: np.ndarray) -> np.ndarray:
        u, wd = law.law(t, s[:nx], s[nx:])
        return np.concatenate([f(s[:nx], u), wd])

    s0 = np.concatenate([x0, np.zeros(law.n_w)])
    return solve_ivp(rhs, (0.0, duration), s0, method=method, rtol=rtol, atol=atol)


def run(model: ModelArtefact, spec: CodegenSpec, law: ContinuousLaw, law_name: str, src: Path, work: Path, *,
        duration: float | None = None, repeats: int = 3, rtol: float = 1e-9, atol: float = 1e-12) -> ClosedLoop:
    """Both integrations of the first scenario (``duration`` shortens the SciPy runs only, for tests)."""
    sc = spec.scenarios[0]
    r = Run(f"bench_{law_name}_continuous", law_name, "continuous", "reduced", sc.name)
    cr = c_run(model, r, src, work, n_w=law.n_w, repeats=repeats)
    T = sc.duration if duration is None else duration
    x0 = np.array(sc.x0, dtype=float)
    setup_s = float("inf")
    for _ in range(3):  # the lambdification alone, a run over 1 µs: the first warms SymPy's caches
        t0 = time.perf_counter()
        scipy_closed_loop(model, law, x0, 1e-6, rtol=rtol, atol=atol, method="RK45")
        setup_s = min(setup_s, time.perf_counter() - t0)
    scipy_s = float("inf")
    for _ in range(2 if repeats > 1 else 1):  # best of two, as the C is best of `repeats`
        t0 = time.perf_counter()
        sol = scipy_closed_loop(model, law, x0, T, rtol=rtol, atol=atol, method="RK45")
        scipy_s = min(scipy_s, time.perf_counter() - t0 - setup_s)
    t0 = time.perf_counter()
    tight = scipy_closed_loop(model, law, x0, T, rtol=1e-12, atol=1e-14, method="DOP853")
    tight_s = time.perf_counter() - t0 - setup_s
    return ClosedLoop(sc.name, law_name, T, sc.step, cr.steps, cr.loop_s, cr.loop_monitored_s, cr.process_s,
                      cr.start_s, scipy_s, setup_s, int(sol.nfev), tight_s, cr.final,
                      tuple(float(v) for v in sol.y[:, -1]), tuple(float(v) for v in tight.y[:, -1]),
                      cr.t_end, cr.status)
