"""The state-feedback runner behind one adapter: N closed loops of a compiled model, the driver's loop in each.

This is the one place the sweep touches a simulation backend for the state-feedback kinds (``lq_servo``,
``lqr``). :func:`run` takes a :class:`StateFeedbackJob` (everything the runs share) and a list of cases
(:mod:`underact.sweep.sample`: ``param.<name>`` for every plant parameter, all of them resolved, ``Ts``,
``noise.<state>``, ``x0.<state>``, ``seed``) and returns per case an :class:`Outcome`: the status the generated
driver reports (``ok``, ``diverged``, ``contact_lost``; ``t_end``, ``fn_min``, ``mu_required``), per output
y the final error and the max and RMS of |y − r| over the last :data:`TAIL_FRACTION` of the run, and, when the
backend records them, the columns ``t``, ``x.<state>``.

The loop is the generated driver's (``<p>_sim``, codegen/templates/state_feedback_sim.c.in), sampled: at
every plant step k (t = k h) the reduced state x; divergence when any |x − x0| ≥ DIVERGE_LIMIT or x is not
finite; every Ts = ratio·h the controller step on x plus white noise (std ``noise.<state>`` per state and
sample, from the case's seed) with the case's gains in the configuration; the contact's normal force at every
step (contact lost when it is not > 0); then one RK4 step of the plant (``<p>_full_rk4_step``,
Baumgarte-stabilised, or ``<p>_reduced_rk4_step``) with the case's parameters.

Two backends, chosen when the module is imported:

* **batch** (``sim.batch``: the generated ``<p>_sim_batch``, every run of a chunk in one C call, errors
  accumulated online at every step) when that module exists;
* **interim** (:mod:`underact.codegen.binding`: one ctypes call per plant step and quantity, driven from Python; the
  noise from NumPy's generator; errors on rows every ``log_every`` steps) otherwise.

Both follow the same loop; their noise streams differ (so do noisy runs), noise-free runs agree to rounding.
"""

from __future__ import annotations

import ctypes as ct
import functools
import importlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.codegen.artefacts import ModelArtefact, load_model
from underact.codegen.binding import CtrlStatus, Library
from underact.codegen.emit_common import DIVERGE_LIMIT
from underact.sim import metrics as sim_metrics


def _load_batch() -> Any:
    """sim.batch (the batched closed loops), or None when this checkout has no such module."""
    try:
        return importlib.import_module("underact.sim.batch")
    except ModuleNotFoundError as e:
        if e.name != "underact.sim.batch":
            raise
        return None


_batch: Any = _load_batch()
#: Which backend :func:`run` uses: "batch" (sim.batch) or "interim" (codegen.binding from Python).
BACKEND = "batch" if _batch is not None else "interim"


@dataclass(frozen=True)
class StateFeedbackJob:
    """What every run of a sweep shares (plain data: it is sent to the workers).

    Attributes:
        library: the compiled double-precision ``lib<model>.so``.
        model_json: the model.json it was generated from (the binding's layout).
        plant: ``"full"`` (constrained models: the full plant with Baumgarte stabilisation) or ``"reduced"``.
        law: the law argument of ``<p>_ctrl_config_init`` (``<P>_LAW46`` = 46, ``<P>_LAW_LQR`` = 0).
        variant: the variant whose configuration is the start (reference parameters, u_g); its gains and Ts are
            replaced by the case's.
        duration, step: the scenario's length and plant step [s].
        gains: Ts → (K_F rows over the whole reduced state, K_I rows), the designs at each sample time.
        normal_index: the normal component of the contact force, or None without a contact.
        log_every: a column row every this many plant steps (and the last).
        x_eq: the operating point (the reference of a controller without one).
        columns: whether the outcomes must carry the columns (a model's ``sweep_metrics`` plug-in reads them).
        integrator: the batch backend's integrator, ``"rk4"`` (at ``step``, the driver's loop), ``"dopri5"`` or
            ``"dop853"`` (adaptive at ``rtol``/``atol``, stopping at every sample instant, the check points every
            ``step`` by dense output); the interim backend always runs RK4.
        rtol, atol: the adaptive integrator's tolerances.
    """

    library: str
    model_json: str
    plant: str
    law: int
    variant: int
    duration: float
    step: float
    gains: dict[float, tuple[tuple[tuple[float, ...], ...], tuple[tuple[float, ...], ...]]]
    normal_index: int | None
    log_every: int
    x_eq: tuple[float, ...] = ()
    columns: bool = False
    integrator: str = "rk4"
    rtol: float = 1e-9
    atol: float = 1e-12


