"""``python -m underact.bench [MODEL…]``: issue 7's benchmark of every registered model, stage by stage.

Generated code, closed loop, derivation, pipeline.
Models: the ones named, or every model of ``derive.registry.available()`` whose artefacts and generated C are
under ``--generated`` (default generated/); a model that cannot be benchmarked is listed with the reason. One run,
one machine, one compiler and flag set for all C (``--cc``, ``--opt``, default gcc -O2). Prints a table and writes
``build/bench/bench.json`` (``ratios`` keyed ``<model>.<ratio>`` beside the raw figures, compiler versions, machine
facts) and ``bench.md``. ``--tiny`` is the seconds-long configuration the tests use (few batches and calls, a
0.5 s SciPy horizon, no derivation or pipeline). Timings are machine-dependent and never asserted; every kernel
variant is checked against NumPy before it is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

from underact.base import cli, fmt, golden, project
from underact.bench import check, closed_loop, derivation, equal_accuracy, indirect_call, kernels, kinds, report, timing
from underact.bench import sweep as bench_sweep
from underact.bench.capi import prototype, read_layout
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.build import compiler_version, have_compiler
from underact.codegen.errors import CodegenError
from underact.codegen.plant import CNames
from underact.codegen.spec import spec_of
from underact.derive import registry

#: Targets of issue 7 for every model (ratio ≤ target, except the speed-up: ≥); None: reported, no target.
TARGETS: dict[str, float | None] = {
    "reduced_rhs_vs_sympy_cse": 0.7, "reduced_rhs_vs_casadi": 0.4, "full_dynamics_vs_sympy_cse": None,
    "full_dynamics_vs_casadi": None, "ctrl_step_vs_sympy_cse": 0.8, "ctrl_step_vs_casadi": None,
    "sim_speedup_vs_scipy": 1000.0, "derive_vs_lagranges": 0.5,
    # issue 20: the C runtime's RK4 (right-hand side through a function pointer) over the plant's inlined RK4
    "rk4_indirect_vs_direct": None,
    # issue 13: speed-ups of the closed loop at equal final-state error (1e-10), bench.equal_accuracy
    "closed_loop_vs_casadi_cvodes": 10.0, "closed_loop_vs_scipy": 1000.0,
    # issue 13: a model's first declared sweep through the sweep stage (bench.sweep): 10^4 runs in <= 60 s on 2
    # workers, i.e. >= 1e4/60 runs per second of compute, and 2 workers >= 1.7x one worker's throughput
    "sweep_runs_per_s": 1e4 / 60.0, "sweep_scaling_2_workers": 1.7}
AT_LEAST = ("sim_speedup_vs_scipy", "closed_loop_vs_casadi_cvodes", "closed_loop_vs_scipy", "sweep_runs_per_s",
            "sweep_scaling_2_workers")


@dataclass(frozen=True)
class Config:
    """Sizes of one run: timing batches and calls, NumPy repeats and calls, closed-loop repeats and horizon."""

    batches: int
    calls: int
    repeats: int
    number: int
    cl_repeats: int
    cl_duration: float | None
    tiny: bool

    @staticmethod
    def of(tiny: bool) -> Config:
        """The full configuration, or the tests' tiny one."""
        return Config(3, 200, 3, 20, 1, 0.5, True) if tiny else Config(41, 20000, 15, 300, 5, None, False)


def _machine() -> dict[str, Any]:
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor()
    return {"nproc": os.cpu_count(), "cpu": cpu, "python": platform.python_version(),
            "platform": platform.platform()}


def artefacts(name: str, generated: Path) -> tuple[ModelArtefact, DesignArtefact | None, str | None] | str:
    """model.json, design.json (or None with the reason) of a model under ``generated``; the reason it has none."""
    folder = generated / name
    if not (folder / "model.json").is_file():
        return f"no {folder / 'model.json'} (run make derive)"
    if not (folder / "c").is_dir():
        return f"no generated C in {folder / 'c'} (run make codegen)"
    try:
        model = load_model(folder / "model.json")
        spec_of(model)
    except (CodegenError, KeyError, ValueError) as e:
        return f"{folder / 'model.json'} cannot be read by this version ({e}); regenerate it"
    try:
        return model, load_design_for(folder / "design.json", model), None
    except (CodegenError, KeyError, ValueError) as e:
        return model, None, str(e)


