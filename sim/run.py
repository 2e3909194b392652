"""``underact sim MODEL``: build the generated simulation driver, run the model's closed loops, write the results.

Reads generated/<model>/model.json, design.json and c/ of the project (:mod:`underact.base.project`), builds the
driver (gcc, double) into build/<model>/c/,
runs every scenario the model declares (or the default regulation run) with every law and design of its
controller kind (:mod:`underact.sim.kinds`), and writes to ``build/<model>/``: one CSV per run, the generic figures and
the model's own, and ``metrics.json`` (:mod:`underact.sim.metrics`). Everything is computed by the compiled C; Python
only reads and draws.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from underact.base import cli, fmt, golden, project
from underact.codegen.artefacts import load_design_for, load_model
from underact.codegen.build import BuildConfig, make
from underact.codegen.errors import CodegenError
from underact.codegen.spec import spec_of
from underact.sim import kinds


def build_driver(model_name: str, build_root: Path, *, src: Path | None = None, cc: str = "gcc") -> Path:
    """Compile the project's ``generated/<model>/c`` (or ``src``), double, into ``build_root/c``; the driver's path."""
    src = src or project.generated() / model_name / "c"
    if not (src / "Makefile").is_file():
        raise CodegenError(f"{src} has no generated sources; run `underact codegen {model_name}` first")
    bdir = build_root.resolve() / "c"  # make runs in src: a relative build folder would land there
    exe = bdir / f"{model_name}_sim"
    make(src, bdir, BuildConfig(cc=cc), str(exe))
    return exe


def simulate(name: str, *, out: Path, generated: Path, plant: str = "full", log_every: int = 5, figures: bool = True,
             design_path: Path | None = None, src: Path | None = None) -> dict[str, Any]:
    """Run every closed loop of one model; the metrics document (also written to ``out/metrics.json``)."""
    folder = generated / name
    model = load_model(folder / "model.json")
    design = load_design_for(design_path or folder / "design.json", model)
    spec = spec_of(model)
    if plant == "full" and not spec.constrained:
        plant = "reduced"
    out.mkdir(parents=True, exist_ok=True)
    exe = build_driver(name, out, src=src or folder / "c")
    ctx = kinds.SimContext(model=model, design=design, spec=spec, exe=exe, out=out, plant=plant,
                           log_every=log_every, figures=figures)
    mod = kinds.module(design.kind)
    # A kind whose model studies add entries of their own to metrics.json returns them with its runs.
    part = mod.run_document(ctx) if hasattr(mod, "run_document") else {"runs": mod.run(ctx)}
    doc = {
        "model": name,
        "kind": design.kind,
        **part,
        "scenarios": {s.name: {"description": s.description, "duration_s": s.duration, "plant_step_s": s.step,
                               "x0": list(s.x0), "default": s.default} for s in spec.scenarios},
        "plant": plant,
        "csv_every_steps": log_every,
        "baumgarte_alpha_beta_per_step": spec.baumgarte_per_step if spec.constrained else None,
        "inputs": {"model.json": model.sha256, "design.json": design.sha256},
    }
    golden.write_atomic(out / "metrics.json", json.dumps(doc, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return doc


def main(argv: list[str] | None = None) -> int:
    """Run the closed loops of each named model and write CSV, figures and metrics.

    Bad artefacts or paths: one line, exit 2; a driver that fails: one line, exit 1 (:mod:`underact.base.cli`).
    """
    ap = cli.parser("sim", prog="underact sim", description=__doc__)
    ap.add_argument("models", nargs="+")
    ap.add_argument("--out", type=Path, default=None, help="default: the project's build/<model> (one model only)")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--plant", choices=("full", "reduced"), default="full",
                    help="full constrained plant (default; the reduced one for unconstrained models) or reduced")
    ap.add_argument("--log-every", type=int, default=5, help="CSV row every N plant steps (default 5)")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--design", type=Path, default=None, help="design.json (default generated/<model>/)")
    ap.add_argument("--src", type=Path, default=None, help="generated C folder (default generated/<model>/c)")
    ap.add_argument("--json", action="store_true", help="print {model: metrics.json} on stdout (the summary "
                                                        "lines go to stderr)")
    args = ap.parse_args(argv)
    if args.out is not None and len(args.models) > 1:
        ap.error("--out takes one model")
    if args.log_every < 1:
        ap.error(f"--log-every must be a whole number >= 1, not {args.log_every}")

    def body() -> int:
        docs = {}
        for name in args.models:
            t0 = time.perf_counter()
            out = args.out or project.build() / name
            with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
                doc = simulate(name, out=out, generated=args.generated or project.generated(), plant=args.plant,
                               log_every=args.log_every, figures=not args.no_figures, design_path=args.design,
                               src=args.src)
            docs[name] = doc
            bad = [k for k, r in doc["runs"].items() if r["status"] != "ok"]
            print(f"sim {name}: {len(doc['runs'])} runs ({len(bad)} not ok), metrics and figures in {out} "
                  f"({fmt.seconds(time.perf_counter() - t0)})", file=sys.stderr if args.json else sys.stdout)
        if args.json:
            print(json.dumps(docs, indent=2, sort_keys=True, allow_nan=False))
        return 0

    # A driver that exits with an error (RuntimeError from sim.kinds) is a failed run, not a refused input.
    return cli.run("sim", body, debug=args.debug, failures=(RuntimeError,))


if __name__ == "__main__":
    sys.exit(main())
