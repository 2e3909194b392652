"""The alternative backend: the same :class:`~underact.codegen.program.Program` through CasADi's SX and code generator.

Each temporary of the program becomes one SX expression, so CasADi evaluates the same arithmetic as the SymPy
printer's output (same CSE, same unrolled LDLᵀ); what differs is the printing: CasADi's instruction-per-line C
with a work vector and its ``casadi_real`` type. :func:`wrapper` gives a C function with the signature of the
SymPy-printed one, so the two can be called — and timed — the same way.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import sympy as sp

from underact.codegen.errors import UnboundSymbolError, UnsupportedOperationError
from underact.codegen.functions import CFunction

_FUNCS: dict[type, Callable[..., Any]] = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log, sp.Abs: ca.fabs,
    sp.asin: ca.asin, sp.acos: ca.acos, sp.atan: ca.atan, sp.sinh: ca.sinh, sp.cosh: ca.cosh, sp.tanh: ca.tanh,
}


def to_sx(e: sp.Basic, env: Mapping[sp.Symbol, Any], memo: dict[sp.Basic, Any]) -> Any:
    """SymPy expression → SX (or float), over symbols bound in ``env``; shared subtrees translated once."""
    if e in memo:
        return memo[e]
    if isinstance(e, sp.Symbol):
        if e not in env:
            raise UnboundSymbolError("translating to CasADi", [e.name], by="C function")
        out = env[e]
    elif e.is_Number or isinstance(e, sp.NumberSymbol):
        out = float(e)
    elif isinstance(e, sp.Add):
        out = to_sx(e.args[0], env, memo)
        for a in e.args[1:]:
            out = out + to_sx(a, env, memo)
    elif isinstance(e, sp.Mul):
        out = to_sx(e.args[0], env, memo)
        for a in e.args[1:]:
            out = out * to_sx(a, env, memo)
    elif isinstance(e, sp.Pow):
        b, x = to_sx(e.base, env, memo), e.exp
        if x.is_Integer and int(x) == 2:
            out = b * b
        elif x.is_Integer and int(x) == -1:
            out = 1.0 / b
        elif x == sp.Rational(1, 2):
            out = ca.sqrt(b)
        else:
            out = b ** to_sx(x, env, memo)
    elif type(e) in _FUNCS:
        out = _FUNCS[type(e)](*(to_sx(a, env, memo) for a in e.args))
    else:
        raise UnsupportedOperationError(type(e).__name__, [f.__name__ for f in _FUNCS])
    memo[e] = out
    return out


_ARG = re.compile(r"^(?P<const>const\s+)?(?P<type>[\w ]+?)\s*(?P<ptr>\*)?\s*(?P<name>\w+)\s*(\[(?P<n>\d+)\])?$")


@dataclass(frozen=True)
class Arg:
    """One parameter of a C function, parsed: kind is 'struct' (pointer), 'array', or 'scalar'."""

    name: str
    ctype: str
    const: bool
    kind: str
    size: int


def parse_args(fn: CFunction, struct_sizes: Mapping[str, int]) -> list[Arg]:
    """The parameters of ``fn``; struct pointer sizes (number of reals) come from ``struct_sizes``."""
    out = []
    for decl in fn.args:
        m = _ARG.match(decl.strip())
        if m is None:
            raise ValueError(f"cannot parse the C parameter {decl!r}")
        if m["ptr"]:
            out.append(Arg(m["name"], m["type"], bool(m["const"]), "struct", struct_sizes[m["type"]]))
        elif m["n"]:
            out.append(Arg(m["name"], m["type"], bool(m["const"]), "array", int(m["n"])))
        else:
            out.append(Arg(m["name"], m["type"], True, "scalar", 1))
    return out


def casadi_function(fn: CFunction, struct_fields: Mapping[str, list[str]], struct_sizes: Mapping[str, int]) -> Any:
    """The ``ca.Function`` computing ``fn``'s outputs from its inputs (structs as vectors of their fields)."""
    args = parse_args(fn, struct_sizes)
    ins = [a for a in args if a.const]
    outs = [a for a in args if not a.const]
    sx = {a.name: ca.SX.sym(a.name, a.size) for a in ins}
    env: dict[sp.Symbol, Any] = {}
    for s, cname in fn.names:
        if "->" in cname:
            ptr, field = cname.split("->")
            ctype = next(a.ctype for a in ins if a.name == ptr)
            env[s] = sx[ptr][struct_fields[ctype].index(field)]
        elif "[" in cname:
            arr, idx = cname[:-1].split("[")
            env[s] = sx[arr][int(idx)]
        else:
            env[s] = sx[cname]
    memo: dict[sp.Basic, Any] = {}
    for s, e in fn.program.temps:
        env[s] = to_sx(e, env, memo)
    results: dict[str, list[Any]] = {a.name: [ca.SX(0)] * a.size for a in outs}
    scalar_out = None
    for lhs, e in fn.program.outputs:
        v = to_sx(e, env, memo)
        if lhs == "return":
            scalar_out = v
            continue
        arr, idx = lhs[:-1].split("[")
        results[arr][int(idx)] = v
    out_exprs = [ca.vertcat(*results[a.name]) for a in outs]
    out_names = [a.name for a in outs]
    if scalar_out is not None:
        out_exprs.append(ca.SX(scalar_out))
        out_names.append("ret")
    return ca.Function(f"{fn.name}_ca", [sx[a.name] for a in ins], out_exprs, [a.name for a in ins], out_names)