def kernel_section(ks: kernels.Kernels, work: Path, *, cc: str, opt: str, cfg: Config) -> dict[str, Any]:
    """Build, check (before timing) and time every kernel variant of one model."""
    built = timing.build(ks, work, cc=cc, opt=opt, batches=cfg.batches, calls=cfg.calls)
    worst = check.check(built, ks)
    order = {k.key: i for i, k in enumerate(ks.kernels)}
    ts = sorted(timing.run(built, ks, repeats=cfg.repeats, number=cfg.number),
                key=lambda t: (order[t.kernel], kernels.VARIANTS.index(t.variant)))
    ir = timing.instructions(built, ks) or {}
    return {"kernels": [asdict(t) | {"ops": t.ops, "instructions_per_call": ir.get((t.kernel, t.variant))}
                        for t in ts],
            "kernel_check_max_rel_dev": worst, "skipped": dict(ks.skipped)}


def _kind_context(model: ModelArtefact, design: DesignArtefact, spec: Any, src: Path) -> kinds.KindContext:
    """What a kind's bench plug-in reads: the artefacts, the spec, the C names, layout and step prototype."""
    c = CNames(model.name)
    return kinds.KindContext(model=model, design=design, spec=spec, c=c, layout=read_layout(src, c.prefix),
                             step=prototype(src, f"{c.prefix}_ctrl_step"))


def closed_loop_section(model: ModelArtefact, design: DesignArtefact, src: Path, work: Path, *, cfg: Config,
                        rhs_ns: float | None, cc: str, opt: str) -> dict[str, Any] | None:
    """The closed loop of a state-feedback model (a kind with a continuous law); None for the others."""
    mod = kinds.module(design.kind)
    if getattr(mod, "continuous_law", None) is None or design.continuous is None:
        return None
    spec = spec_of(model)
    ctx = _kind_context(model, design, spec, src)
    cl = closed_loop.run(model, spec, mod.continuous_law(ctx), mod.LAW[0], src, work, duration=cfg.cl_duration,
                         repeats=cfg.cl_repeats)
    doc = asdict(cl) | {"speedup": cl.speedup, "speedup_monitored": cl.speedup_monitored,
                        "speedup_process": cl.speedup_process, "differences": cl.differences()}
    if rhs_ns is not None:
        # four reduced-RHS evaluations per RK4 step at the kernel section's median: no driver goes below it
        floor_s = 4 * cl.steps_c * rhs_ns * 1e-9
        doc["floor_s"] = floor_s
        doc["speedup_bound"] = cl.scipy_s / floor_s
    # issue 20: the runtime's RK4 through a function pointer against the plant's inlined one (bench.indirect_call)
    doc["indirect_rhs"] = indirect_call.measure(spec, model.name, src, work / "indirect", cc=cc, opt=opt,
                                                total_steps=20_000 if cfg.tiny else 2_000_000,
                                                repeats=3 if cfg.tiny else 7)
    return doc


def equal_accuracy_section(model: ModelArtefact, design: DesignArtefact, src: Path, work: Path, *,
                           cfg: Config, cc: str, opt: str) -> dict[str, Any] | None:
    """Issue 13's closed loop at equal accuracy (:mod:`bench.equal_accuracy`); None for a kind without a law."""
    mod = kinds.module(design.kind)
    if getattr(mod, "symbolic_law", None) is None or design.continuous is None:
        return None
    spec = spec_of(model)
    ctx = _kind_context(model, design, spec, src)
    return equal_accuracy.run(model, spec, mod.continuous_law(ctx), mod.symbolic_law(ctx), mod.LAW[1], src,
                              work.resolve(), duration=cfg.cl_duration, repeats=1 if cfg.tiny else 5, cc=cc, opt=opt)


