"""The checks of a batch before it runs (:meth:`underact.sim.batch.BatchSimulator.run`): one line per refusal.

Every field of :class:`~underact.sim.batch_types.RunArrays` is checked for its shape, finiteness and range, and
for the counts the C keeps in a long (steps, samples, check points, trajectory rows), so that what the C would
report as ``REJECTED`` is refused first with the run, the field and the fix.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from underact.sim.batch_types import (
    MAX_COUNT,
    SCALAR_SETTINGS,
    BatchInputError,
    Integrator,
    Plant,
    RunArrays,
    check_shape,
)

_Arr = np.ndarray


class BatchSimulator(Protocol):
    """What the checks read of a :class:`underact.sim.batch.BatchSimulator`: its sizes, designs and laws."""

    param_names: tuple[str, ...]
    nx: int
    nu: int
    n_gains: int
    constrained: bool
    laws: dict[str, int]
    variants: tuple[str, ...]
    variant_Ts: tuple[float, ...]


def effective_Ts(sim: BatchSimulator, runs: RunArrays) -> _Arr:
    """Each run's sample time: its own, or (NaN) its variant's."""
    own = np.array(sim.variant_Ts)[np.clip(runs.variant, 0, len(sim.variants) - 1)]
    return np.where(np.isnan(runs.Ts), own, runs.Ts)


def check(sim: BatchSimulator, runs: RunArrays, *, traj_rows: int = 0) -> None:
    """Refuse, in one line (:class:`BatchInputError`), the first run with a field the C would reject."""
    n = runs.n
    shapes: dict[str, tuple[int, ...]] = {"params": (n, len(sim.param_names)), "x0": (n, sim.nx),
                                          "noise_std": (n, sim.nx), "dist": (n, sim.nu)}
    shapes |= {k: (n,) for k in ("variant", "law", "Ts", "seed", "plant", "integrator", "max_steps",
                                 *SCALAR_SETTINGS)}
    if runs.gains is not None:
        shapes["gains"] = (n, sim.n_gains)
    for k, shape in shapes.items():
        check_shape(k, np.asarray(getattr(runs, k)), shape)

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
    plants = [int(v) for v in Plant] if sim.constrained else [int(Plant.REDUCED)]
    first_bad("plant", np.isin(runs.plant, plants), f"one of {plants} (1, full, for constrained models only)")
    adaptive = runs.integrator != int(Integrator.RK4)
    for k in ("rtol", "atol"):
        v = np.asarray(getattr(runs, k))
        first_bad(k, ~adaptive | (np.isfinite(v) & (v > 0)), "finite and > 0 (a tolerance <= 0 cannot be met)")
    first_bad("rtol", ~adaptive | (runs.rtol >= 10 * np.finfo(float).eps),
              f"at least 10 eps = {10 * np.finfo(float).eps:.3g} (double cannot resolve less)")
    first_bad("variant", (runs.variant >= 0) & (runs.variant < len(sim.variants)),
              f"a design index in 0..{len(sim.variants) - 1}")
    first_bad("law", np.isin(runs.law, list(sim.laws.values())), f"a law number of {sorted(sim.laws.values())}")
    Ts = effective_Ts(sim, runs)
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