@dataclass(frozen=True)
class Outcome:
    """One run: the driver's status fields, the output errors, the columns (when recorded)."""

    status: dict[str, Any]
    outputs: dict[str, dict[str, float | None]]
    columns: dict[str, np.ndarray] | None = None


#: The error window: the last tenth of the run (:data:`underact.sim.metrics.TAIL_FRACTION`).
TAIL_FRACTION = sim_metrics.TAIL_FRACTION
ERROR_KEYS = ("final_error", "max_error_last_10pct", "rms_error_last_10pct")


def _errors(cols: dict[str, np.ndarray], model: ModelArtefact, x_eq: tuple[float, ...], ok: bool
            ) -> dict[str, dict[str, float | None]]:
    """Per output: y − r at the end, max |y − r| and its RMS over the last tenth (None for a run that stopped)."""
    out: dict[str, dict[str, float | None]] = {o: dict.fromkeys(ERROR_KEYS) for o, _ in model.outputs}
    if not ok:
        return out
    state = [*model.x, *model.xd]
    y = sim_metrics.output_values(cols, model.outputs, state, {s.name: f"x.{s.name}" for s in state})
    if all(f"ref.{s.name}" in cols for s in state):
        r = sim_metrics.output_values(cols, model.outputs, state, {s.name: f"ref.{s.name}" for s in state})
    else:
        eq = {s.name: np.full_like(cols["t"], v) for s, v in zip(state, x_eq, strict=True)}
        r = sim_metrics.output_values(eq | {"t": cols["t"]}, model.outputs, state, {s.name: s.name for s in state})
    t = cols["t"]
    tail = t >= t[-1] * (1 - TAIL_FRACTION)
    for o, _ in model.outputs:
        e = y[o] - r[o]
        out[o] = {"final_error": float(e[-1]), "max_error_last_10pct": float(np.max(np.abs(e[tail]))),
                  "rms_error_last_10pct": float(np.sqrt(np.mean(e[tail] ** 2)))}
    return out


@functools.lru_cache(maxsize=8)
def _library(path: str, model_json: str) -> tuple[Library, ModelArtefact]:
    model = load_model(Path(model_json))
    return Library(Path(path), model), model


def _fn(lib: Library, name: str, restype: Any = None) -> Any:
    f = getattr(lib._lib, f"{lib.prefix}_{name}")
    f.restype = restype
    return f


def run(job: StateFeedbackJob, cases: Sequence[dict[str, float]]) -> list[Outcome]:
    """Every case's closed loop (see the module docstring), by the batch backend when there is one."""
    if BACKEND == "batch":
        return _run_batch(job, cases)
    lib, model = _library(job.library, job.model_json)
    return [_one(job, lib, model, c) for c in cases]