def derivation_section(name: str, *, cc: str, opt: str, lagranges_timeout: float) -> dict[str, Any]:
    """Per-stage pipeline seconds, the engine alone, and LagrangesMethod on the same model."""
    with tempfile.TemporaryDirectory(prefix=f"bench_{name}_") as tmp:
        stages = derivation.pipeline(name, Path(tmp), cc=cc, opt=opt)
    eng = derivation.engine_time(name)
    peer = derivation.lagranges_time(name, timeout=lagranges_timeout)
    return {"pipeline_s": stages, "derive": {
        "cli_s": stages["derive"], **asdict(eng), "lagranges": asdict(peer), "lagranges_lower_bound": not peer.finished,
        "engine_vs_lagranges": eng.engine_s / peer.total_s,
        # like for like: both in-process, imports and model set-up excluded
        "engine_vs_lagranges_in_process": eng.engine_s / peer.phases["total_s"] if peer.finished else None}}


def ratios_of(name: str, m: dict[str, Any], tiny: bool) -> tuple[dict[str, float | None], dict[str, float],
                                                                 dict[str, float]]:
    """The model's headline ratios (keyed ``<model>.<ratio>``), every kernel ratio, the instruction ratios."""
    by = {(k["kernel"], k["variant"]): k for k in m["kernels"]}
    head: dict[str, float | None] = {}
    every: dict[str, float] = {}
    instr: dict[str, float] = {}
    for (kern, v), t in by.items():
        if v == "underact":
            continue
        u = by[kern, "underact"]
        every[f"{name}.{kern}_vs_{v}"] = u["ns_median"] / t["ns_median"]
        if t["instructions_per_call"] and u["instructions_per_call"]:
            instr[f"{name}.{kern}_vs_{v}"] = u["instructions_per_call"] / t["instructions_per_call"]
    for r in TARGETS:  # the headline ratios in the order of TARGETS
        if f"{name}.{r}" in every:
            head[f"{name}.{r}"] = every[f"{name}.{r}"]
    if m.get("closed_loop") is not None:
        head[f"{name}.sim_speedup_vs_scipy"] = None if tiny else m["closed_loop"]["speedup"]
        head[f"{name}.rk4_indirect_vs_direct"] = None if tiny else m["closed_loop"]["indirect_rhs"]["ratio"]
    if m.get("equal_accuracy") is not None:
        for k, v in m["equal_accuracy"]["ratios"].items():
            head[f"{name}.{k}"] = None if tiny else v
    if m.get("sweep") is not None:
        for k in ("sweep_runs_per_s", "sweep_scaling_2_workers"):
            head[f"{name}.{k}"] = m["sweep"][k]
    if not tiny:
        d = m["derive"]
        head[f"{name}.derive_vs_lagranges"] = d["cli_s"] / d["lagranges"]["total_s"]
    return head, every, instr


def met(key: str, value: float | None) -> bool | None:
    """Whether a ratio meets its target (None without a value or a target)."""
    target = TARGETS[key.split(".", 1)[1]]
    if value is None or target is None:
        return None
    return value >= target if key.split(".", 1)[1] in AT_LEAST else value <= target


def select(names: list[str], generated: Path) -> tuple[dict[str, tuple[ModelArtefact, DesignArtefact | None,
                                                                       str | None]], dict[str, str]]:
    """The models to benchmark (named, or every registered one) and those skipped, with the reason."""
    known = registry.available()
    unknown = [n for n in names if n not in known]
    if unknown:
        raise SystemExit(f"error: unknown model(s) {', '.join(unknown)}; registered: {', '.join(known)}")
    chosen, skipped = {}, {}
    for n in names or known:
        got = artefacts(n, generated)
        if isinstance(got, str):
            skipped[n] = got
        else:
            chosen[n] = got
    return chosen, skipped