def generate(functions: list[Any], *, real_t: str, prefix: str) -> str:
    """CasADi's C for ``functions`` (one file; internal symbols prefixed)."""
    cg = ca.CodeGenerator(f"{prefix}casadi.c", {"with_header": False, "casadi_real": real_t, "prefix": prefix,
                                                "casadi_int": "int"})
    for f in functions:
        cg.add(f)
    text: str = cg.dump()
    return text


def wrapper(fn: CFunction, f: Any, struct_sizes: Mapping[str, int], *, suffix: str = "_casadi") -> str:
    """A C function with ``fn``'s signature (name + suffix) that calls the CasADi function ``f``.

    Struct arguments are passed as pointers to their first real (the structs are arrays of one real type).
    """
    args = parse_args(fn, struct_sizes)
    ins = [a for a in args if a.const]
    outs = [a for a in args if not a.const]
    real = next(a.ctype for a in args if a.kind != "struct")
    sig = fn.signature().replace(f"{fn.name}(", f"{fn.name}{suffix}(", 1)
    n_res = len(outs) + (1 if fn.returns != "void" else 0)
    lines = [sig, "{",
             f"  const {real} *arg[{max(len(ins), 1)}];", f"  {real} *res[{max(n_res, 1)}];",
             f"  int iw[{max(int(f.sz_iw()), 1)}];", f"  {real} w[{max(int(f.sz_w()), 1)}];"]
    if fn.returns != "void":
        lines.append(f"  {real} ret;")
    for i, a in enumerate(ins):
        ref = f"&{a.name}" if a.kind == "scalar" else (f"(const {real} *){a.name}" if a.kind == "struct"
                                                         else a.name)
        lines.append(f"  arg[{i}] = {ref};")
    for i, a in enumerate(outs):
        lines.append(f"  res[{i}] = {a.name};")
    if fn.returns != "void":
        lines.append(f"  res[{len(outs)}] = &ret;")
    lines.append(f"  {f.name()}(arg, res, iw, w, 0);")
    if fn.returns != "void":
        lines.append("  return ret;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def function_body(code: str, name: str) -> str:
    """The body of the generated ``static int casadi_f<k>`` implementing ``name`` (for counting operations)."""
    m = re.search(r"/\* " + re.escape(name) + r":.*?\*/\s*static int (\w+)\(", code)
    if m is None:
        raise ValueError(f"no CasADi function {name} in the generated code")
    body = braced(code, code.index("{", m.end()))
    if body is None:
        raise ValueError(f"unbalanced braces in the CasADi function {name}")
    return body


def braced(code: str, start: int) -> str | None:
    """The text inside the brace at ``code[start]`` and the one that closes it; None when none does."""
    depth = 0
    for i in range(start, len(code)):
        if code[i] == "{":
            depth += 1
        elif code[i] == "}":
            depth -= 1
            if depth == 0:
                return code[start + 1:i]
    return None
