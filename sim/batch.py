"""Batched closed loops through the generated ``<p>_sim_batch`` (``<p>_batch.{h,c}``): arrays in, arrays out.

One call runs N closed loops of one model in C, each with its own parameters, initial state, controller (design
variant, law, sample time, gains), measurement noise (std per state entry and seed; applied to the controller's
samples), constant input disturbance, duration and integrator (fixed-step RK4, or Dormand–Prince 5(4) with
rtol/atol). Each run returns a status (:class:`RunStatus`) and metrics accumulated online (:class:`BatchResult`),
optionally a decimated trajectory. Nothing here is model-specific: the layout of every struct follows from
model.json and design.json, and is checked against the sizes the compiled library reports.

Typical use (the sweep stage builds its chunks this way)::

    sim = BatchSimulator.load(name)                      # builds build/<name>/batch/lib<name>.so if needed
    runs = sim.defaults(100, plant="full", law="46", variant="continuous")   # an lq_servo model's law names
    m = sim.param_names[0]                                # a parameter, scaled by ±30 % over the runs
    runs = sim.with_params(runs, **{m: np.linspace(0.7, 1.3, 100) * sim.param_defaults[m]})
    runs = runs.replace(Ts=0.01, noise_std=1e-4, window=10.0)  # scalars broadcast; Ts=0: continuous
    res = sim.run(runs)                                   # BatchResult: res.status, res.err_rms, ...
    chunk = sim.run(runs.take(slice(0, 50)))              # a chunk of a sweep: the same rows, bit for bit
    table = res.columns()                                 # flat dict of 1-D arrays (pandas.DataFrame(table))

A :class:`BatchSimulator` holds a loaded shared library: make one per process (per Dask worker, say) with
:meth:`BatchSimulator.load`; :class:`RunArrays` and :class:`BatchResult` are plain NumPy and travel between
processes. The library is built once per build folder (make's timestamps); concurrent first builds into the same
folder should be avoided (build it once before starting workers).

Bad input (a shape that does not match, a non-finite entry, a parameter that ``<p>_params_check`` refuses, a
tolerance ≤ 0, noise on a continuous design) raises :class:`BatchInputError` with one line naming the run, the
field and the fix, before anything runs. The C side checks the same again and reports ``RunStatus.REJECTED`` for
callers that use it directly.
"""

from __future__ import annotations

import ctypes as ct
from dataclasses import dataclass, field, replace
from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import kinds as registry_kinds
from underact.base import project
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.errors import CodegenError
from underact.codegen.spec import CodegenSpec, spec_of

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
    UNMONITORED = 5    # reached the duration with monitor_dt < 0: checked at the end only


class Integrator(IntEnum):
    """``<P>_SIM_RK4`` / ``<P>_SIM_DOPRI5`` / ``<P>_SIM_DOP853``."""

    RK4 = 0
    DOPRI5 = 1   # Dormand-Prince 5(4), dense output of order 4
    DOP853 = 2   # Dormand-Prince 8(5,3), dense output of order 7: fewer evaluations at tight tolerances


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


def _np_dtype(struct: Any) -> np.dtype:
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


