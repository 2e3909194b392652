"""The arrays of the batched closed loops (:mod:`underact.sim.batch`): runs in, results out, plain NumPy.

:class:`RunArrays` (N runs, one row each) and :class:`BatchResult` (N outcomes) travel between processes; the
statuses, integrators and plants are the IntEnums the generated ``<p>_batch.h`` is rendered from
(:mod:`underact.codegen.layout_batch`).
"""

from __future__ import annotations

import ctypes as ct
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from underact.codegen.errors import CodegenError
from underact.codegen.layout_batch import Integrator, Plant, RunStatus

_Arr = np.ndarray

__all__ = ["MAX_COUNT", "REJECT_REASONS", "SCALAR_SETTINGS", "BatchInputError", "BatchResult", "Integrator", "Plant",
           "RunArrays", "RunStatus", "check_shape", "np_dtype"]


class BatchInputError(CodegenError):
    """A batch that cannot run: wrong shape, non-finite or non-physical entry, bad tolerance (one line, exit 2)."""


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
        rtol, atol: (N,) DOPRI5 / DOP853 tolerances (> 0; unused by RK4).
        duration: (N,) simulated time, s.
        window: (N,) the error metrics cover t ≥ duration − window (≥ duration: the whole run).
        monitor_dt: (N,) largest spacing of the check points (contact force, divergence, metrics): RK4 checks
            every step; DOPRI5 / DOP853 check every accepted step's end and dense-output points in between so that no
            two are further apart than this (0: step ends only); < 0: the end only (status UNMONITORED, for
            timing the integration alone).
        traj_dt: (N,) spacing of the recorded trajectory rows (0: none).
        max_steps: (N,) adaptive step limit (accepted + rejected; <= 0: 10^7), status STEP_FAILED when reached.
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
        """Flat 1-D columns (``x_final.p_Ox``, ``err_rms.p_Ox``, ``status`` as text, ...) for a table."""
        out: dict[str, _Arr] = {"status": np.array([RunStatus(int(v)).name.lower() for v in self.status]),
                                "reject_code": self.reject_code, "t_end": self.t_end, "fn_min": self.fn_min,
                                "mu_max": self.mu_max, "steps": self.steps, "rejected_steps": self.rejected_steps,
                                "rhs_evals": self.rhs_evals}
        for key in ("x_final", "w_final", "err_rms", "err_max", "u_peak"):
            a = getattr(self, key)
            for j, name in enumerate(self.names.get(key, ())):
                out[f"{key}.{name}"] = a[:, j]
        return out


#: reject_code of a REJECTED run: 1..n_params name a parameter ``<p>_params_check`` refused (its number);
#: these larger codes name the other fields.
REJECT_REASONS = {1000: "x0 not finite", 1001: "duration not finite and > 0", 1002: "h not finite and > 0",
                  1003: "rtol not finite and >= 10 eps", 1004: "atol not finite and > 0", 1005: "unknown integrator",
                  1006: "unknown plant (or full plant of an unconstrained model)", 1007: "noise on a continuous run",
                  1008: "noise_std, dist, window or traj_dt not finite and >= 0, or monitor_dt not finite",
                  1009: "Ts not finite and >= 0, or (RK4) no multiple of h", 1010: "a gain of the config not finite",
                  1011: "params cache stale",
                  1012: "more RK4 steps (duration / h), samples (duration / Ts) or adaptive check points "
                        "(duration / monitor_dt) than a long counts (MAX_COUNT)",
                  1013: "traj_dt asks for more rows (floor(duration / traj_dt) + 1) than the trajectory holds"}


#: ``<P>_SIM_MAX_COUNT``: the most RK4 steps, samples or trajectory rows of one run (what a C long counts and a
#: double indexes exactly).
MAX_COUNT = float(min(2 ** (8 * ct.sizeof(ct.c_long) - 1) - 2, 2 ** 53))


def np_dtype(struct: Any) -> np.dtype:
    """The NumPy structured dtype with the layout of a ctypes Structure (offsets and padding included)."""
    kinds = {ct.c_double: "f8", ct.c_longlong: "i8", ct.c_long: "i8", ct.c_int: "i4", ct.c_ulong: "u8"}
    names: list[str] = []
    formats: list[Any] = []
    offsets: list[int] = []
    for name, typ in struct._fields_:
        if hasattr(typ, "_length_"):
            formats.append((kinds[typ._type_], (typ._length_,)))
        else:
            formats.append(kinds[typ])
        names.append(name)
        offsets.append(getattr(struct, name).offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": ct.sizeof(struct)})


def check_shape(name: str, a: _Arr, shape: tuple[int, ...]) -> None:
    """Refuse a batch field whose shape is not one row per run."""
    if a.shape != shape:
        raise BatchInputError(f"batch field {name} has shape {a.shape}, expected {shape}; give one row per run")
