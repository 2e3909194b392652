"""The baselines' code for a kernel: SymPy cse + the stock C99 printer, CasADi's code generator, NumPy lambdify.

Each C baseline is a function with underact's signature (``<name>_sympy_cse``, ``<name>_casadi``,
``<name>_casadi_program``) so that the timing program and the check call every variant the same way. A controller
step reads its state through ``st`` and writes the advanced state back (the explicit outputs ``st->…``).
"""

from __future__ import annotations

import inspect
import re
import timeit
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import casadi as ca
import sympy as sp
from sympy.printing.c import C99CodePrinter

from underact.bench.capi import Layout
from underact.bench.kernels import Kernel
from underact.codegen import casadi_backend
from underact.codegen.functions import CFunction
from underact.codegen.program import Program


def _arg_name(decl: str) -> str:
    return decl.replace("[", " [").split()[-2 if "[" in decl else -1].lstrip("*")


def _mentions(line: str, name: str) -> bool:
    return re.search(rf"\b{re.escape(name)}\b", line) is not None


def _real(fn: CFunction) -> str:
    """The real type of ``fn``'s array and scalar arguments."""
    for a in fn.args:
        if "*" not in a:
            words = a.replace("[", " [").split()
            return words[1] if words[0] == "const" else words[0]
    raise ValueError(f"{fn.name} has no array or scalar argument")


def stock_c(k: Kernel, name: str) -> str:
    """``sympy.cse`` + the stock ``C99CodePrinter``: locals for the inputs, the temporaries, the outputs."""
    pr = C99CodePrinter()
    exprs = [e for _, e in k.explicit]
    used = set().union(*(e.free_symbols for e in exprs))
    # A symbol named like an argument (a coordinate called x) gets a local of another name.
    argn = {_arg_name(a) for a in k.underact.args}
    local = {s: s if s.name not in argn else sp.Symbol(f"{s.name}_in", real=True) for s in used}
    exprs = [e.xreplace(local) for e in exprs]
    taken = {s.name for s in local.values()} | argn
    syms = (sp.Symbol(f"c{i}") for i in range(10**6) if f"c{i}" not in taken)
    repl, red = sp.cse(exprs, symbols=syms, order="canonical")
    real = _real(k.underact)
    lines = [k.underact.signature().replace(f"{k.underact.name}(", f"{name}(", 1).replace("static ", ""), "{"]
    for s, cexpr in k.names:
        if s in used and local[s].name != cexpr:
            lines.append(f"  const {real} {local[s].name} = {cexpr};")
    for s, e in repl:
        lines.append(f"  const {real} {s.name} = {pr.doprint(e)};")
    for (lhs, _), e in zip(k.explicit, red, strict=True):
        lines.append(f"  return {pr.doprint(e)};" if lhs == "return" else f"  {lhs} = {pr.doprint(e)};")
    args = [a for a in (_arg_name(x) for x in k.underact.args)
            if not any(_mentions(line, a) for line in lines[2:])]
    lines[2:2] = [f"  (void){a};" for a in args]
    if k.underact.returns != "void" and all(lhs != "return" for lhs, _ in k.explicit):
        lines.append("  return 0;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _state_outputs(k: Kernel) -> list[str]:
    return [lhs for lhs, _ in k.explicit if lhs.startswith("st->")]


def explicit_cfunction(k: Kernel) -> CFunction:
    """``k``'s explicit expressions as a program without temporaries (CasADi shares subtrees itself).

    A controller step reads its state through a const pointer and writes the advanced state to ``st_next``.
    """
    args = k.underact.args
    nst = len(_state_outputs(k))
    if nst:
        args = tuple(("const " + a) if a.rstrip().endswith("*st") else a for a in args)
        args = (*args, f"{_real(k.underact)} st_next[{nst}]")
    outs = []
    j = 0
    for lhs, e in k.explicit:
        if lhs.startswith("st->"):
            outs.append((f"st_next[{j}]", e))
            j += 1
        else:
            outs.append((lhs, e))
    return CFunction(name=k.underact.name + "_explicit", args=args, doc="", program=Program((), tuple(outs)),
                     names=k.names, returns="void")


@contextmanager
def _casadi_min_max() -> Iterator[None]:
    """Min and Max (a clipped command) translated to CasADi's fmin and fmax while the block runs."""
    funcs = casadi_backend._FUNCS
    new = {t: op for t, op in ((sp.Min, ca.fmin), (sp.Max, ca.fmax)) if t not in funcs}
    funcs.update(new)
    try:
        yield
    finally:
        for t in new:
            del funcs[t]


def casadi_c(k: Kernel, lay: Layout) -> tuple[list[Any], str, dict[str, str]]:
    """CasADi functions, their wrappers with underact's signature, and the CasADi name of each variant."""
    fns: list[Any] = []
    wrappers: list[str] = []
    names: dict[str, str] = {}
    ef = explicit_cfunction(k)
    with _casadi_min_max():
        g = casadi_backend.casadi_function(ef, lay.fields, lay.sizes)
    fns.append(g)
    names["casadi"] = g.name()
    st = _state_outputs(k)
    if st:
        wrappers.append("static " + casadi_backend.wrapper(ef, g, lay.sizes, suffix="_casadi"))
        sig = k.underact.signature().replace(f"{k.underact.name}(", f"{k.underact.name}_casadi(", 1)
        call = ", ".join([_arg_name(a) for a in k.underact.args] + ["sn"])
        body = [sig, "{", f"  {_real(k.underact)} sn[{len(st)}];", f"  {ef.name}_casadi({call});"]
        body += [f"  {lhs} = sn[{j}];" for j, lhs in enumerate(st)]
        body += ["  return 0;" if k.underact.returns != "void" else "", "}", ""]
        wrappers.append("\n".join(line for line in body if line))
    else:
        wrappers.append(casadi_backend.wrapper(ef, g, lay.sizes, suffix="_casadi")
                        .replace(f"{ef.name}_casadi(", f"{k.underact.name}_casadi(", 1))
    if k.program is not None:
        gp = casadi_backend.casadi_function(k.program, lay.fields, lay.sizes)
        fns.append(gp)
        names["casadi_program"] = gp.name()
        wrappers.append(casadi_backend.wrapper(k.program, gp, lay.sizes, suffix="_casadi_program"))
    return fns, "\n".join(wrappers), names


def numpy_function(k: Kernel) -> Callable[..., Any]:
    """The explicit outputs lambdified over the bound symbols (in the names table's order)."""
    return sp.lambdify([s for s, _ in k.names], [e for _, e in k.explicit], modules="numpy", cse=True)


def numpy_source(k: Kernel) -> str:
    """The body of the lambdified function (for counting its operations)."""
    return inspect.getsource(numpy_function(k)).split(":", 1)[1].replace("**", "*")


def time_numpy(k: Kernel, values: dict[str, float], *, repeats: int, number: int) -> tuple[float, float, float]:
    """(median, min, max) ns per call of the lambdified function with Python floats."""
    f = numpy_function(k)
    args = [values[c] for _, c in k.names]
    ts = sorted(t / number * 1e9 for t in timeit.repeat(lambda: f(*args), repeat=repeats, number=number))
    return ts[len(ts) // 2], ts[0], ts[-1]