def _one(job: StateFeedbackJob, lib: Library, model: ModelArtefact, case: dict[str, float]) -> Outcome:
    names = [s.name for s in (*model.x, *model.xd)]
    nx, nu = len(names), lib.nu
    p = lib.params({k: case[f"param.{k}"] for k in (q.name for q in model.parameters)})
    h = job.step
    full = job.plant == "full"
    bg = lib.baumgarte_for_step(h) if full else None
    cfg = lib.ctrl_config(job.variant, job.law)
    ts = float(case["Ts"])
    kf, ki = job.gains[ts]
    if lib.servo:
        for i in range(nu):
            for j in range(nx):
                cfg.K_F[i][j] = kf[i][j]
            for j in range(len(ki[i]) if ki else 0):
                cfg.K_I[i][j] = ki[i][j]
        cfg.Ts = ts
    # Otherwise (lqr: an opaque configuration) the variant's own gains and Ts, which the stage chose to be the case's.
    st = lib.ctrl_state(cfg)
    ratio = int(round(ts / h))
    if ratio < 1 or abs(ratio * h - ts) > 1e-4 * ts:
        raise ValueError(f"sample time {ts} s is no multiple of the plant step {h} s; choose sample times that are")
    nz = 2 * len(model.q) if full else nx
    x0 = np.array([case[f"x0.{n}"] for n in names])
    noise = np.array([case.get(f"noise.{n}", 0.0) for n in names])
    rng = np.random.default_rng(int(case["seed"]))
    noisy = bool(noise.any())
    z, x, u, xm = np.zeros(nz), np.zeros(nx), np.zeros(nu), np.zeros(nx)
    force, ref = np.zeros(max(lib.nl, 1)), np.zeros(nx)
    # one pointer per buffer, made once: the loop's calls then cost the C call alone
    zp, xp, up, xmp, fp, rp = (a.ctypes.data_as(ct.POINTER(ct.c_double)) for a in (z, x, u, xm, force, ref))
    pr = ct.byref(p)
    bgr = ct.byref(bg) if bg is not None else None
    to_red = _fn(lib, "full_to_reduced") if full else None
    step = _fn(lib, "full_rk4_step" if full else "reduced_rk4_step")
    contact = _fn(lib, "full_contact_force" if full else "reduced_contact_force") \
        if job.normal_index is not None else None
    ctrl_step = _fn(lib, "ctrl_step", ct.c_int)
    reference = _fn(lib, "ctrl_reference") if hasattr(lib._lib, f"{lib.prefix}_ctrl_reference") else None
    if full:
        _fn(lib, "reduced_to_full")(pr, x0.ctypes.data_as(ct.POINTER(ct.c_double)), zp)
    else:
        z[:] = x0
    cfgr, str_ = ct.byref(cfg), ct.byref(st)
    hh = ct.c_double(h)
    n_steps = int(job.duration / h + 0.5)
    rows_t: list[float] = []
    rows_x: list[np.ndarray] = []
    rows_r: list[np.ndarray] = []
    status, fn_min, mu, t_end = "ok", math.inf, 0.0, 0.0
    k_normal = job.normal_index
    for k in range(n_steps + 1):
        t = k * h
        if to_red is not None:
            to_red(pr, zp, xp)
        else:
            x[:] = z
        if k % ratio == 0 and k < n_steps:
            xm[:] = x + noise * rng.standard_normal(nx) if noisy else x
            rc = ctrl_step(cfgr, str_, ct.c_double(t), xmp, up)
            if rc not in (CtrlStatus.OK, CtrlStatus.SATURATED, CtrlStatus.REJECTED_MEASUREMENT):
                raise RuntimeError(f"ctrl_step returned {rc} at t = {t}")
        bad = not bool(np.all(np.abs(x - x0) < DIVERGE_LIMIT))
        if contact is not None and not bad:
            if full:
                contact(pr, bgr, zp, up, fp)
            else:
                contact(pr, zp, up, fp)
        logged = k % job.log_every == 0 or k == n_steps
        if bad:
            status = "diverged"
        elif contact is not None and not force[k_normal] > 0:
            status = "contact_lost"
        if logged or status != "ok":
            if reference is not None:
                reference(cfgr, ct.c_double(t), rp)
            rows_t.append(t)
            rows_x.append(x.copy())
            rows_r.append(ref.copy())
        t_end = t
        if status != "ok":
            break
        if contact is not None:
            fn = float(force[k_normal])
            fn_min = min(fn_min, fn)
            tang = [abs(float(force[i])) for i in range(lib.nl) if i != k_normal]
            mu = max(mu, max(tang, default=0.0) / fn)
        if k == n_steps:
            break
        if full:
            step(pr, bgr, zp, up, hh, zp)
        else:
            step(pr, zp, up, hh, zp)
    cols: dict[str, np.ndarray] = {"t": np.array(rows_t)}
    X, R = np.array(rows_x), np.array(rows_r)
    for i, n in enumerate(names):
        cols[f"x.{n}"] = X[:, i]
        if reference is not None:
            cols[f"ref.{n}"] = R[:, i]
    st_doc = {"status": status, "t_end": t_end, "fn_min": fn_min if math.isfinite(fn_min) else None,
              "mu_required": mu if contact is not None else None}
    errs = _errors(cols, model, job.x_eq, status == "ok")
    return Outcome(status=st_doc, outputs=errs, columns={k: v for k, v in cols.items() if not k.startswith("ref.")})


