"""The state-feedback runner behind one adapter: N closed loops of a compiled model, the driver's loop in each.

This is the one place the sweep touches a simulation backend for the state-feedback kinds (``lq_servo``,
``lqr``). :func:`run` takes a :class:`StateFeedbackJob` (everything the runs share) and a list of cases
(:mod:`sweep.sample`: ``param.<name>`` for every plant parameter, ``Ts``, ``noise.<state>``, ``x0.<state>``,
``seed``) and returns per case a :class:`Trajectory`: the status the generated driver would report (``ok``,
``diverged``, ``contact_lost``; ``t_end``, ``fn_min``, ``mu_required``, ``residual_max``) and the columns
``t``, ``x.<state>``, ``ref.<state>`` every ``log_every`` plant steps and at the end, which :mod:`sim.metrics`
reads as it reads a driver's CSV.

The loop is the generated driver's (``<p>_sim``, codegen/templates/state_feedback_sim.c.in), sampled: at
every plant step k (t = k h) the reduced state x; divergence when any |x − x0| ≥ DIVERGE_LIMIT or x is not
finite; every Ts = ratio·h the controller step on x plus white noise (N(0, noise²) per state and sample, from
the case's seed) with the case's gains in the configuration; the contact's normal force at every step (contact
lost when it is not > 0); then one RK4 step of the plant (``<p>_full_rk4_step``, Baumgarte-stabilised, or
``<p>_reduced_rk4_step``) with the drawn parameters.

Interim backend: the ctypes binding (:mod:`codegen.binding`), one C call per plant step and quantity, driven
from Python. The batched ``<p>_sim_batch`` with its NumPy binding ``sim/batch.py`` replaces the body of
:func:`run` at merge, with the same job, cases and trajectories.
"""

from __future__ import annotations

import ctypes as ct
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from codegen.artefacts import ModelArtefact, load_model
from codegen.binding import CtrlStatus, Library
from codegen.emit_common import DIVERGE_LIMIT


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


@dataclass(frozen=True)
class Trajectory:
    """One run: the driver's status fields and the logged columns."""

    status: dict[str, Any]
    columns: dict[str, np.ndarray]


@functools.lru_cache(maxsize=8)
def _library(path: str, model_json: str) -> tuple[Library, ModelArtefact]:
    model = load_model(Path(model_json))
    return Library(Path(path), model), model


def _fn(lib: Library, name: str, restype: Any = None) -> Any:
    f = getattr(lib._lib, f"{lib.prefix}_{name}")
    f.restype = restype
    return f


def run(job: StateFeedbackJob, cases: Sequence[dict[str, float]]) -> list[Trajectory]:
    """Every case's closed loop (see the module docstring)."""
    lib, model = _library(job.library, job.model_json)
    return [_one(job, lib, model, c) for c in cases]


def _one(job: StateFeedbackJob, lib: Library, model: ModelArtefact, case: dict[str, float]) -> Trajectory:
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
    dbl = ct.POINTER(ct.c_double)
    ptr = lambda a: a.ctypes.data_as(dbl)  # noqa: E731
    z, x, u, xm = np.zeros(nz), np.zeros(nx), np.zeros(nu), np.zeros(nx)
    force, ref = np.zeros(max(lib.nl, 1)), np.zeros(nx)
    pr = ct.byref(p)
    bgr = ct.byref(bg) if bg is not None else None
    to_red = _fn(lib, "full_to_reduced") if full else None
    step = _fn(lib, "full_rk4_step" if full else "reduced_rk4_step")
    contact = _fn(lib, "full_contact_force" if full else "reduced_contact_force") \
        if job.normal_index is not None else None
    ctrl_step = _fn(lib, "ctrl_step", ct.c_int)
    reference = _fn(lib, "ctrl_reference") if hasattr(lib._lib, f"{lib.prefix}_ctrl_reference") else None
    if full:
        _fn(lib, "reduced_to_full")(pr, ptr(x0), ptr(z))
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
            to_red(pr, ptr(z), ptr(x))
        else:
            x[:] = z
        if k % ratio == 0 and k < n_steps:
            xm[:] = x + noise * rng.standard_normal(nx) if noise.any() else x
            rc = ctrl_step(cfgr, str_, ct.c_double(t), ptr(xm), ptr(u))
            if rc not in (CtrlStatus.OK, CtrlStatus.SATURATED, CtrlStatus.REJECTED_MEASUREMENT):
                raise RuntimeError(f"ctrl_step returned {rc} at t = {t}")
        bad = not bool(np.all(np.abs(x - x0) < DIVERGE_LIMIT))
        if contact is not None and not bad:
            if full:
                contact(pr, bgr, ptr(z), ptr(u), ptr(force))
            else:
                contact(pr, ptr(z), ptr(u), ptr(force))
        logged = k % job.log_every == 0 or k == n_steps
        if bad:
            status = "diverged"
        elif contact is not None and not force[k_normal] > 0:
            status = "contact_lost"
        if logged or status != "ok":
            if reference is not None:
                reference(cfgr, ct.c_double(t), ptr(ref))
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
            step(pr, bgr, ptr(z), ptr(u), hh, ptr(z))
        else:
            step(pr, ptr(z), ptr(u), hh, ptr(z))
    cols: dict[str, np.ndarray] = {"t": np.array(rows_t)}
    X, R = np.array(rows_x), np.array(rows_r)
    for i, n in enumerate(names):
        cols[f"x.{n}"] = X[:, i]
        if reference is not None:
            cols[f"ref.{n}"] = R[:, i]
    st_doc = {"status": status, "t_end": t_end, "steps": k,
              "fn_min": fn_min if math.isfinite(fn_min) else None,
              "mu_required": mu if contact is not None else None}
    return Trajectory(status=st_doc, columns=cols)
