"""Replay: one controller image against the host builds of the same source on a recorded sequence.

The recording (:mod:`underact.firmware.recording`: the host driver's measurements at each controller sample) goes to the
image as a binary file over semihosting, and the image writes its commands back the same way. File I/O rather
than a const array compiled into the image: one image replays any recording (no rebuild per recording), and its
flash figure is the controller's and the harness's, not the recording's. The same replay.c is built for the host
(double, float32) as the reference; the target's commands are compared with the host double build, record by
record and input by input, relative to each input's command range over the run
(``|u_target,ki − u_host,ki| / max_k |u_host,ki|``, :func:`underact.firmware.bounds.scaled_errors`), against the bounds
:mod:`underact.firmware.bounds` derives from the host builds on the same recording on the same scale. (A relative error
per record, ``‖Δu_k‖∞ / ‖u_k‖∞``, measured cancellation where a command passes near zero and reached 3.6: no
bound on it could fail.)
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from underact.base import fmt
from underact.codegen.build import compile_c
from underact.codegen.errors import CodegenError
from underact.firmware import bounds, qemu, toolchain
from underact.firmware.recording import Recording
from underact.firmware.targets import ControllerTarget

#: The host double replay must give back the driver's own commands (same source, same compiler): this close.
SELF_CONSISTENCY_RTOL = 1e-12


@dataclass(frozen=True)
class ReplayResult:
    """One image's replay against the host."""

    image: str
    precision: str
    records: int
    max_err: float  # max over records and inputs of |Δu_ki| / (input i's command range over the run)
    bound: float
    worst: dict[str, Any]  # record index, t, target and host commands
    max_err_vs_host_f32: float | None
    instructions_per_step: float
    stack_measured_bytes: int
    raw: dict[str, Any]


@dataclass(frozen=True)
class Replay:
    """Every image of one target on one recording, and the bounds derived on the host."""

    target: ControllerTarget
    bound: bounds.Bound
    results: tuple[ReplayResult, ...]
    records: int
    truncated_at_s: float | None


def _adapter_dir(target: ControllerTarget, work: Path) -> Path:
    d = work / "adapter"
    d.mkdir(parents=True, exist_ok=True)
    (d / "fw_adapter.h").write_text(target.adapter(), encoding="utf-8")
    return d


def build_replay_images(target: ControllerTarget, out: Path, work: Path,
                        precisions: tuple[str, ...]) -> dict[str, Path]:
    """``<image>.elf`` under ``out/<image>/`` for each precision."""
    inc = (target.c_dir, _adapter_dir(target, work))
    images = {}
    for prec in precisions:
        name = target.image(prec)
        units = [toolchain.Unit(toolchain.firmware_file("startup.c")),
                 toolchain.Unit(toolchain.firmware_file("replay.c"), warn=toolchain.CTRL_WARN),
                 *(toolchain.Unit(target.c_dir / s, warn=toolchain.CTRL_WARN, stack_usage=True)
                   for s in target.sources)]
        defines = ("-DFW_TARGET", *((target.float_define,) if prec == "f32" else ()))
        images[name] = toolchain.build_image(units, out / name / f"{name}.elf", defines=defines, include=inc)
    return images


def build_host_replay(target: ControllerTarget, work: Path, precision: str) -> Path:
    """The host build of replay.c and the same controller sources (the reference of the comparison)."""
    return compile_c([toolchain.firmware_file("replay.c"), *(target.c_dir / s for s in target.sources)],
                     work / "host" / f"replay_{precision}", flags=(*toolchain.CTRL_WARN, "-O2"),
                     extra=(target.float_define,) if precision == "f32" else (),
                     include=(target.c_dir, _adapter_dir(target, work)))


