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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import kinds as registry_kinds
from underact.base import project
from underact.codegen import cstructs, manifest
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.errors import CodegenError
from underact.codegen.spec import CodegenSpec, spec_of
from underact.sim.batch_check import check, effective_Ts
from underact.sim.batch_types import (
    MAX_COUNT,
    REJECT_REASONS,
    SCALAR_SETTINGS,
    BatchInputError,
    BatchResult,
    Integrator,
    Plant,
    RunArrays,
    RunStatus,
    np_dtype,
)

__all__ = ["MAX_COUNT", "REJECT_REASONS", "SCALAR_SETTINGS", "BatchInputError", "BatchResult", "BatchSimulator",
           "Integrator", "Plant", "PreparedBatch", "RunArrays", "RunStatus"]

_Arr = np.ndarray

#: The manifest's enum of each IntEnum the batch simulator passes to or reads from the C.
_MIRRORS = {"sim_status": RunStatus, "sim_integrator": Integrator, "sim_plant": Plant}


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
        self.laws: dict[str, int] = dict(kinds.module(design.kind).LAWS)
        self.variants = tuple(g.label for g in design.variants)
        self.variant_Ts = tuple(float(g.Ts or 0.0) for g in design.variants)
        self.traj_cols = 1 + (2 * len(model.q) if self.constrained else 0) + nxx + self.ny + nu
        self.ncache = max(int(self._fn("params_cache_size", ct.c_int)()), 1)
        self.params_width = len(self.param_names) + self.ncache
        man = self.manifest = manifest.load_built(lib_path.parent)
        if man.model != model.name or man.inputs != {"model.json": model.sha256, "design.json": design.sha256}:
            raise BatchInputError(f"{lib_path.parent / manifest.NAME} describes the C of {man.model!r} from other "
                                  "artefacts than the given model.json and design.json; rebuild the library from "
                                  "their C (`underact codegen`, then BatchSimulator.load)")
        for key, cls in _MIRRORS.items():
            got = man.enum(key).values()
            if got != {m.name: int(m.value) for m in cls}:
                raise BatchInputError(f"{lib_path.parent / manifest.NAME}: the C's {key} values {got} are not "
                                      f"{cls.__name__}'s; regenerate the C with `underact codegen` and rebuild")
        self._Settings = cstructs.structure(man.struct(f"{p}_sim_settings_t"), name="Settings")
        self._Result = cstructs.structure(man.struct(f"{p}_sim_result_t"), name="Result")
        for what, typ in (("settings", self._Settings), ("result", self._Result)):
            size = int(self._fn(f"sim_{what}_size", ct.c_size_t)())
            if size != ct.sizeof(typ):
                raise BatchInputError(f"{lib_path}: <{p}>_sim_{what}_t has {size} bytes, the binding lays out "
                                      f"{ct.sizeof(typ)}; regenerate the C (`make codegen`) and rebuild")
        self._settings_dtype = np_dtype(self._Settings)
        self._result_dtype = np_dtype(self._Result)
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
            check(self, runs, traj_rows=int(traj_rows))
        n = runs.n
        P = self._params(runs, validate=validate)
        cfg = self._configs(runs.variant, runs.law)
        Ts = effective_Ts(self, runs)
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

