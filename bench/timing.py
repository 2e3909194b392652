"""Compile, count and time a model's kernel variants: one timing program, interleaved batch by batch.

All C of a model (the generated plant and controller as they are, the SymPy and CasADi baselines and their
wrappers) goes into one timing program (:func:`underact.bench.printer_bench.bench_sources`), one program for callgrind
(a fixed number of calls, instruction counts being noise-free) and one shared library for the check. Operations
are counted from the C text by one rule for all (:func:`underact.codegen.program.count_ops`); the NumPy variant is timed
with ``timeit`` on the lambdified function.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from underact.bench import baselines, printer_bench
from underact.bench.kernels import VARIANTS, Kernel, Kernels, c_name
from underact.bench.samples import sample_values
from underact.codegen import casadi_backend
from underact.codegen.build import compile_c
from underact.codegen.errors import CodegenError
from underact.codegen.functions import CFunction
from underact.codegen.program import OpCount, count_ops

#: Calls per function in the program run under callgrind.
CG_CALLS = 1000


@dataclass(frozen=True)
class Timing(printer_bench.Speed):
    """ns per call of one kernel variant, with its counted operations."""

    kernel: str
    variant: str


@dataclass(frozen=True)
class Built:
    """The compiled timing program, callgrind program and shared library of a model's kernels."""

    exe: Path
    lib: Path
    cg_exe: Path
    cg_calls: int
    ops: dict[tuple[str, str], Any]
    casadi_names: dict[tuple[str, str], str]


def build(ks: Kernels, work: Path, *, cc: str, opt: str, batches: int, calls: int) -> Built:
    """Write the baselines' C and the timing programs; compile them and a shared library."""
    c, src, lay = ks.c, ks.src, ks.layout
    work.mkdir(parents=True, exist_ok=True)
    hdrs = [f'#include "{c.prefix}_plant.h"', f'#include "{c.prefix}_ctrl.h"', ""]
    stock = ["#define _XOPEN_SOURCE 700  /* M_PI, which the stock printer uses */", "#include <math.h>", *hdrs]
    ca_fns: list[Any] = []
    wrappers = list(hdrs)
    ca_names: dict[tuple[str, str], str] = {}
    ops: dict[tuple[str, str], Any] = {}
    underact_text = "".join((src / f"{c.prefix}_{part}.c").read_text(encoding="utf-8") for part in ("plant", "ctrl"))
    for k in ks.kernels:
        text = baselines.stock_c(k, c_name(k, "sympy_cse"))
        stock.append(text)
        ops[(k.key, "sympy_cse")] = count_ops(text.split("{", 1)[1])
        ops[(k.key, "underact")] = underact_ops(underact_text, k, c.prefix, c.macro, c.ctrl_macro)
        fns, wr, names = baselines.casadi_c(k, lay)
        ca_fns += fns
        wrappers.append(wr)
        for v, n in names.items():
            ca_names[(k.key, v)] = n
    ca_code = f'#include "{c.prefix}_real.h"\n' + casadi_backend.generate(ca_fns, real_t=c.real,
                                                                          prefix=f"{c.prefix}_bench_ca_")
    for (key, v), n in ca_names.items():
        ops[(key, v)] = count_ops(casadi_backend.function_body(ca_code, n))
    protos = [f"int {g.name()}(const {c.real} **arg, {c.real} **res, int *iw, {c.real} *w, int mem);"
              for g in ca_fns]
    wrappers[len(hdrs):len(hdrs)] = [*protos, ""]
    (work / "stock_funcs.c").write_text("\n".join(stock), encoding="utf-8")
    (work / "casadi_funcs.c").write_text(ca_code, encoding="utf-8")
    (work / "casadi_wrappers.c").write_text("\n".join(wrappers), encoding="utf-8")
    pairs: list[tuple[str, CFunction]] = []
    extra: list[str] = []
    for v in VARIANTS[:-1]:
        for k in ks.kernels:
            if (k.key, v) in ops:
                pairs.append((c_name(k, v), k.underact))
                extra += [line.replace("{k}", str(len(pairs) - 1)) for line in k.extra_setup]
    for fname, nb, nc in (("bench_main.c", batches, calls), ("bench_cg.c", 1, CG_CALLS)):
        main = printer_bench.bench_sources(pairs, lay.sizes, header=f"{c.prefix}_ctrl.h", batches=nb,
                                           calls=nc, extra_setup=extra)
        main = main.replace(f'#include "{c.prefix}_ctrl.h"', f'#include "{c.prefix}_plant.h"\n'
                            f'#include "{c.prefix}_ctrl.h"', 1)
        (work / fname).write_text(main, encoding="utf-8")
    srcs = [work / "stock_funcs.c", work / "casadi_funcs.c", work / "casadi_wrappers.c",
            src / f"{c.prefix}_plant.c", src / f"{c.prefix}_ctrl.c"]
    flags = ("-std=c99", opt)
    exe = compile_c([work / "bench_main.c", *srcs], work / "bench", cc=cc, flags=flags, include=(src,))
    cg = compile_c([work / "bench_cg.c", *srcs], work / "bench_cg", cc=cc, flags=flags, include=(src,))
    lib = compile_c(srcs, work / "libbench.so", cc=cc, flags=flags, include=(src,), shared=True)
    return Built(exe, lib, cg, CG_CALLS, ops, ca_names)


