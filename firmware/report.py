"""``build/firmware/report.json``: sizes, stack, instructions per step, error against the host, closed loop.

Per image (``images``), per model (``models``: kind, design, recording, the derived bounds, the closed loop, or
why it was skipped); and the tolerances the tests and ``python -m underact.firmware`` hold the results to.

Methods (recorded in the report under ``methods``):

- ``flash_bytes`` = text + data, ``ram_bytes`` = data + bss, by ``arm-none-eabi-size`` of the whole image
  (startup, harness, controller, newlib's stdio over semihosting; the heap and the 64 KiB stack come on top);
  ``controller_flash_bytes`` the same for the controller's objects alone.
- ``stack_bytes``: static worst case of the step function, the deepest chain of its own call graph with GCC's
  ``-fstack-usage`` frame sizes (``-fcallgraph-info=su`` gives the edges); callees without figures (newlib's
  sinf/cosf, libgcc's soft-double helpers) are listed in ``stack_external`` and are not included.
  ``stack_measured_bytes`` is the run-time cross-check, libraries included (stack painting, see replay.c).
- ``instructions_per_step``: SysTick under ``qemu -icount shift=0``, the record loop calling the step minus the
  same loop calling an empty function, over all records, scaled by a calibration loop of 200 000 known
  instructions (1 SysTick tick = 40 instructions at mps2-an386's 25 MHz, resolution 0.04 instruction per step).
- ``max_err_vs_host`` against ``max_err_bound``: per input, relative to the input's command range over the run
  (:mod:`underact.firmware.harness`, bounds by :mod:`underact.firmware.bounds`).
- closed loop: :mod:`underact.firmware.closed_loop`; every figure within :data:`CLOSED_LOOP_RTOL` of the host's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from underact.firmware import bounds, toolchain
from underact.firmware.closed_loop import ClosedLoopResult, agrees, below_floor, rel_diff
from underact.firmware.harness import Replay, ReplayResult

#: Closed-loop figures on the target against the host build with the same precisions (double plant, float32
#: controller): relative difference per figure, plus the run's noise floor (see :mod:`underact.firmware.closed_loop`).
CLOSED_LOOP_RTOL = 0.01

METHODS = {
    "flash_bytes": "arm-none-eabi-size: text + data of the whole image",
    "controller_flash_bytes": "arm-none-eabi-size of the controller's objects alone (all its functions, tables)",
    "ram_bytes": "arm-none-eabi-size: data + bss (static; heap and the 64 KiB stack not included)",
    "stack_bytes": "static: deepest chain of the step function's call graph, -fstack-usage frames "
                   "(-fcallgraph-info=su edges); stack_external callees excluded",
    "stack_measured_bytes": "run time: stack painting, loop with the step minus loop with an empty function",
    "instructions_per_step": "qemu -icount shift=0, SysTick ticks of the record loop with the step minus with an "
                             "empty function, calibrated by a loop of 200000 known instructions",
    "max_err_vs_host": "max over records k and inputs i of |u_target,ki - u_host_f64,ki| / max_k |u_host_f64,ki| "
                       "(per input, relative to its command range over the run; absolute for an input that is "
                       "zero throughout)",
    "max_err_bound": bounds.RULE,
    "closed_loop": "sim.metrics.run_metrics of the first scenario, flattened; rel_diff = |target - host| / |host|",
}


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def image_entry(elf: Path, r: ReplayResult, rp: Replay) -> dict[str, Any]:
    """The report object of one replay image."""
    t = rp.target
    flash, ram = toolchain.sizes(elf)
    objs = [toolchain.sizes(elf.parent / f"{Path(s).stem}.o") for s in t.sources]
    st = toolchain.static_stack(sorted(elf.parent.glob("*.ci")), t.step_function)
    entry: dict[str, Any] = {
        "model": t.model, "law": t.law_name, "variant": t.variant_label, "precision": r.precision,
        "flash_bytes": flash, "ram_bytes": ram, "stack_bytes": st.bytes, "stack_path": list(st.path),
        "stack_external": list(st.external), "stack_measured_bytes": r.stack_measured_bytes,
        "instructions_per_step": round(r.instructions_per_step, 2), "records": r.records,
        "max_err_vs_host": r.max_err, "worst_case": r.worst, "max_err_bound": r.bound,
        "controller_flash_bytes": sum(f for f, _ in objs), "controller_ram_bytes": sum(m for _, m in objs),
    }
    if rp.truncated_at_s is not None:
        entry["recording_truncated_at_s"] = rp.truncated_at_s
    if r.max_err_vs_host_f32 is not None:
        entry["max_err_vs_host_f32_build"] = r.max_err_vs_host_f32
    return entry


def closed_loop_entry(cl: ClosedLoopResult) -> dict[str, Any]:
    """The model's ``closed_loop``: every figure on the target and the hosts, their relative differences."""
    flash, ram = toolchain.sizes(cl.elf)
    figures: dict[str, Any] = {}
    worst: tuple[str | None, float] = (None, 0.0)
    worst_d = 0.0
    for k in sorted(set(cl.target) | set(cl.host) | set(cl.host_double)):
        a, h, d = cl.target.get(k), cl.host.get(k), cl.host_double.get(k)
        r_h, r_d = rel_diff(a, h), rel_diff(a, d)
        noise = below_floor(a, h, cl.noise_floor)
        figures[k] = {"target": a, "host_ctrl_f32": h, "host_double": d, "rel_diff_vs_host": _finite(r_h),
                      "rel_diff_vs_host_double": _finite(r_d), "below_noise_floor": noise,
                      "within_tolerance": agrees(a, h, rtol=CLOSED_LOOP_RTOL, atol=cl.noise_floor)}
        if not noise and not r_h <= worst[1]:
            worst = (k, r_h)
        if not below_floor(a, d, cl.noise_floor) and not r_d <= worst_d:
            worst_d = r_d
    return {"law": cl.law, "scenario": cl.scenario, "status": cl.target.get("status"),
            "image": {"name": cl.elf.stem, "flash_bytes": flash, "ram_bytes": ram}, "figures": figures,
            "noise_floor": cl.noise_floor, "rtol": CLOSED_LOOP_RTOL,
            "max_rel_diff_vs_host": _finite(worst[1]), "worst_figure_vs_host": worst[0],
            "max_rel_diff_vs_host_double": _finite(worst_d)}


