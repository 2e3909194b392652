"""Batched closed loops through the generated ``<p>_sim_batch`` (``<p>_batch.{h,c}``): arrays in, arrays out.

One call runs N closed loops of one model in C, each with its own parameters, initial state, controller (design
variant, law, sample time, gains), measurement noise (std per state entry and seed; applied to the controller's
samples), constant input disturbance, duration and integrator (fixed-step RK4, or Dormand–Prince 5(4) with
rtol/atol). Each run returns a status (:class:`RunStatus`) and metrics accumulated online (:class:`BatchResult`),
optionally a decimated trajectory. Nothing here is model-specific: the layout of every struct follows from
model.json and design.json, and is checked against the sizes the compiled library reports.

Typical use (the sweep stage builds its chunks this way)::

    sim = BatchSimulator.load("ball_beam")               # builds build/<model>/batch/lib<model>.so if needed
    runs = sim.defaults(100, plant="full", law="46", variant="continuous")
    runs = runs.with_params(m_O=np.linspace(0.7, 1.3, 100) * sim.param_defaults["m_O"])
    res = sim.run(runs)                                   # BatchResult: res.status, res.err_rms, ...
    table = res.columns()                                 # flat dict of 1-D arrays (pandas.DataFrame(table))

Bad input (a shape that does not match, a non-finite entry, a parameter that ``<p>_params_check`` refuses, a
tolerance ≤ 0, noise on a continuous design) raises :class:`BatchInputError` with one line naming the run, the
field and the fix, before anything runs. The C side checks the same again and reports ``RunStatus.REJECTED`` for
callers that use it directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np

from codegen.artefacts import DesignArtefact, ModelArtefact
from codegen.errors import CodegenError

ROOT = Path(__file__).resolve().parent.parent

_Arr = np.ndarray


class BatchInputError(CodegenError):
    """A batch that cannot run: wrong shape, non-finite or non-physical entry, bad tolerance (one line, exit 2)."""


class RunStatus(IntEnum):
    """``<P>_SIM_*`` status of one run (``<p>_batch.h``)."""

    OK = 0
    CONTACT_LOST = 1   # the normal force reached 0; t_end is where (located inside the step)
    DIVERGED = 2       # |x - x0| >= the divergence limit, or a non-finite state; t_end is the check point
    REJECTED = 3       # the run's input was refused before integrating (reject_code says which field)
    STEP_FAILED = 4    # the adaptive step size underflowed or max_steps was reached; t_end is where


class Integrator(IntEnum):
    """``<P>_SIM_RK4`` / ``<P>_SIM_DOPRI5``."""

    RK4 = 0
    DOPRI5 = 1


class Plant(IntEnum):
    """``<P>_SIM_REDUCED`` / ``<P>_SIM_FULL`` (the full constrained plant, constrained models only)."""

    REDUCED = 0
    FULL = 1


#: Fields of ``<p>_sim_settings_t`` that are one number per run (besides x0, dist and noise_std).
SCALAR_SETTINGS = ("h", "rtol", "atol", "duration", "window", "monitor_dt", "traj_dt")


@dataclass(frozen=True)
class RunArrays:
    """N runs, one row each. Every array has N rows; build with :meth:`BatchSimulator.defaults`.

    Attributes:
        params: (N, n_params) physical parameters in model.json's order (:attr:`BatchSimulator.param_names`);
            parameters defined by others (``<p>_params_update_derived``) are recomputed unless ``keep_derived``.
        x0: (N, nx) initial reduced state [x_c; ẋ_c]; integrators start at zero, the full plant at z(x0).
        variant: (N,) design variant index (design.json's order, continuous first).
        law: (N,) C law number (lq_servo: 44 or 46; lqr: 0).
        Ts: (N,) controller sample time, s: 0 integrates the continuous law with the plant; NaN keeps the
            variant's own (0 for the continuous design).
        gains: (N, n_gains) flat gains (:attr:`BatchSimulator.gain_layout`), or None for the variant's own.
        noise_std: (N, nx) measurement noise std on each entry of x at the controller's samples (sampled
            designs only; a continuous run with noise is refused).
        seed: (N,) seed of each run's noise generator (uint64).
        dist: (N, nu) constant input disturbance added to the controller's command.
        plant: (N,) :class:`Plant`.
        integrator: (N,) :class:`Integrator`.
        h: (N,) RK4 step, s; also the Baumgarte time scale of the full plant (α = β = c/h, the same ODE for both
            integrators) and the adaptive integrator's first step.
        rtol, atol: (N,) DOPRI5 tolerances (> 0; unused by RK4).
        duration: (N,) simulated time, s.
        window: (N,) the error metrics cover t ≥ duration − window (≥ duration: the whole run).
        monitor_dt: (N,) largest spacing of the check points (contact force, divergence, metrics): RK4 checks
            every step; DOPRI5 checks every accepted step's end and dense-output points in between so that no
            two are further apart than this (0: step ends only).
        traj_dt: (N,) spacing of the recorded trajectory rows (0: none).
        max_steps: (N,) step limit (accepted + rejected), status STEP_FAILED when reached.
        keep_derived: take ``params`` as given, without ``<p>_params_update_derived``.
    """

    params: _Arr
    x0: _Arr
    variant: _Arr
    law: _Arr
    Ts: _Arr
    noise_std: _Arr
    seed: _Arr
    dist: _Arr
    plant: _Arr
    integrator: _Arr
    h: _Arr
    rtol: _Arr
    atol: _Arr
    duration: _Arr
    window: _Arr
    monitor_dt: _Arr
    traj_dt: _Arr
    max_steps: _Arr
    gains: _Arr | None = None
    keep_derived: bool = False

    @property
    def n(self) -> int:
        """The number of runs."""
        return int(self.x0.shape[0])

    def with_params(self, names: Sequence[str] | None = None, **values: Any) -> RunArrays:
        """A copy with the named parameter columns replaced (scalars broadcast to every run)."""
        raise NotImplementedError  # replaced below by BatchSimulator-aware code (needs the names)

    def take(self, index: Any) -> RunArrays:
        """The runs selected by a NumPy index (a slice, an index array, a mask): one chunk of a sweep."""
        kw: dict[str, Any] = {}
        for f in self.__dataclass_fields__:
            v = getattr(self, f)
            kw[f] = v[index] if isinstance(v, np.ndarray) else v
        return RunArrays(**kw)

    def replace(self, **changes: Any) -> RunArrays:
        """``dataclasses.replace`` with scalars broadcast to N rows."""
        out: dict[str, Any] = {}
        for k, v in changes.items():
            cur = getattr(self, k)
            if isinstance(cur, np.ndarray) and np.ndim(v) == 0:
                out[k] = np.full(cur.shape, v, dtype=cur.dtype)
            else:
                out[k] = np.asarray(v) if isinstance(cur, np.ndarray) or v is not None else v
        return replace(self, **out)


@dataclass(frozen=True)
class BatchResult:
    """The outcome of N runs (arrays with N rows).

    Attributes:
        status: (N,) :class:`RunStatus` values.
        reject_code: (N,) for REJECTED runs, what was refused (:data:`REJECT_REASONS`); 0 otherwise.
        t_end: (N,) time reached: the duration, or where the run stopped (a contact loss located in its step).
        x_final: (N, nx) reduced state at t_end.
        w_final: (N, ny) controller integrators at t_end (lq_servo; zero columns for lqr).
        err_rms, err_max: (N, ne) RMS and max |e| over the window of each error of :attr:`BatchSimulator.errors`
            (lq_servo: r(t) − y(x) per output; lqr: x − x_eq per design state), on the check points
            (trapezoidal in time for the RMS).
        fn_min, mu_max: (N,) least normal force and largest |tangential / normal| of the contact frame over the
            check points (NaN for a model without contact).
        u_peak: (N, nu) largest |u| applied (disturbance included).
        steps, rejected_steps, rhs_evals: (N,) integrator counters (accepted steps, rejected steps, plant
            right-hand side evaluations including the check points').
        traj: (N, rows, 1 + nx + ny + nu) rows [t, x, w, u], or None; traj_rows: (N,) rows written.
    """

    status: _Arr
    reject_code: _Arr
    t_end: _Arr
    x_final: _Arr
    w_final: _Arr
    err_rms: _Arr
    err_max: _Arr
    fn_min: _Arr
    mu_max: _Arr
    u_peak: _Arr
    steps: _Arr
    rejected_steps: _Arr
    rhs_evals: _Arr
    traj: _Arr | None = None
    traj_rows: _Arr | None = None
    names: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def columns(self) -> dict[str, _Arr]:
        """Flat 1-D columns (``x_final_p_Ox``, ``err_rms_p_Ox``, ``status`` as text, ...) for a table."""
        raise NotImplementedError  # implemented with the C binding below


#: reject_code of a REJECTED run: 1..n_params name a parameter ``<p>_params_check`` refused (its number);
#: these larger codes name the other fields.
REJECT_REASONS = {1000: "x0 not finite", 1001: "duration not finite and > 0", 1002: "h not finite and > 0",
                  1003: "rtol not finite and > 0", 1004: "atol not finite and > 0", 1005: "unknown integrator",
                  1006: "unknown plant (or full plant of an unconstrained model)", 1007: "noise on a continuous run",
                  1008: "noise_std, dist or window not finite and >= 0", 1009: "Ts not a multiple of h (RK4)",
                  1010: "controller config not finite", 1011: "params cache stale"}


class BatchSimulator:
    """The compiled batch library of one model, with the layouts of its structs (see the module docstring)."""

    def __init__(self, lib_path: Path, model: ModelArtefact, design: DesignArtefact) -> None:
        """Bind ``lib_path`` (a ``lib<model>.so`` built from the generated C of ``model`` and ``design``)."""
        raise NotImplementedError

    @classmethod
    def load(cls, name: str, *, generated: Path = ROOT / "generated", build: Path | None = None,
             src: Path | None = None, cc: str = "gcc") -> BatchSimulator:
        """Build (make, double) ``generated/<name>/c`` into ``build`` (default build/<name>/batch) and bind it."""
        raise NotImplementedError

    def defaults(self, n: int, *, plant: str = "full", law: str | int | None = None,
                 variant: str | int | None = None, scenario: str | None = None,
                 integrator: str = "rk4", rtol: float = 1e-9, atol: float = 1e-12) -> RunArrays:
        """N copies of a scenario's run (default: the model's default scenario), as the driver would run it."""
        raise NotImplementedError

    def run(self, runs: RunArrays, *, traj_rows: int = 0) -> BatchResult:
        """Check the runs (one-line :class:`BatchInputError`) and run them all in one ``<p>_sim_batch`` call."""
        raise NotImplementedError


def _check_shape(name: str, a: _Arr, shape: tuple[int, ...]) -> None:
    if a.shape != shape:
        raise BatchInputError(f"batch field {name} has shape {a.shape}, expected {shape}; give one row per run")

