"""Closed loop on the target: the generated simulation driver with a double plant and a float32 controller.

The driver (controller under ``-D<P>_CTRL_FLOAT``) is cross-compiled and run on the emulated MCU for the model's
first scenario with the discrete design, and compared with the same driver built for the host (same
precisions) and with the all-double host run.

Each run writes its CSV (over semihosting on the target) with one row per controller sample; the figures are
:func:`underact.sim.metrics.run_metrics`' generic ones (per output: final, RMS and maximum errors, amplitude and phase
against a sinusoidal reference; per run: status, input extremes, minimum normal force, constraint residual),
flattened to ``name → number``, and compared figure by figure by the relative difference
``|target − host| / |host|``. A figure whose magnitude on both sides is below the noise floor, the float32
resolution of the largest measured state entry (``2⁻²⁴ · max_k ‖x_k‖∞`` of the host run, in the state's units),
is below what the float32 controller can see (the yaw rate of a symmetric run, say, 1e-18): its relative
difference is reported but not held to the tolerance; :func:`agrees` adds the floor as an absolute term.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.codegen.build import STRICT, compile_c
from underact.codegen.emit import runtime_sources
from underact.codegen.spec import spec_of
from underact.firmware import qemu, toolchain
from underact.firmware.bounds import F32_UNIT_ROUNDOFF
from underact.firmware.kinds import recipe
from underact.firmware.recording import driver_run, run_driver, samples_per_step
from underact.firmware.targets import ControllerTarget, ModelFirmware, NoFirmware
from underact.sim import metrics as sim_metrics


@dataclass(frozen=True)
class ClosedLoopResult:
    """Flattened metrics of the scenario on the target, on the host (same precisions) and all-double host."""

    target: dict[str, float | str | None]
    host: dict[str, float | str | None]
    host_double: dict[str, float | str | None]
    elf: Path
    law: str
    scenario: str
    noise_floor: float


def flatten(metrics: dict[str, Any], prefix: str = "") -> dict[str, float | str | None]:
    """``{"outputs": {"y": {"rms": 1.0}}, "u_min": [1, 2]}`` → ``{"outputs.y.rms": 1.0, "u_min.0": 1, …}``."""
    out: dict[str, float | str | None] = {}
    for k, v in sorted(metrics.items()):
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out |= flatten(v, f"{key}.")
        elif isinstance(v, list):
            out |= flatten({str(i): x for i, x in enumerate(v)}, f"{key}.")
        else:
            out[key] = v if v is None or isinstance(v, str) else float(v)
    return out


def rel_diff(a: float | str | None, b: float | str | None) -> float:
    """``|a − b| / |b|`` (0 when equal, inf when only one is missing or a string differs)."""
    if a == b:
        return 0.0
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) / abs(b) if b != 0 else math.inf
    return math.inf


def agrees(a: float | str | None, b: float | str | None, *, rtol: float, atol: float) -> bool:
    """``|a − b| ≤ rtol · |b| + atol`` for numbers; equality otherwise (status strings, figures absent on both)."""
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= rtol * abs(b) + atol
    return a == b


def below_floor(a: float | str | None, b: float | str | None, floor: float) -> bool:
    """Both numbers, both no larger than the noise floor."""
    return isinstance(a, float) and isinstance(b, float) and max(abs(a), abs(b)) <= floor


def _state_scale(fw: ModelFirmware, csv: Path) -> float:
    cols = sim_metrics.load_csv(csv)
    return max(float(np.max(np.abs(cols[f"x.{s.name}"]))) for s in (*fw.model.x, *fw.model.xd))


def _metrics(fw: ModelFirmware, csv: Path, status: dict[str, Any]) -> dict[str, float | str | None]:
    spec = spec_of(fw.model)
    m = sim_metrics.run_metrics(sim_metrics.load_csv(csv), status, outputs=fw.model.outputs,
                                state=[*fw.model.x, *fw.model.xd], x_eq=list(fw.design.x_op),
                                reference_frequency=spec.reference_frequency_hz, kept=fw.design.kept)
    return flatten(m)


def _last_json(stdout: str) -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(stdout.strip().splitlines()[-1])
    return doc


def closed_loop_target(fw: ModelFirmware, law: str | None = None) -> ControllerTarget:
    """The target of ``law``, by default the one the kind's recipe names as its primary one."""
    law = law or recipe(fw.kind).primary_law
    for t in fw.targets:
        if t.law_name == law:
            return t
    raise NoFirmware(f"the firmware part names law {law!r} as the primary one of kind {fw.kind!r}, which has the laws "
                     f"{', '.join(t.law_name for t in fw.targets)}; correct RECIPE in kinds/{fw.kind}/firmware.py")


def run(fw: ModelFirmware, out: Path, work: Path, *, driver: Path, timeout: float = 900.0,
        law: str | None = None) -> ClosedLoopResult:
    """Plant (double) + controller (float32) on the target for the whole scenario; the host runs alongside.

    ``driver`` is the model's simulation driver built for the host (double: the all-double reference run);
    ``law`` the law to run (default: the kind's primary one).
    """
    target = closed_loop_target(fw, law)
    sc = spec_of(fw.model).scenarios[0]
    log_every = samples_per_step(target, sc.step)
    name = f"{target.name}_closed_loop_f32"
    d = out / name
    c = fw.c_dir
    # The state-feedback driver links the closed-loop runner of <p>_batch.c (its INTEGRATOR argument).
    batch = [c / f"{fw.name}_batch.c"] if (c / f"{fw.name}_batch.c").is_file() else []
    batch += runtime_sources(c)  # the C runtime the driver integrates with
    srcs = [c / f"{fw.name}_sim.c", c / f"{fw.name}_plant.c", *batch, *(c / s for s in target.sources)]
    units = [toolchain.Unit(toolchain.firmware_file("startup.c")),
             *(toolchain.Unit(s, warn=toolchain.CTRL_WARN if s.name in target.sources else STRICT) for s in srcs)]
    elf = toolchain.build_image(units, d / f"{name}.elf", defines=(target.float_define,), include=(c,))
    argv = recipe(fw.kind).argv

    csv_t = d / "target.csv"
    status_t = _last_json(qemu.run(elf, argv(driver_run(fw, target, csv_t, log_every=log_every)), cwd=d,
                                   timeout=timeout, ok_status=(0, 3)))
    host_exe = compile_c(srcs, work / "host" / f"{fw.name}_sim_ctrl_f32", flags=(*STRICT, "-O2"),
                         extra=(target.float_define,), include=(c,))
    csv_h = d / "host_ctrl_f32.csv"
    status_h = run_driver(host_exe, argv(driver_run(fw, target, csv_h, log_every=log_every)), cwd=d)
    csv_d = d / "host_double.csv"
    status_d = run_driver(driver, argv(driver_run(fw, target, csv_d, log_every=log_every)), cwd=d)
    return ClosedLoopResult(_metrics(fw, csv_t, status_t), _metrics(fw, csv_h, status_h),
                            _metrics(fw, csv_d, status_d), elf, target.law_name, sc.name,
                            F32_UNIT_ROUNDOFF * _state_scale(fw, csv_h))
