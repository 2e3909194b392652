"""One sweep of one model, end to end: draw, design per sample time, build, run on the cluster, write, report."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from underact.base import golden, kinds
from underact.codegen.artefacts import DesignArtefact, ModelArtefact, load_design_for, load_model
from underact.codegen.build import BuildConfig, make
from underact.codegen.errors import CodegenError
from underact.codegen.spec import CodegenSpec, spec_of
from underact.derive import registry, spec_json
from underact.derive.spec import Choice, Sweep
from underact.sweep import backend, cluster, designs, plots, report, results, sample
from underact.sweep.errors import SweepError
from underact.sweep.runners import Chunk

#: A column row every this many plant steps in the state-feedback runs (10 ms at a 1 ms step).
LOG_EVERY = 10
#: Chunks per worker (several, so that the progress bar moves and the last chunk does not leave a core idle).
CHUNKS_PER_WORKER = 8
BACKENDS = {"batch": "sim.batch (<p>_sim_batch: every run of a chunk in one C call)",
            "interim": "ctypes (codegen.binding, interim: plant RK4 step and ctrl_step per call from Python)"}


@dataclass(frozen=True)
class Settings:
    """How to run: where the artefacts are, where results go, how many runs, which cluster."""

    generated: Path
    out_root: Path
    runs: int | None = None
    scheduler: str | None = None
    workers: int | None = None
    processes: bool = True
    chunk: int | None = None
    only: str | None = None


def _build(name: str, src: Path, out: Path) -> Path:
    if not (src / "Makefile").is_file():
        raise CodegenError(f"{src} has no generated sources; run `underact codegen` first")
    bdir = (out / "c").resolve()
    make(src, bdir, BuildConfig())
    return bdir


def _swept(sw: Sweep, model: ModelArtefact) -> list[report.Swept]:
    units = {p.name: p.unit for p in model.parameters}
    out = []
    for s, d in sorted(sw.parameters.items(), key=lambda i: i[0].name):
        out.append(report.Swept(f"draw.param.{s.name}", s.name, "× nominal" if d.relative else units[s.name], None,
                                isinstance(d, Choice)))
    for k, d in sorted(sw.controller_options.items()):
        if isinstance(d, Choice) and len(d.values) < 2:
            continue
        out.append(report.Swept(f"draw.opt.{k}", f"option {k}", "× declared" if d.relative else "", None,
                                isinstance(d, Choice)))
    if sw.sample_times is not None and len(sw.sample_times.values) > 1:
        out.append(report.Swept("draw.Ts", "Ts", "s", None, True))
    for s, nd in sorted(sw.noise.items(), key=lambda i: i[0].name):
        if not isinstance(nd, (int, float)):
            out.append(report.Swept(f"draw.noise.{s.name}", f"noise σ {s.name}", sw.units.get(s.name, ""), None,
                                    isinstance(nd, Choice)))
    for s, d in sorted(sw.initial.items(), key=lambda i: i[0].name):
        out.append(report.Swept(f"draw.x0.{s.name}", f"{s.name}(0)",
                                "× scenario" if d.relative else sw.units.get(s.name, ""), None, isinstance(d, Choice)))
    return out


def _chunks(items: list[dict[str, float]], size: int) -> list[tuple[dict[str, float], ...]]:
    return [tuple(items[i:i + size]) for i in range(0, len(items), size)]


def _state_feedback_job(sw: Sweep, model: ModelArtefact, design: DesignArtefact, spec: CodegenSpec, sc: Any,
                        cases: list[dict[str, float]], lib: Path, model_json: Path) -> tuple[backend.StateFeedbackJob,
                                                                                               str]:
    laws = dict(kinds.get(design.kind).laws)
    law = sw.law or next(iter(laws))
    if law not in laws:
        raise SweepError(f"sweep {sw.name!r}: law {law!r} is not one of the {design.kind} kind's ({', '.join(laws)})")
    if sw.sample_times is None:
        if not design.discrete:
            raise SweepError(f"sweep {sw.name!r}: the design has no discrete variant; declare sample_times")
        for c in cases:
            c["Ts"] = float(design.discrete[0].Ts or 0.0)
    ts_all = sorted({c["Ts"] for c in cases})
    variant = 0
    if design.kind == "lq_servo":
        sampled = designs.designs_at(model_json, model.name, ts_all)
    else:
        match = [i for i, g in enumerate(design.variants) if g.Ts is not None and
                 any(abs(g.Ts - t) <= 1e-12 * t for t in ts_all)]
        if len(ts_all) != 1 or not match:
            raise SweepError(f"sweep {sw.name!r}: a {design.kind} sweep runs one of the designed sample times "
                             f"({', '.join(repr(g.Ts) for g in design.discrete)}), not {ts_all}; add them to the "
                             "model's Controller.sample_times and run `underact synth` and `underact codegen`")
        variant = match[0]
        sampled = {ts_all[0]: designs.SampledDesign(ts_all[0], design.variants[variant].K_F,
                                                    design.variants[variant].K_I, math.nan)}
    gains = {ts: (tuple(tuple(float(v) for v in r) for r in d.K_F), tuple(tuple(float(v) for v in r) for r in d.K_I))
             for ts, d in sampled.items()}
    job = backend.StateFeedbackJob(library=str(lib), model_json=str(model_json),
                                   plant="full" if spec.constrained else "reduced", law=laws[law], variant=variant,
                                   duration=sc.duration, step=sc.step, gains=gains, normal_index=spec.normal_index,
                                   log_every=LOG_EVERY, x_eq=tuple(float(v) for v in design.x_op),
                                   columns=registry.hook(model.name, "sweep_metrics") is not None
                                   if model.name in registry.available() else False)
    return job, designs.designs_sha256(sampled) if design.kind == "lq_servo" else design.sha256


def run_sweep(name: str, sw: Sweep, settings: Settings, *,
              progress: Callable[[int, int], Callable[[int], None]] | None = None) -> dict[str, Any]:
    """Run one sweep; the summary document (also written beside the Parquet file)."""
    folder = settings.generated / name
    model_json = folder / "model.json"
    model = load_model(model_json)
    design = load_design_for(folder / "design.json", model)
    spec = spec_of(model)
    scen = {s.name: s for s in spec.scenarios}
    sc = scen[sw.scenario] if sw.scenario else spec.scenarios[0]
    if sw.duration is not None:
        sc = dataclasses.replace(sc, duration=float(sw.duration))
    by_name = {s.name: s for s in (*model.x, *model.xd)}
    ctl = spec_json.read_controller(model.doc, by_name)
    options = dict(ctl.options) if ctl is not None else {}
    plan = sample.SweepPlan(sweep=sw, model=model, scenario=sc.name, x0=sc.x0, options=options)
    n = settings.runs if settings.runs is not None else sample.run_count(sw)
    if n < 1:
        raise SweepError(f"--runs must be at least 1, not {n}")
    cases = sample.cases(plan, n)
    out = settings.out_root / name / "sweep"
    bdir = _build(name, folder / "c", settings.out_root / name / "sweep")
    workers = settings.workers or cluster.default_workers()
    size = settings.chunk or max(1, min(200, math.ceil(n / (workers * CHUNKS_PER_WORKER))))
    success = tuple(sorted(sw.success.items()))
    if design.kind == "oscillator":
        if sw.sample_times is not None:
            raise SweepError(f"sweep {sw.name!r}: the oscillator kind runs its declared control period; drop "
                             "sample_times")
        keys = tuple(sorted({k for c in cases for k in c if k.split(".")[0] in ("param", "opt", "x0", "noise")}))
        chunks = [Chunk(model=name, model_json=str(model_json), design_json=str(folder / "design.json"),
                        kind=design.kind, cases=c, success=success, driver=str(bdir / f"{name}_sim"),
                        scenario=sc.name, law=sw.law, overridable=keys, duration=sc.duration)
                  for c in _chunks(cases, size)]
        designs_hash, backend_name = design.sha256, "the compiled driver <p>_sim, one process per run"
    else:
        job, designs_hash = _state_feedback_job(sw, model, design, spec, sc, cases, bdir / f"lib{name}.so",
                                                model_json)
        chunks = [Chunk(model=name, model_json=str(model_json), design_json=str(folder / "design.json"),
                        kind=design.kind, cases=c, success=success, job=job) for c in _chunks(cases, size)]
        backend_name = BACKENDS[backend.BACKEND]
    t0 = time.perf_counter()
    tick = progress(n, workers) if progress is not None else None
    clock: dict[str, float] = {}
    rows = cluster.run(chunks, scheduler=settings.scheduler, workers=workers, processes=settings.processes,
                       progress=tick, timing=clock)
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: int(r["run"]))
    meta = {"model": name, "sweep": sw.name, "model_sha256": model.sha256, "design_sha256": design.sha256,
            "designs_sha256": designs_hash, "seed": sw.seed, "runs": n, "declaration": sample.describe(sw),
            "backend": backend_name}
    table = results.table(rows)
    results.write(out / f"{sw.name}.parquet", table, meta)
    outputs = [o for o, _ in model.outputs]
    swept = _swept(sw, model)
    doc = report.summarise(rows, swept=swept, outputs=outputs, units=sw.units, success=sw.success)
    timing = {"wall_s": wall, "runs_per_s": n / wall if wall > 0 else 0.0, "compute_s": clock.get("compute_s"),
              "workers": f"the cluster at {settings.scheduler}" if settings.scheduler else workers,
              "chunk_runs": size}
    full = {"meta": meta | timing, "summary": doc}
    title = f"{name}/{sw.name}"
    golden.write_atomic(out / f"{sw.name}.json", json.dumps(full, indent=1, sort_keys=True, allow_nan=False) + "\n")
    golden.write_atomic(out / f"{sw.name}.md", report.markdown(title, sw.description, doc, meta | timing))
    figs = [plots.outcomes(sw.name, doc, swept, out), plots.errors(sw.name, rows, outputs, sw.units, sw.success, out)]
    hook = registry.hook(name, "sweep_figures") if name in registry.available() else None
    if hook is not None:
        figs += hook(sw.name, table, out, design.doc)
    print(report.console(title, doc, meta | timing), flush=True)
    return full | {"figures": [str(f) for f in figs if f is not None]}


def sweeps_to_run(name: str, generated: Path, only: str | None) -> list[Sweep]:
    """The model's sweeps (or the one named), refused in one line when there is no such sweep."""
    model = load_model(generated / name / "model.json")
    sws = list(sample.sweeps_of(model))
    if only is not None:
        sws = [s for s in sws if s.name == only]
        if not sws:
            names = ", ".join(s.name for s in sample.sweeps_of(model)) or "none"
            raise SweepError(f"model {name!r} declares no sweep {only!r} (its sweeps: {names}); name one of them or "
                             "declare it with Sweep(...) in the model file and run `underact derive`")
    return sws