class BatchSimulator:
    """The compiled batch library of one model, with the layouts of its structs (see the module docstring).

    Only the double build is bound (the float build of the same C compiles and is tested by the C tests).
    """

    def __init__(self, lib_path: Path, model: ModelArtefact, design: DesignArtefact) -> None:
        """Bind ``lib_path`` (a ``lib<model>.so`` built from the generated C of ``model`` and ``design``)."""
        from underact.codegen import kinds

        if not registry_kinds.get(design.kind).state_feedback:
            raise BatchInputError(f"model {model.name!r} has a {design.kind!r} controller; batched closed loops "
                                  "exist for the state-feedback kinds (lq_servo, lqr)")
        self.model, self.design, self.path = model, design, lib_path
        self.spec: CodegenSpec = spec_of(model)
        self._lib = ct.CDLL(str(lib_path))
        p = self.prefix = model.name
        self.param_names = tuple(q.name for q in model.parameters)
        self.param_defaults = {q.name: float(q.numeric) for q in model.parameters}
        self.state_names = tuple(s.name for s in (*model.x, *model.xd))
        self.input_names = tuple(s.name for s in model.u)
        self.nx, self.nu = len(self.state_names), len(self.input_names)
        self.servo = design.kind == "lq_servo"
        self.ny = len(model.outputs) if self.servo else 0
        self.constrained = self.spec.constrained
        self.contact = self.constrained and self.spec.contact_frame is not None
        nxx, nu = self.nx, self.nu
        if self.servo:
            self.errors = tuple(k for k, _ in model.outputs)
            self.gain_layout: tuple[tuple[str, int, int], ...] = (("K_F", nu, nxx), ("K_I", nu, self.ny))
        else:
            self.errors = tuple(self.state_names[i] for i in design.kept)
            self.gain_layout = (("K", nu, len(design.kept)),)
        self.ne = len(self.errors)
        self.n_gains = sum(r * c for _, r, c in self.gain_layout)
        self.laws = dict(kinds.module(design.kind).LAWS)
        self.variants = tuple(g.label for g in design.variants)
        self.variant_Ts = tuple(float(g.Ts or 0.0) for g in design.variants)
        self.traj_cols = 1 + (2 * len(model.q) if self.constrained else 0) + nxx + self.ny + nu
        self.ncache = max(int(self._fn("params_cache_size", ct.c_int)()), 1)
        self.params_width = len(self.param_names) + self.ncache
        d = ct.c_double
        self._Settings = type("Settings", (ct.Structure,), {"_fields_": [
            ("x0", d * nxx), ("dist", d * nu), ("noise_std", d * nxx), ("h", d), ("rtol", d), ("atol", d),
            ("duration", d), ("window", d), ("monitor_dt", d), ("traj_dt", d), ("seed", ct.c_ulong),
            ("max_steps", ct.c_long), ("plant", ct.c_int), ("integrator", ct.c_int)]})
        res: list[tuple[str, Any]] = [("x_final", d * nxx)]
        if self.servo:
            res.append(("w_final", d * self.ny))
        if self.contact:
            res += [("fn_min", d), ("mu_max", d)]
        if self.constrained:
            res += [("residual_max", d), ("velocity_residual_max", d)]
        res += [("err_rms", d * max(self.ne, 1)), ("err_max", d * max(self.ne, 1)), ("u_min", d * nu),
                ("u_max", d * nu), ("t_end", d), ("steps", ct.c_long), ("rejected_steps", ct.c_long),
                ("rhs_evals", ct.c_long), ("traj_rows", ct.c_long), ("status", ct.c_int), ("reject_code", ct.c_int)]
        self._Result = type("Result", (ct.Structure,), {"_fields_": res})
        for what, typ in (("settings", self._Settings), ("result", self._Result)):
            size = int(self._fn(f"sim_{what}_size", ct.c_size_t)())
            if size != ct.sizeof(typ):
                raise BatchInputError(f"{lib_path}: <{p}>_sim_{what}_t has {size} bytes, the binding lays out "
                                      f"{ct.sizeof(typ)}; regenerate the C (`make codegen`) and rebuild")
        self._settings_dtype = _np_dtype(self._Settings)
        self._result_dtype = _np_dtype(self._Result)
        self.config_size = int(self._fn("ctrl_config_size", ct.c_size_t)())

    def _fn(self, name: str, restype: Any = None) -> Any:
        f = getattr(self._lib, f"{self.prefix}_{name}")
        f.restype = restype
        return f

    @classmethod
    def load(cls, name: str, *, generated: Path | None = None, build: Path | None = None,
             src: Path | None = None, cc: str = "gcc", opt: str = "-O2") -> BatchSimulator:
        """Build (make, double) ``generated/<name>/c`` into ``build`` (default build/<name>/batch) and bind it.

        ``generated`` and ``build`` default to the project folder's (:mod:`underact.base.project`).

        ``cc`` and ``opt`` are the generated Makefile's ``CC`` and ``OPT`` (its default -O2 is what ``make`` gives).
        """
        from underact.codegen.build import BuildConfig, make

        folder = (generated or project.generated()) / name
        model = load_model(folder / "model.json")
        design = load_design_for(folder / "design.json", model)
        src = src or folder / "c"
        if not (src / "Makefile").is_file():
            raise CodegenError(f"{src} has no generated sources; run `make codegen` first")
        bdir = (build or project.build() / name / "batch").resolve()
        lib = bdir / f"lib{name}.so"
        make(src, bdir, BuildConfig(cc=cc, opt=opt), str(lib))
        return cls(lib, model, design)

    # Runs --------------------------------------------------------------------------------------------------
    def defaults(self, n: int, *, plant: str = "full", law: str | int | None = None,
                 variant: str | int | None = None, scenario: str | None = None,
                 integrator: str = "rk4", rtol: float = 1e-9, atol: float = 1e-12) -> RunArrays:
        """N copies of a scenario's run (default: the model's default scenario), as the driver would run it.

        ``law`` is a law name of the kind (lq_servo: "44", "46"; lqr: "lqr") or its C number (default: the
        last); ``variant`` a design label or index (default 0, the continuous design); ``plant`` "full"
        (constrained models; "reduced" otherwise) or "reduced"; ``integrator`` "rk4", "dopri5" or "dop853".
        Seeds 0..n−1.
        """
        if n < 1:
            raise BatchInputError(f"a batch needs at least one run, not {n}")
        scs = self.spec.scenarios
        if scenario is None:
            sc = next((s for s in scs if s.default), scs[0])
        else:
            found = [s for s in scs if s.name == scenario]
            if not found:
                raise BatchInputError(f"unknown scenario {scenario!r} (scenarios: {', '.join(s.name for s in scs)})")
            sc = found[0]
        if plant not in ("full", "reduced"):
            raise BatchInputError(f"unknown plant {plant!r}; use 'full' or 'reduced'")
        pl = Plant.FULL if plant == "full" and self.constrained else Plant.REDUCED
        lawno = self._law(law)
        vi = self._variant(variant)
        integ = self._integrator(integrator)
        P0 = np.array([self.param_defaults[k] for k in self.param_names])

        def col(v: float, dtype: Any = float) -> _Arr:
            return np.full(n, v, dtype=dtype)

        return RunArrays(
            params=np.tile(P0, (n, 1)), x0=np.tile(np.asarray(sc.x0, dtype=float), (n, 1)),
            variant=col(vi, np.int64), law=col(lawno, np.int64), Ts=col(np.nan), noise_std=np.zeros((n, self.nx)),
            seed=np.arange(n, dtype=np.uint64), dist=np.zeros((n, self.nu)), plant=col(int(pl), np.int64),
            integrator=col(int(integ), np.int64), h=col(sc.step), rtol=col(rtol), atol=col(atol),
            duration=col(sc.duration), window=col(sc.duration), monitor_dt=col(sc.step), traj_dt=col(0.0),
            max_steps=col(0, np.int64))

    def _law(self, law: str | int | None) -> int:
        if law is None:
            return list(self.laws.values())[-1]
        if isinstance(law, str):
            if law not in self.laws:
                raise BatchInputError(f"unknown law {law!r} (laws of {self.design.kind}: {', '.join(self.laws)})")
            return self.laws[law]
        if int(law) not in self.laws.values():
            raise BatchInputError(f"unknown law number {law} (laws: {self.laws})")
        return int(law)

    def _variant(self, variant: str | int | None) -> int:
        if variant is None:
            return 0
        if isinstance(variant, str):
            if variant not in self.variants:
                raise BatchInputError(f"unknown design variant {variant!r} (variants: {', '.join(self.variants)})")
            return self.variants.index(variant)
        if not 0 <= int(variant) < len(self.variants):
            raise BatchInputError(f"design variant {variant} out of range 0..{len(self.variants) - 1}")
        return int(variant)

    @staticmethod
    def _integrator(name: str) -> Integrator:
        try:
            return Integrator[name.upper()]
        except KeyError as e:
            raise BatchInputError(f"unknown integrator {name!r}; use 'rk4', 'dopri5' or 'dop853'") from e

    def with_params(self, runs: RunArrays, **values: Any) -> RunArrays:
        """A copy of ``runs`` with the named parameter columns replaced (a scalar or one value per run)."""
        P = runs.params.copy()
        for k, v in values.items():
            if k not in self.param_names:
                raise BatchInputError(f"model {self.prefix!r} has no parameter {k!r} (parameters: "
                                      f"{', '.join(self.param_names)})")
            P[:, self.param_names.index(k)] = v
        return replace(runs, params=P)

    def default_gains(self, variant: str | int = 0, law: str | int | None = None) -> _Arr:
        """The flat gains (:attr:`gain_layout`) of a design variant."""
        cfg = self._configs(np.array([self._variant(variant)]), np.array([self._law(law)]))
        g = np.zeros(self.n_gains)
        self._fn("sim_config_gains")(ct.c_void_p(cfg.ctypes.data), g.ctypes.data_as(ct.c_void_p))
        return g

    def _configs(self, variant: _Arr, law: _Arr) -> _Arr:
        n, size = len(variant), self.config_size
        buf = np.zeros(n * size + 64, dtype=np.uint8)
        base = buf.ctypes.data
        off = (-base) % 16  # the struct's alignment (at most that of long double)
        init = self._fn("ctrl_config_init", ct.c_int)
        for i in range(n):
            if init(ct.c_void_p(base + off + i * size), int(variant[i]), int(law[i])) != 0:
                raise BatchInputError(f"run {i}: unknown controller variant {variant[i]} or law {law[i]}")
        return buf[off:off + n * size]

    def _check(self, runs: RunArrays, *, traj_rows: int = 0) -> None:
        n = runs.n
        shapes: dict[str, tuple[int, ...]] = {"params": (n, len(self.param_names)), "x0": (n, self.nx),
                                              "noise_std": (n, self.nx), "dist": (n, self.nu)}
        shapes |= {k: (n,) for k in ("variant", "law", "Ts", "seed", "plant", "integrator", "max_steps",
                                     *SCALAR_SETTINGS)}
        if runs.gains is not None:
            shapes["gains"] = (n, self.n_gains)
        for k, shape in shapes.items():
            _check_shape(k, np.asarray(getattr(runs, k)), shape)

        def first_bad(name: str, ok: _Arr, want: str) -> None:
            bad = np.flatnonzero(~np.asarray(ok).reshape(n, -1).all(axis=1))
            if bad.size:
                i = int(bad[0])
                val = np.asarray(getattr(runs, name))[i]
                raise BatchInputError(f"run {i} (and {bad.size - 1} more): {name} = {val} must be {want}; "
                                      "fix that row of the batch")

        for k in ("params", "x0", "dist", "h", "duration"):
            first_bad(k, np.isfinite(getattr(runs, k)), "finite")
        first_bad("monitor_dt", np.isfinite(runs.monitor_dt), "finite (< 0: check the end only)")
        for k in ("noise_std", "window", "traj_dt"):
            v = np.asarray(getattr(runs, k))
            first_bad(k, np.isfinite(v) & (v >= 0), "finite and >= 0")
        for k in ("h", "duration"):
            first_bad(k, np.asarray(getattr(runs, k)) > 0, "> 0")
        first_bad("integrator", np.isin(runs.integrator, [int(v) for v in Integrator]),
                  "0 (rk4), 1 (dopri5) or 2 (dop853)")
        plants = [int(v) for v in Plant] if self.constrained else [int(Plant.REDUCED)]
        first_bad("plant", np.isin(runs.plant, plants), f"one of {plants} (1, full, for constrained models only)")
        adaptive = runs.integrator != int(Integrator.RK4)
        for k in ("rtol", "atol"):
            v = np.asarray(getattr(runs, k))
            first_bad(k, ~adaptive | (np.isfinite(v) & (v > 0)), "finite and > 0 (a tolerance <= 0 cannot be met)")
        first_bad("rtol", ~adaptive | (runs.rtol >= 10 * np.finfo(float).eps),
                  f"at least 10 eps = {10 * np.finfo(float).eps:.3g} (double cannot resolve less)")
        first_bad("variant", (runs.variant >= 0) & (runs.variant < len(self.variants)),
                  f"a design index in 0..{len(self.variants) - 1}")
        first_bad("law", np.isin(runs.law, list(self.laws.values())), f"a law number of {sorted(self.laws.values())}")
        Ts = self._effective_Ts(runs)
        first_bad("Ts", np.isfinite(Ts) & (Ts >= 0), "finite and >= 0 (NaN: the variant's own)")
        first_bad("noise_std", (Ts > 0) | (runs.noise_std.max(axis=1) == 0),
                  "0 for a continuous run (Ts = 0; noise is applied at the controller's samples)")
        ratio = np.round(np.where(Ts > 0, Ts, 1.0) / runs.h)
        multiple = (ratio >= 1) & (np.abs(ratio * runs.h - Ts) <= 1e-4 * Ts)
        first_bad("Ts", adaptive | (Ts == 0) | multiple, "a multiple of h for an RK4 run (or use dopri5 / dop853)")
        # Counts the C keeps in a long (<P>_SIM_MAX_COUNT; reject codes 1012 and 1013): steps, samples, rows.
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            steps = np.floor(runs.duration / runs.h + 0.5)
            samples = np.where(Ts > 0, np.ceil(runs.duration / np.where(Ts > 0, Ts, 1.0)), 0.0)
            first_bad("h", adaptive | (steps < MAX_COUNT), f"at least duration / {MAX_COUNT:.17g} for an RK4 run "
                      "(more steps than the C counts); give a larger h or a shorter duration")
            first_bad("Ts", samples < MAX_COUNT, f"at least duration / {MAX_COUNT:.17g} (more samples than the C "
                      "counts); give a larger Ts or a shorter duration")
            checks = np.where(adaptive & (runs.monitor_dt > 0), np.ceil(runs.duration / runs.monitor_dt), 0.0)
            first_bad("monitor_dt", checks < MAX_COUNT, f"<= 0 or at least duration / {MAX_COUNT:.17g} for an "
                      "adaptive run (more check points than the C counts); give a larger monitor_dt")
            if traj_rows > 0:
                dt = np.where(adaptive, runs.traj_dt, np.maximum(np.floor(runs.traj_dt / runs.h + 0.5), 1) * runs.h)
                first_bad("traj_dt", (runs.traj_dt == 0) | (np.floor(runs.duration / dt * (1 + 1e-9)) + 1 <= traj_rows),
                          f"0 or large enough that its rows, floor(duration / traj_dt) + 1, fit traj_rows = "
                          f"{traj_rows}; give a larger traj_dt or more traj_rows")
        if runs.gains is not None:
            first_bad("gains", np.isfinite(runs.gains), "finite")

    def _effective_Ts(self, runs: RunArrays) -> _Arr:
        own = np.array(self.variant_Ts)[np.clip(runs.variant, 0, len(self.variants) - 1)]
        return np.where(np.isnan(runs.Ts), own, runs.Ts)

    def _params(self, runs: RunArrays, *, validate: bool = True) -> _Arr:
        """The (N, n_params + ncache) rows of ``<p>_params_t``, derived parameters and cache updated, checked."""
        n, npar = runs.n, len(self.param_names)
        P = np.zeros((n, self.params_width))
        P[:, :npar] = runs.params
        update = self._fn("params_update_cache" if runs.keep_derived else "params_update_derived")
        check = self._fn("params_check", ct.c_int)
        base, stride = P.ctypes.data, P.strides[0]
        for i in range(n):
            row = ct.c_void_p(base + i * stride)
            for stage in ("given", "derived"):  # the values as given first: a derived one follows from them
                if stage == "derived":
                    update(row)
                code = int(check(row))
                if code and validate:
                    name = self.param_names[code - 1]
                    what = "" if stage == "given" else " (computed from the others by <p>_params_update_derived)"
                    raise BatchInputError(f"run {i}: parameter {name} = {float(P[i, code - 1])!r}{what} is not "
                                          "physical (not finite or without the sign model.json declares for it); "
                                          "fix that row of the batch")
        return P

    def run(self, runs: RunArrays, *, traj_rows: int = 0, validate: bool = True) -> BatchResult:
        """Check the runs (one-line :class:`BatchInputError`) and run them all in one ``<p>_sim_batch`` call.

        ``traj_rows`` > 0 keeps up to that many trajectory rows per run (rows every ``traj_dt``, and at t_end).
        ``validate=False`` hands the settings to C unchecked (shapes aside): the C side's own checks then report
        a refused run as :attr:`RunStatus.REJECTED` with its ``reject_code`` (:data:`REJECT_REASONS`).
        """
        prepared = self.prepare(runs, traj_rows=traj_rows, validate=validate)
        prepared.call()
        return prepared.result()

    def prepare(self, runs: RunArrays, *, traj_rows: int = 0, validate: bool = True) -> PreparedBatch:
        """The checked C arrays of a batch (parameters, configs, settings), ready for :meth:`PreparedBatch.call`.

        :meth:`run` is ``prepare``, ``call``, ``result``; a benchmark times ``call`` alone (the C, nothing else).
        """
        if not (isinstance(traj_rows, (int, np.integer)) and 0 <= traj_rows < MAX_COUNT):
            raise BatchInputError(f"traj_rows = {traj_rows!r} must be a whole number in [0, {MAX_COUNT:.17g}); "
                                  "give the rows to keep per run (0: none)")
        if validate:
            self._check(runs, traj_rows=int(traj_rows))
        n = runs.n
        P = self._params(runs, validate=validate)
        cfg = self._configs(runs.variant, runs.law)
        Ts = self._effective_Ts(runs)
        set_ts, set_g = self._fn("sim_config_set_Ts"), self._fn("sim_config_set_gains")
        gains = None if runs.gains is None else np.ascontiguousarray(runs.gains, dtype=float)
        for i in range(n):
            ptr = ct.c_void_p(cfg.ctypes.data + i * self.config_size)
            set_ts(ptr, ct.c_double(float(Ts[i])))
            if gains is not None:
                set_g(ptr, ct.c_void_p(gains.ctypes.data + i * gains.strides[0]))
        S = np.zeros(n, dtype=self._settings_dtype)
        for k in ("x0", "dist", "noise_std", *SCALAR_SETTINGS):
            S[k] = getattr(runs, k)
        S["seed"] = np.asarray(runs.seed, dtype=np.uint64)
        S["max_steps"], S["plant"], S["integrator"] = runs.max_steps, runs.plant, runs.integrator
        return PreparedBatch(self, P, cfg, S, np.zeros(n, dtype=self._result_dtype),
                             np.zeros((n, traj_rows, self.traj_cols)) if traj_rows > 0 else None)

    def _result(self, R: _Arr, traj: _Arr | None) -> BatchResult:
        n = len(R)
        nan = np.full(n, np.nan)
        ne = self.ne
        return BatchResult(
            status=R["status"].astype(np.int64), reject_code=R["reject_code"].astype(np.int64), t_end=R["t_end"],
            x_final=R["x_final"], w_final=R["w_final"] if self.servo else np.zeros((n, 0)),
            err_rms=R["err_rms"][:, :ne], err_max=R["err_max"][:, :ne],
            fn_min=R["fn_min"] if self.contact else nan, mu_max=R["mu_max"] if self.contact else nan,
            u_peak=np.maximum(np.abs(R["u_min"]), np.abs(R["u_max"])), steps=R["steps"],
            rejected_steps=R["rejected_steps"], rhs_evals=R["rhs_evals"], traj=traj,
            traj_rows=R["traj_rows"] if traj is not None else None,
            names={"x_final": self.state_names, "w_final": self.errors if self.servo else (),
                   "err_rms": self.errors, "err_max": self.errors, "u_peak": self.input_names})