def _host_replay(exe: Path, rec_path: Path, out: Path, n_out: int) -> np.ndarray:
    try:
        subprocess.run([str(exe), str(rec_path.resolve()), str(out.resolve())], capture_output=True, text=True,
                       check=True, cwd=out.parent)
    except subprocess.CalledProcessError as e:
        raise CodegenError(f"host replay {exe.name} {fmt.exit_status(e.returncode)}: {e.stderr.strip()}") from e
    return np.fromfile(out, dtype="<f8").reshape(-1, n_out)


def host_references(target: ControllerTarget, recording: Recording, work: Path) -> tuple[Path, dict[str, np.ndarray]]:
    """The recording as replay input, and the host commands: ``f64``, ``f32`` and ``f64`` on float32 inputs."""
    work.mkdir(parents=True, exist_ok=True)
    rec_path = work / "recording.bin"
    recording.rec.astype("<f8").tofile(rec_path)
    rounded = work / "recording_f32_inputs.bin"
    r32 = recording.rec.copy()
    r32[:, 1:] = r32[:, 1:].astype(np.float32).astype(np.float64)
    r32.astype("<f8").tofile(rounded)
    exe = {p: build_host_replay(target, work, p) for p in ("f32", "f64")}
    host = {p: _host_replay(exe[p], rec_path, work / "host" / f"cmds_{p}.bin", target.n_out) for p in exe}
    host["f64_rounded_inputs"] = _host_replay(exe["f64"], rounded, work / "host" / "cmds_f64_rounded.bin",
                                              target.n_out)
    err = bounds.max_error(host["f64"], recording.cmds)
    if not err <= SELF_CONSISTENCY_RTOL:
        raise CodegenError(f"{target.name}: the host replay (double) differs from the driver's commands by {err:.3g}: "
                           "the recording does not replay its own controller (design or law mismatch?)")
    return rec_path, host


def replay(target: ControllerTarget, images: dict[str, Path], recording: Recording, work: Path) -> Replay:
    """Run each image on the recording and compare with the host double build, against the derived bounds."""
    rec_path, host = host_references(target, recording, work)
    bound = bounds.derive(host_f64=host["f64"], host_f32=host["f32"],
                          host_f64_rounded_inputs=host["f64_rounded_inputs"])
    results = []
    for name, elf in images.items():
        prec = name.rsplit("_", 1)[-1]
        out_bin = elf.parent / "commands.bin"
        stdout = qemu.run(elf, [str(rec_path.resolve()), str(out_bin.resolve())], cwd=elf.parent, icount=True)
        raw: dict[str, Any] = json.loads(stdout.strip().splitlines()[-1])
        u = np.fromfile(out_bin, dtype="<f8").reshape(-1, target.n_out)
        if u.shape != host["f64"].shape:
            raise CodegenError(f"{name} wrote {u.shape[0]} commands for {recording.rec.shape[0]} records")
        errs = bounds.scaled_errors(u, host["f64"])
        per_record = np.where(np.isfinite(errs), errs, np.inf).max(axis=1)
        k = int(np.argmax(per_record))
        worst = {"record": k, "t_s": float(recording.rec[k, 0]), "target": u[k].tolist(),
                 "host_f64": host["f64"][k].tolist(), "err": float(per_record[k]),
                 "command_range_per_output": bounds.command_ranges(host["f64"]).tolist(),
                 "max_abs_err_per_output": np.abs(u - host["f64"]).max(axis=0).tolist()}
        f32 = bounds.max_error(u, host["f32"]) if prec == "f32" else None
        n = int(raw["records"])
        ips = (raw["ticks_step"] - raw["ticks_nop"]) / n * raw["cal_insns"] / raw["ticks_cal"]
        results.append(ReplayResult(name, prec, n, bounds.max_error(u, host["f64"]), bound.for_precision(prec), worst,
                                    f32, float(ips), int(raw["stack_step"]) - int(raw["stack_nop"]), raw))
    return Replay(target, bound, tuple(results), int(recording.rec.shape[0]), recording.truncated_at_s)
