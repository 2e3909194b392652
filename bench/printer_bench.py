"""The printer comparison: the same functions through the SymPy printer and through CasADi, op counts and ns/call.

``python -m underact.bench.printer_bench MODEL`` writes ``build/<model>/printer_comparison.{json,md}``. The harness is
reusable (``underact bench`` adds baselines to it): :func:`underact.bench_sources` emits a C timing loop for any list of
functions with our calling convention, :func:`run` compiles and runs it. Timings: median, min and max over
batches of calls, with inputs cycling through 64 seeded states so nothing is hoisted out of the loop.
Timings are machine-dependent and never committed; the choice they support is recorded in
:data:`DEFAULT_BACKEND` with the figures that made it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

from underact.base import golden, project
from underact.bench.capi import read_layout
from underact.codegen import casadi_backend, plant
from underact.codegen.artefacts import ModelArtefact, load_model
from underact.codegen.build import compile_c, compiler_version
from underact.codegen.functions import CFunction, render
from underact.codegen.plant import CNames
from underact.codegen.program import OpCount, count_ops
from underact.codegen.spec import spec_of

#: The backend ``underact codegen`` prints with, chosen by this benchmark (gcc 12.2 -O2, shared noisy machine, two
#: runs, functions interleaved batch by batch), on the first constrained model of the registry. SymPy printer /
#: CasADi, ns per call (median): reduced RHS (LDLᵀ) 0.85–0.95, full dynamics 0.83–0.92, with 131 vs 107 and 201
#: vs 173 counted operations (CasADi folds a·(1/b) into a/b: 11 and 18 divisions against our 5 and 7). CasADi
#: wins only on the explicit λ of eq. 21 (1.18–1.20), which is not emitted: the numeric 2×2 solve is 0.15–0.2× its
#: cost. Decisive besides speed: CasADi's C has 16 unused-parameter warnings under -Wall -Wextra and 48
#: double-promotion/conversion warnings in a float build, where the SymPy path compiles clean. ``underact bench``
#: reports the same comparison for every model (its ``casadi_program`` rows); re-run
#: ``python -m underact.bench.printer_bench MODEL`` for the plant functions alone.
DEFAULT_BACKEND = "sympy"

BATCHES = 31
CALLS = 20000


@dataclass(frozen=True)
class Speed:
    """ns per call (median of the batches, min, max) of one compiled function and its counted operations."""

    ns_median: float
    ns_min: float
    ns_max: float
    add: int
    mul: int
    div: int
    call: int

    @property
    def ops(self) -> int:
        """All counted operations."""
        return self.add + self.mul + self.div + self.call

    @staticmethod
    def fields(median: float | str, lo: float | str, hi: float | str, ops: OpCount) -> dict[str, Any]:
        """The keyword arguments of these fields from a timing triple (numbers or their text) and an OpCount."""
        return {"ns_median": float(median), "ns_min": float(lo), "ns_max": float(hi), "add": ops.add,
                "mul": ops.mul, "div": ops.div, "call": ops.call}


@dataclass(frozen=True)
class Result(Speed):
    """One function through one backend."""

    function: str
    backend: str


def bench_functions(model: ModelArtefact, c: CNames) -> list[CFunction]:
    """The functions compared: the reduced RHS (LDLᵀ and explicit); with constraints the full dynamics, explicit λ."""
    spec = spec_of(model)
    fns = [plant.reduced_rhs(model, c), plant.reduced_rhs(model, c, explicit=True)]
    if spec.constrained:
        fns += [plant.full_dynamics(model, spec, c), plant.full_lambda_explicit(model, c)]
    return fns


def bench_sources(fns: list[tuple[str, CFunction]], struct_sizes: dict[str, int], *, header: str,
                  batches: int = BATCHES, calls: int = CALLS, extra_setup: Sequence[str] = ()) -> str:
    """A C program timing each ``(c_name, fn)``: prints ``name median min max checksum`` per function.

    The arguments of function ``k`` are variables ``v<k>_<name>`` filled with seeded values; ``extra_setup``
    lines run after that (to set, say, an int field of a struct the filler treats as reals).
    """
    lines = ["#define _POSIX_C_SOURCE 199309L", "#include <stdio.h>", "#include <stdlib.h>", "#include <time.h>",
             f'#include "{header}"', "",
             "static double now_ns(void)", "{", "  struct timespec ts;",
             "  clock_gettime(CLOCK_MONOTONIC, &ts);", "  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;", "}",
             "", "static int cmp(const void *a, const void *b)", "{",
             "  double x = *(const double *)a, y = *(const double *)b;", "  return (x > y) - (x < y);", "}", "",
             "static double lcg(unsigned long *s)", "{", "  *s = *s * 6364136223846793005UL + 1442695040888963407UL;",
             "  return ((double)(*s >> 11) / 9007199254740992.0) * 2.0 - 1.0;", "}", ""]
    protos = []
    for cname, fn in fns:
        protos.append(fn.signature().replace(f"{fn.name}(", f"{cname}(", 1).replace("static ", "") + ";")
    nf = len(fns)
    lines += protos + ["", "int main(void)", "{", f"  static double t[{nf}][{batches}];",
                       "  unsigned long seed = 12345UL;", "  double acc = 0.0, t0;", "  int b, i, j;"]
    setup, timed, report = [], [], []
    for k, (cname, fn) in enumerate(fns):
        args = casadi_backend.parse_args(fn, struct_sizes)
        real = next(a.ctype for a in args if a.kind != "struct")
        call = []
        for a in args:
            v = f"v{k}_{a.name}"
            if a.kind == "struct":
                lines.append(f"  static {a.ctype} {v};")
                setup.append(f"  {{ {real} *q = ({real} *)&{v}; for (j = 0; j < {a.size}; ++j) "
                             f"q[j] = 1.0 + 0.25 * lcg(&seed); }}")
                call.append(f"&{v}")
            elif a.kind == "array" and a.const:
                lines.append(f"  static {real} {v}[64][{a.size}];")
                setup.append(f"  for (i = 0; i < 64; ++i) for (j = 0; j < {a.size}; ++j) {v}[i][j] = lcg(&seed);")
                call.append(f"{v}[i & 63]")
            elif a.kind == "array":
                lines.append(f"  static {real} {v}[{a.size}];")
                call.append(v)
            else:
                lines.append(f"  {real} {v} = 0.5;")
                call.append(v)
        outs = [a for a in args if a.kind == "array" and not a.const]
        sink = " + ".join(f"(double)v{k}_{a.name}[{a.size - 1}]" for a in outs) or "0.0"
        invoke = f"{cname}({', '.join(call)})"
        body = f"acc += (double){invoke};" if fn.returns != "void" else f"{invoke}; acc += {sink};"
        timed += ["    t0 = now_ns();", f"    for (i = 0; i < {calls}; ++i) {{ {body} }}",
                  f"    t[{k}][b] = (now_ns() - t0) / {calls}.0;"]
        report += [f"  qsort(t[{k}], {batches}, sizeof t[{k}][0], cmp);",
                   f'  printf("{cname} %.3f %.3f %.3f %.17g\\n", t[{k}][{batches // 2}], t[{k}][0], '
                   f"t[{k}][{batches - 1}], acc);"]
    lines += setup + list(extra_setup)
    lines += [f"  for (b = 0; b < {batches}; ++b) {{ /* the functions interleaved, batch by batch */"]
    lines += timed + ["  }"] + report
    lines += ["  return 0;", "}", ""]
    return "\n".join(lines)


def run(model: ModelArtefact, src: Path, work: Path, *, cc: str = "gcc", opt: str = "-O2",
        batches: int = BATCHES, calls: int = CALLS) -> list[Result]:
    """Emit both backends for :func:`underact.bench_functions`, compile against ``src`` (the generated folder), time."""
    c = CNames(model.name)
    lay = read_layout(src, c.prefix)
    fields, sizes = lay.fields, lay.sizes
    fns = bench_functions(model, c)
    work.mkdir(parents=True, exist_ok=True)
    header = f"{c.prefix}_plant.h"
    sym_c = [f'#include "{header}"', ""]
    ca_fns = [casadi_backend.casadi_function(f, fields, sizes) for f in fns]
    ca_code = f'#include "{c.prefix}_real.h"\n' + casadi_backend.generate(ca_fns, real_t=c.real,
                                                                          prefix=f"{c.prefix}_ca_")
    protos: list[str] = []
    wrappers: list[str] = []
    results_ops: dict[tuple[str, str], Any] = {}
    for f, g in zip(fns, ca_fns, strict=True):
        text = render(f, macro_prefix=c.macro, real_t=c.real).replace(f"{f.name}(", f"{f.name}_sympy(", 1)
        sym_c.append(text)
        results_ops[(f.name, "sympy")] = count_ops(text.split("{", 1)[1], literal_macro=f"{c.macro}R")
        wrappers.append(casadi_backend.wrapper(f, g, sizes))
        protos.append(f"int {g.name()}(const {c.real} **arg, {c.real} **res, int *iw, {c.real} *w, int mem);")
        results_ops[(f.name, "casadi")] = count_ops(casadi_backend.function_body(ca_code, g.name()))
    (work / "sympy_funcs.c").write_text("\n".join(sym_c), encoding="utf-8")
    (work / "casadi_funcs.c").write_text(ca_code, encoding="utf-8")
    (work / "casadi_wrappers.c").write_text("\n".join([f'#include "{header}"', "", *protos, "", *wrappers]),
                                            encoding="utf-8")
    pairs = [(f"{f.name}_sympy", f) for f in fns] + [(f"{f.name}_casadi", f) for f in fns]
    (work / "bench_main.c").write_text(bench_sources(pairs, sizes, header=header, batches=batches, calls=calls),
                                       encoding="utf-8")
    exe = compile_c([work / "bench_main.c", work / "sympy_funcs.c", work / "casadi_funcs.c",
                     work / "casadi_wrappers.c", src / f"{c.prefix}_plant.c"], work / "bench",
                    cc=cc, flags=("-std=c99", opt), include=(src,))
    res = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    out = []
    for line in res.stdout.splitlines():
        name, med, lo, hi, _ = line.split()
        base, backend = name.rsplit("_", 1)
        ops = results_ops[(base, backend)]
        out.append(Result(function=base, backend=backend, **Speed.fields(med, lo, hi, ops)))
    return out


def report(results: list[Result], *, cc: str, opt: str) -> tuple[dict[str, Any], str]:
    """JSON document and a Markdown table of a comparison."""
    doc = {"compiler": compiler_version(cc), "flags": f"-std=c99 {opt}", "casadi": version("casadi"),
           "default_backend": DEFAULT_BACKEND, "results": [asdict(r) | {"ops": r.ops} for r in results]}
    rows = ["| function | backend | ops (+ × ÷ calls) | ns/call median [min, max] | vs casadi |",
            "|---|---|---|---|---|"]
    by = {(r.function, r.backend): r for r in results}
    for r in results:
        ca_r = by.get((r.function, "casadi"))
        ratio = f"{r.ns_median / ca_r.ns_median:.2f}" if ca_r else ""
        rows.append(f"| {r.function} | {r.backend} | {r.ops} ({r.add} {r.mul} {r.div} {r.call}) | "
                    f"{r.ns_median:.1f} [{r.ns_min:.1f}, {r.ns_max:.1f}] | {ratio} |")
    md = (f"# Printer comparison\n\n{doc['compiler']}, `{doc['flags']}`, CasADi {doc['casadi']}. "
          f"Default backend: **{DEFAULT_BACKEND}**.\n\n" + "\n".join(rows) + "\n")
    return doc, md


def main(argv: list[str] | None = None) -> int:
    """Run the comparison for a model and write the report."""
    ap = argparse.ArgumentParser(prog="python -m underact.bench.printer_bench", description=__doc__)
    ap.add_argument("model")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--src", type=Path, default=None, help="generated C folder (default <generated>/<model>/c)")
    ap.add_argument("--out", type=Path, default=None, help="default build/<model>")
    ap.add_argument("--cc", default="gcc")
    ap.add_argument("--opt", default="-O2")
    args = ap.parse_args(argv)
    generated = args.generated or project.generated()
    model = load_model(generated / args.model / "model.json")
    out = args.out or project.build() / args.model
    results = run(model, args.src or generated / args.model / "c", out / "printer_bench", cc=args.cc,
                  opt=args.opt)
    doc, md = report(results, cc=args.cc, opt=args.opt)
    golden.write_all_atomic({out / "printer_comparison.json": json.dumps(doc, indent=2, sort_keys=True) + "\n",
                             out / "printer_comparison.md": md})
    sys.stdout.write(md)
    best = {}
    for fn in {r.function for r in results}:
        rs = [r for r in results if r.function == fn]
        best[fn] = min(rs, key=lambda r: r.ns_median).backend
    if any(b != DEFAULT_BACKEND for b in best.values()):
        print(f"note: on this machine the faster backend differs from the default for "
              f"{sorted(k for k, b in best.items() if b != DEFAULT_BACKEND)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