def instructions(built: Built, ks: Kernels) -> dict[tuple[str, str], float] | None:
    """Instructions per call of each C variant under ``valgrind --tool=callgrind``; None without valgrind.

    Inclusive counts (callees and libm included): a noise-free second measure beside the timings.
    """
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    out = built.cg_exe.parent / "callgrind.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(built.cg_exe)],
                   capture_output=True, check=True)
    ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(out)], capture_output=True, text=True,
                         check=True).stdout
    ir: dict[str, int] = {}
    for line in ann.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*:(\w+)\s", line)
        if m:
            ir[m.group(2)] = int(m.group(1).replace(",", ""))
    return {(k.key, v): ir[c_name(k, v)] / built.cg_calls for k in ks.kernels for v in VARIANTS
            if c_name(k, v) in ir}


_FOR = re.compile(r"\bfor\s*\(\s*(\w+)\s*=\s*0\s*;\s*\1\s*<\s*(\d+)\s*;\s*\+\+\1\s*\)\s*")


def expand_loops(body: str) -> str:
    """``body`` with every loop ``for (i = 0; i < N; ++i) S`` of a literal bound written out N times.

    S is a braced block or one statement; nested loops are expanded from the inside out. For counting only.
    """
    while True:
        matches = list(_FOR.finditer(body))
        if not matches:
            return body
        m = matches[-1]  # the innermost-last loop has no loop after it
        start = m.end()
        if body[start] == "{":
            depth = 0
            for end in range(start, len(body)):
                depth += {"{": 1, "}": -1}.get(body[end], 0)
                if depth == 0:
                    break
            stmt = body[start + 1:end]
            end += 1
        else:
            end = body.index(";", start) + 1
            stmt = body[start:end]
        body = body[:m.start()] + " ".join([stmt] * int(m.group(2))) + body[end:]


def _function_body(text: str, name: str) -> str:
    m = re.search(rf"^[\w ]*\b{re.escape(name)}\([^;{{]*\)\s*\{{", text, flags=re.M)
    if m is None:
        raise CodegenError(f"no definition of {name} in the generated C")
    body = casadi_backend.braced(text, m.end() - 1)
    if body is None:
        raise CodegenError(f"unbalanced braces in {name}")
    return body


def underact_ops(text: str, k: Kernel, prefix: str, macro: str, ctrl_macro: str) -> OpCount:
    """Operations in the text of underact's function (or of ``k.ops_of``), helpers of the same file included.

    Each call of a function of the same prefix is replaced by that function's count (a helper called twice counts
    twice); a loop counts once, or once per iteration with ``k.ops_loops``.
    """
    lit = f"{ctrl_macro}R" if any("_ctrl_real_t" in a for a in k.underact.args) else f"{macro}R"

    def ops(name: str, depth: int) -> OpCount:
        if depth > 8:
            raise CodegenError(f"call chain through {name} is deeper than 8")
        body = _function_body(text, name)
        if k.ops_loops:
            body = expand_loops(body)
        own = count_ops(body, literal_macro=lit)
        subs = [ops(n, depth + 1) for n in re.findall(rf"\b({prefix}_\w+)\s*\(", body)]
        return OpCount(own.add + sum(o.add for o in subs), own.mul + sum(o.mul for o in subs),
                       own.div + sum(o.div for o in subs), own.call - len(subs) + sum(o.call for o in subs),
                       own.assignments + sum(o.assignments for o in subs))

    parts = [ops(n, 0) for n in (k.ops_of or (k.underact.name,))]
    a, m, d, cl = k.ops_extra
    return OpCount(a + sum(o.add for o in parts), m + sum(o.mul for o in parts), d + sum(o.div for o in parts),
                   cl + sum(o.call for o in parts), sum(o.assignments for o in parts))


def run(built: Built, ks: Kernels, *, repeats: int, number: int) -> list[Timing]:
    """Run the timing program and time the NumPy variants."""
    res = subprocess.run([str(built.exe)], capture_output=True, text=True, check=True)
    by_name = {c_name(k, v): (k.key, v) for k in ks.kernels for v in VARIANTS}
    out = []
    for line in res.stdout.splitlines():
        name, med, lo, hi, _ = line.split()
        key, v = by_name[name]
        out.append(Timing(kernel=key, variant=v, **printer_bench.Speed.fields(med, lo, hi, built.ops[(key, v)])))
    vals = sample_values(ks, seed=7)[0]
    for k in ks.kernels:
        nmed, nlo, nhi = baselines.time_numpy(k, vals, repeats=repeats, number=number)
        o = count_ops(baselines.numpy_source(k))
        out.append(Timing(kernel=k.key, variant="numpy", **printer_bench.Speed.fields(nmed, nlo, nhi, o)))
    return out