@dataclass(eq=False)
class PreparedBatch:
    """The C arrays of one batch (:meth:`BatchSimulator.prepare`); :meth:`call` runs it, :meth:`result` reads it."""

    sim: BatchSimulator
    params: _Arr
    configs: _Arr
    settings: _Arr
    results: _Arr
    traj: _Arr | None

    def call(self) -> int:
        """One ``<p>_sim_batch`` call over every run (results overwritten); the number of runs that ended ok."""
        n = len(self.settings)
        rows = 0 if self.traj is None else self.traj.shape[1]
        return int(self.sim._fn("sim_batch", ct.c_long)(
            ct.c_long(n), ct.c_void_p(self.params.ctypes.data), ct.c_void_p(self.configs.ctypes.data),
            ct.c_void_p(self.settings.ctypes.data), ct.c_void_p(self.results.ctypes.data),
            ct.c_void_p(self.traj.ctypes.data if self.traj is not None else None), ct.c_long(rows)))

    def result(self) -> BatchResult:
        """The outcome of the last :meth:`call` (copies)."""
        return self.sim._result(self.results.copy(), None if self.traj is None else self.traj.copy())

def _check_shape(name: str, a: _Arr, shape: tuple[int, ...]) -> None:
    if a.shape != shape:
        raise BatchInputError(f"batch field {name} has shape {a.shape}, expected {shape}; give one row per run")
