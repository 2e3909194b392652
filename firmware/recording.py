"""Recording on the host: the measurements x and the commands u at every controller sample.

The run is the model's first scenario in the generated simulation driver (double plant, double controller).

The driver (``<model>_sim``, built by :func:`sim.run.build_driver`) is run with one CSV row per controller sample
(LOG_EVERY = Ts / h, the plant step h of the scenario) through the kind's recipe (:mod:`underact.firmware.kinds`). Each
row gives ``t``, ``x.<name>`` for every reduced-state entry (model.json's x_c then xd_c: what the controller
measures) and ``u.<name>`` (the command of the sample at that row, held until the next). The final row (the
driver logs the last plant step, where no sample is taken) and any row off the sample grid are dropped.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import fmt
from underact.codegen.errors import CodegenError
from underact.codegen.spec import spec_of
from underact.firmware.kinds import DriverRun, recipe
from underact.firmware.targets import ControllerTarget, ModelFirmware
from underact.sim import metrics as sim_metrics
from underact.sim.run import build_driver

#: Exit status of a driver whose run ended early (diverged, contact lost): its CSV and status line are valid.
EARLY_END = 3


@dataclass(frozen=True)
class Recording:
    """Measurements at each controller sample and the host controller's commands."""

    rec: np.ndarray   # (N, 1 + n_in): t, x
    cmds: np.ndarray  # (N, n_out)
    status: str       # the driver's run status (ok, diverged, contact_lost)
    truncated_at_s: float | None = None  # the host run went non-finite here; only the records before it are kept

    def finite(self) -> Recording:
        """The records before the first non-finite measurement or command (a diverging host run)."""
        ok = np.isfinite(self.rec).all(axis=1) & np.isfinite(self.cmds).all(axis=1)
        if ok.all():
            return self
        k = int(np.argmin(ok))
        if k == 0:
            raise CodegenError("the host recording is non-finite from its first record: nothing to replay")
        return Recording(self.rec[:k], self.cmds[:k], self.status, float(self.rec[k, 0]))


def run_driver(exe: Path, argv: list[str], *, cwd: Path) -> dict[str, Any]:
    """Run a simulation driver on the host; its JSON status line (an early end, exit 3, is a valid run)."""
    try:
        res = subprocess.run([str(exe), *argv], capture_output=True, text=True, check=True, cwd=cwd)
        stdout = res.stdout
    except subprocess.CalledProcessError as e:
        if e.returncode != EARLY_END:
            raise CodegenError(f"{exe.name} {' '.join(argv)} {fmt.exit_status(e.returncode)}: "
                               f"{e.stderr.strip()}") from e
        stdout = e.stdout
    status: dict[str, Any] = json.loads(stdout.strip().splitlines()[-1])
    return status


def host_driver(fw: ModelFirmware, work: Path) -> Path:
    """The model's simulation driver built for the host (double; the generated Makefile, incremental)."""
    return build_driver(fw.name, (work / "host").resolve(), src=fw.c_dir)


def samples_per_step(target: ControllerTarget, plant_step: float) -> int:
    """LOG_EVERY = Ts / h, refused when Ts is no multiple of the plant step."""
    ratio = round(target.sample_time / plant_step)
    if ratio < 1 or abs(ratio * plant_step - target.sample_time) > 1e-9 * target.sample_time:
        raise CodegenError(f"{target.model}: sample time {target.sample_time} s is no multiple of the scenario's "
                           f"plant step {plant_step} s")
    return ratio


def driver_run(fw: ModelFirmware, target: ControllerTarget, csv: Path, *, log_every: int) -> DriverRun:
    """The first scenario with the target's design and law."""
    sc = spec_of(fw.model).scenarios[0]
    return DriverRun(plants=fw.manifest.plants, law=target.law_name, variant=target.variant_label,
                     csv=str(csv.resolve()),
                     log_every=log_every, scenario=sc.name)


def record(fw: ModelFirmware, target: ControllerTarget, work: Path, *, driver: Path) -> Recording:
    """The host simulation's measurements at each controller sample and its controller's commands (double).

    ``driver`` is the model's simulation driver built for the host (:func:`host_driver`).
    """
    work.mkdir(parents=True, exist_ok=True)
    sc = spec_of(fw.model).scenarios[0]
    ratio = samples_per_step(target, sc.step)
    csv = work / "recording.csv"
    argv = recipe(fw.kind).argv(driver_run(fw, target, csv, log_every=ratio))
    status = run_driver(driver, argv, cwd=work)
    cols = sim_metrics.load_csv(csv)
    x_cols = [f"x.{s.name}" for s in (*fw.model.x, *fw.model.xd)]
    # The controller's commands: the model's inputs, or what design.json names as commands (an actuated model's
    # controller commands its actuators' set points; the inputs are then computed by the plant).
    commands = fw.design.doc.get("names", {}).get("commands") or [s.name for s in fw.model.u]
    u_cols = [f"u.{n}" for n in commands]
    missing = [c for c in ("t", *x_cols, *u_cols) if c not in cols]
    if missing:
        raise CodegenError(f"{csv} lacks the columns {missing}; regenerate the driver with `underact codegen`")
    t = cols["t"]
    k = t / target.sample_time
    on_grid = np.abs(k - np.round(k)) < 1e-6
    keep = on_grid & (np.arange(len(t)) < len(t) - 1)  # the last row is the final plant step: no sample there
    if status.get("status") != "ok":
        keep[-1] = bool(on_grid[-1])  # a run that ended early logged its last sample, taken at that row
    idx = np.flatnonzero(keep)
    if len(idx) < 2 or not np.allclose(np.diff(t[idx]), target.sample_time, rtol=0, atol=1e-9):
        raise CodegenError(f"{csv}: the sampled rows are not {target.sample_time} s apart; check LOG_EVERY")
    rec = np.column_stack([t[idx], *(cols[c][idx] for c in x_cols)])
    cmds = np.column_stack([cols[c][idx] for c in u_cols])
    return Recording(rec, cmds, str(status.get("status"))).finite()