@functools.lru_cache(maxsize=8)
def _simulator(path: str, model_json: str) -> Any:
    from underact.codegen.artefacts import load_design_for

    model = load_model(Path(model_json))
    design = load_design_for(Path(model_json).with_name("design.json"), model)
    return _batch.BatchSimulator(Path(path), model, design)


def prepare(job: StateFeedbackJob) -> None:
    """Load the job's library (and the batch simulator, when sim.batch is there) into this process's caches."""
    _library(job.library, job.model_json)
    if _batch is not None:
        _simulator(job.library, job.model_json)


def _run_batch(job: StateFeedbackJob, cases: Sequence[dict[str, float]]) -> list[Outcome]:
    """The cases in one ``<p>_sim_batch`` call (sim.batch); errors over the last tenth, online at every step."""
    sim = _simulator(job.library, job.model_json)
    model = sim.model
    n = len(cases)
    runs = sim.defaults(n, plant=job.plant, law=job.law, variant=job.variant, integrator=job.integrator,
                        rtol=job.rtol, atol=job.atol)
    names = sim.state_names
    gains = []
    for c in cases:
        kf, ki = job.gains[float(c["Ts"])]
        parts = {"K_F": np.asarray(kf, dtype=float), "K_I": np.asarray(ki, dtype=float)}
        if sim.servo:
            gains.append(np.concatenate([parts[k].reshape(-1) for k, _, _ in sim.gain_layout]))
        else:  # lqr: K over the kept states
            gains.append(parts["K_F"][:, list(sim.design.kept)].reshape(-1))
    runs = runs.replace(
        params=np.array([[c[f"param.{k}"] for k in sim.param_names] for c in cases]), keep_derived=True,
        x0=np.array([[c[f"x0.{s}"] for s in names] for c in cases]),
        Ts=np.array([float(c["Ts"]) for c in cases]), gains=np.array(gains),
        noise_std=np.array([[c.get(f"noise.{s}", 0.0) for s in names] for c in cases]),
        seed=np.array([int(c["seed"]) for c in cases], dtype=np.uint64),
        h=job.step, duration=job.duration, window=TAIL_FRACTION * job.duration, monitor_dt=job.step,
        traj_dt=job.step * job.log_every if job.columns or not sim.servo else 0.0)
    rows = int(job.duration / (job.step * job.log_every)) + 2 if job.columns or not sim.servo else 0
    res = sim.run(runs, traj_rows=rows)
    out = []
    names_status = {0: "ok", 1: "contact_lost", 2: "diverged"}
    for i in range(n):
        code = int(res.status[i])
        if code not in names_status:
            raise RuntimeError(f"batch run {i} ended {_batch.RunStatus(code).name} (reject code "
                               f"{int(res.reject_code[i])}); the sweep's inputs should never be refused")
        status = names_status[code]
        fn = float(res.fn_min[i])
        st = {"status": status, "t_end": float(res.t_end[i]), "fn_min": fn if math.isfinite(fn) else None,
              "mu_required": float(res.mu_max[i]) if math.isfinite(float(res.mu_max[i])) else None}
        cols = None
        if rows:
            k = int(res.traj_rows[i])
            tr = res.traj[i, :k]
            off = 1 + (2 * len(model.q) if sim.constrained else 0)
            cols = {"t": tr[:, 0]} | {f"x.{s}": tr[:, off + j] for j, s in enumerate(names)}
        if sim.servo:
            errs: dict[str, dict[str, float | None]] = {o: dict.fromkeys(ERROR_KEYS) for o in sim.errors}
            if status == "ok":
                lib, _ = _library(job.library, job.model_json)
                x_fin = res.x_final[i]
                y = lib.ctrl_outputs(x_fin)
                cfg = lib.ctrl_config(job.variant, job.law)
                r = lib.ctrl_outputs(lib.ctrl_reference(cfg, float(res.t_end[i])))
                for j, o in enumerate(sim.errors):
                    errs[o] = {"final_error": float(y[j] - r[j]), "max_error_last_10pct": float(res.err_max[i, j]),
                               "rms_error_last_10pct": float(res.err_rms[i, j])}
        else:
            errs = _errors(cols or {}, model, job.x_eq, status == "ok")
        out.append(Outcome(status=st, outputs=errs, columns=cols))
    return out