def bench(names: list[str], *, generated: Path, cc: str, opt: str, tiny: bool, lagranges_timeout: float,
          out: Path, sweep_runs: int = 0) -> dict[str, Any]:
    """Every section for every model; the JSON document."""
    t_start = time.perf_counter()
    cfg = Config.of(tiny)
    chosen, skipped = select(names, generated)
    models: dict[str, Any] = {}
    for name, (model, design, design_err) in fmt.progress(chosen.items(), desc="bench", total=len(chosen),
                                                          unit="model"):
        t0 = time.perf_counter()
        src = generated / name / "c"
        try:
            ks = kernels.kernels(model, design, src, design_error=design_err)
        except CodegenError as e:
            skipped[name] = str(e)
            continue
        m: dict[str, Any] = {"kind": design.kind if design else None, "constrained": spec_of(model).constrained}
        m |= kernel_section(ks, out / "work" / name / "kernels", cc=cc, opt=opt, cfg=cfg)
        rhs = next((k["ns_median"] for k in m["kernels"] if k["kernel"] == "reduced_rhs"
                    and k["variant"] == "underact"), None)
        cl = None if design is None else closed_loop_section(model, design, src, out / "work" / name / "closed_loop",
                                                             cfg=cfg, rhs_ns=rhs, cc=cc, opt=opt)
        if cl is not None:
            m["closed_loop"] = cl
        eq = None if design is None else equal_accuracy_section(model, design, src, out / "work" / name / "equal",
                                                                cfg=cfg, cc=cc, opt=opt)
        if eq is not None:
            m["equal_accuracy"] = eq
        elif design is not None:
            m["skipped"]["closed_loop"] = (f"controller kind {design.kind!r} has no continuous state-feedback law "
                                           "in bench.kinds")
        if not tiny:
            m |= derivation_section(name, cc=cc, opt=opt, lagranges_timeout=lagranges_timeout)
        if sweep_runs > 0:  # the model's first declared sweep on 1 and 2 local workers (None when it declares none)
            sw = bench_sweep.measure(name, runs=sweep_runs, generated=generated, work=out / "work" / name / "sweep")
            if sw is not None:
                m["sweep"] = sw
        m["seconds"] = time.perf_counter() - t0
        models[name] = m
        print(f"bench {name}: {fmt.seconds(m['seconds'])}", file=sys.stderr, flush=True)
    ratios: dict[str, float | None] = {}
    every: dict[str, float] = {}
    instr: dict[str, float] = {}
    for name, doc in models.items():
        head, all_k, ins = ratios_of(name, doc, tiny)
        ratios |= head
        every |= all_k
        instr |= ins
    return {
        "compiler": {"cc": cc, "version": compiler_version(cc), "flags": f"-std=c99 {opt}",
                     "others": {x: compiler_version(x) for x in ("gcc", "clang") if x != cc and have_compiler(x)}},
        "versions": {p: version(p) for p in ("sympy", "casadi", "numpy", "scipy")},
        "machine": _machine(), "tiny": tiny, "generated": str(generated),
        "models": models, "skipped_models": skipped,
        "ratios": ratios, "ratios_all_kernels": every, "ratios_instructions": instr,
        "targets": {k: {"target": TARGETS[k.split(".", 1)[1]], "at_least": k.split(".", 1)[1] in AT_LEAST,
                        "met": met(k, v)} for k, v in ratios.items()},
        "seconds": time.perf_counter() - t_start,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and write build/bench/bench.json and bench.md."""
    ap = cli.parser("bench", prog="underact bench", description=__doc__,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="*", help="model names (default: every registered model with generated C)")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--out", type=Path, default=None, help="default: the project's build/bench/")
    ap.add_argument("--cc", default="gcc")
    ap.add_argument("--opt", default="-O2")
    ap.add_argument("--tiny", action="store_true", help="seconds-long configuration (tests)")
    ap.add_argument("--sweep-runs", type=int, default=None,
                    help="runs of each model's first declared sweep, on 1 and on 2 workers (default 2000; 0 skips; "
                         "--tiny: 0)")
    ap.add_argument("--lagranges-timeout", type=float, default=60.0,
                    help="seconds LagrangesMethod may take per model before it is reported as a lower bound "
                         "(default 60)")
    args = ap.parse_args(argv)
    args.out = args.out or project.build() / "bench"
    generated = args.generated or project.generated()

    def body() -> int:
        args.out.mkdir(parents=True, exist_ok=True)
        doc = bench(args.models, generated=generated.resolve(), cc=args.cc, opt=args.opt, tiny=args.tiny,
                    lagranges_timeout=args.lagranges_timeout, out=args.out,
                    sweep_runs=(0 if args.tiny else 2000) if args.sweep_runs is None else args.sweep_runs)
        md = report.markdown(doc)
        golden.write_all_atomic({args.out / "bench.json": json.dumps(doc, indent=2, sort_keys=True,
                                                                   allow_nan=False)
                                 + "\n", args.out / "bench.md": md})
        sys.stdout.write(md)
        if not doc["models"]:
            print(f"error: bench: no model could be benchmarked ({doc['skipped_models']})", file=sys.stderr)
            return 1
        return 0

    return cli.run("bench", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