def check(doc: dict[str, Any]) -> list[str]:
    """The tolerance violations of a report, as messages."""
    bad = []
    for name, e in sorted(doc["images"].items()):
        tol = e["max_err_bound"]
        if not e["max_err_vs_host"] <= tol:
            bad.append(f"{name}: error {e['max_err_vs_host']:.3g} of the command range > {tol:.3g} "
                       f"(worst {e['worst_case']})")
    for model, m in sorted(doc["models"].items()):
        if "failed" in m:
            bad.append(f"{model}: failed: {m['failed']}")
        loops = [("", m["closed_loop"])] if m.get("closed_loop") else []
        loops += [(f" (law {law})", cl) for law, cl in sorted(m.get("closed_loop_laws", {}).items())]
        for which, cl in loops:
            for k, f in sorted(cl["figures"].items()):
                if not agrees(f["target"], f["host_ctrl_f32"], rtol=cl["rtol"], atol=cl["noise_floor"]):
                    bad.append(f"{model} closed loop{which}: {k} = {f['target']} on the target against "
                               f"{f['host_ctrl_f32']} on the host (rtol {cl['rtol']:g}, noise floor "
                               f"{cl['noise_floor']:.2g})")
    return bad


def write(doc: dict[str, Any], path: Path) -> None:
    """Sorted JSON (strict: no NaN or infinity), one trailing newline, written atomically (temp file, fsync, rename)."""
    from underact.base import golden

    path.parent.mkdir(parents=True, exist_ok=True)
    golden.write_atomic(path, json.dumps(doc, indent=2, sort_keys=True, allow_nan=False) + "\n")


def _g(v: float | None) -> str:
    return "non-finite" if v is None else f"{v:.2g}"


def table(doc: dict[str, Any]) -> str:
    """The report as text."""
    lines = [f"{'image':36s} {'flash':>7s} {'(ctrl)':>6s} {'RAM':>6s} {'stack':>6s} {'(run)':>6s} "
             f"{'insn/step':>10s} {'err/range':>9s} {'bound':>9s}"]
    for name, e in sorted(doc["images"].items()):
        lines.append(f"{name:36s} {e['flash_bytes']:7d} {e['controller_flash_bytes']:6d} {e['ram_bytes']:6d} "
                     f"{e['stack_bytes']:6d} {e['stack_measured_bytes']:6d} {e['instructions_per_step']:10.1f} "
                     f"{e['max_err_vs_host']:9.2g} {e['max_err_bound']:9.2g}")
        if "recording_truncated_at_s" in e:
            lines.append(f"  host run non-finite from t = {e['recording_truncated_at_s']} s: replayed the "
                         f"{e['records']} records before it")
    for model, m in sorted(doc["models"].items()):
        if "skipped" in m:
            lines.append(f"{model}: skipped: {m['skipped']}")
            continue
        if "failed" in m:
            lines.append(f"{model}: failed: {m['failed']}")
            continue
        v = m["variant"]
        lines.append(f"{model} ({m['kind']}, design {v['label']} = variant {v['index']}, scenario {m['scenario']}):")
        for law, pl in sorted(m["per_law"].items()):
            b = pl["bound"]
            lines.append(f"  law {law}: {pl['records']} records (host run {pl['host_status']}); host f32 "
                         f"{b['host_f32_vs_host_f64']:.2g}, input rounding {b['input_rounding_sensitivity']:.2g} "
                         f"-> bound f32 {b['f32']:.2g}, f64 {b['f64']:.2g}")
        for cl in ([m["closed_loop"]] if m.get("closed_loop") else []) + list(m.get("closed_loop_laws", {}).values()):
            lines.append(f"  closed loop on target ({cl['image']['name']}, flash {cl['image']['flash_bytes']}, law "
                         f"{cl['law']}): status {cl['status']}, max rel. diff vs host {_g(cl['max_rel_diff_vs_host'])}"
                         f" ({cl['worst_figure_vs_host'] or 'all equal'}), vs host double "
                         f"{_g(cl['max_rel_diff_vs_host_double'])}; noise floor {cl['noise_floor']:.2g}")
    return "\n".join(lines)
