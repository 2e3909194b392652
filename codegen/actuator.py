"""The servo-actuated plant: the reduced model with some coordinates driven by position servos (derive.spec).

Each actuator (model.json ``actuators``) drives a position coordinate x_k of the reduced state towards its set
point r_k as a second-order lag, ẍ_k = ω_n² (r_k − x_k) − 2 ζ ω_n ẋ_k, and supplies the model input u_k it takes.
With M_c ẍ_c = B_c u + r₀(x) (r₀ = Q_c − C_c ẋ_c − F_gc) and u_k acting on x_k's row alone (derive checks it),
the other coordinates F follow from M_FF ẍ_F = r₀_F − M_FS ẍ_S (S the servoed ones; an unrolled LDLᵀ), and the
inputs from their rows: u_k = (M_c[k, :] ẍ_c − r₀_k)/B_c[k, k]. The set point moves towards the command at most
``rate_limit`` per second and stays within ``stroke`` of the operating point.

:func:`functions` returns the plant functions (printed programs, and two hand-written bodies with loops and
clipping); :func:`parameters` the actuator parameters that the plant's parameter struct carries beside the
model's (``p->servo_wn``, …), in the order of the declarations.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import sympy as sp

from underact.codegen.artefacts import ModelArtefact, ParameterInfo
from underact.codegen.errors import ArtefactError
from underact.codegen.functions import CFunction, Names
from underact.codegen.plant_base import CNames, simplify_pivot
from underact.codegen.printer import RealCPrinter
from underact.codegen.program import Builder, Program, cse_program
from underact.derive import spec_json
from underact.derive.serialise import load_expr
from underact.derive.spec import ServoActuator


@dataclass(frozen=True)
class Servoed:
    """The actuators of a model with their positions in the reduced state and the input vector."""

    actuators: tuple[ServoActuator, ...]
    rows: tuple[int, ...]  # index of each servoed coordinate in x_c
    inputs: tuple[int, ...]  # index of each supplied input in u
    centers: tuple[sp.Expr, ...]  # the operating value of each servoed coordinate (an expression of parameters)


def servoed(model: ModelArtefact) -> Servoed:
    """The model's actuators, checked against the artefact (every input must be supplied by one)."""
    acts = spec_json.read_actuators(model.doc, {s.name: s for s in (*model.x, *model.xd)})
    if not acts:
        raise ArtefactError(f"model {model.name!r} declares no actuator; declare derive.spec.ServoActuator(...) in its "
                            "model file and run `underact derive`")
    rows = tuple(model.x.index(a.coordinate) for a in acts)
    ins = tuple(model.u.index(a.input) for a in acts)
    free = [s.name for i, s in enumerate(model.u) if i not in ins]
    if free:
        raise ArtefactError(f"model {model.name!r}: inputs {', '.join(free)} are supplied by no actuator; the actuated "
                            "plant computes every input from its servo, so declare an actuator for each")
    lin = model.doc.get("linearisation")
    x_eq = sp.Matrix(load_expr(lin["x_eq"])) if lin is not None else sp.zeros(len(model.x) + len(model.xd), 1)
    return Servoed(acts, rows, ins, tuple(sp.sympify(x_eq[i]) for i in rows))


def parameters(model: ModelArtefact) -> tuple[ParameterInfo, ...]:
    """The actuators' parameters (``load_model`` appends them to the model's: the plant's struct carries them)."""
    out = []
    for a in servoed(model).actuators:
        for p in a.parameters:
            v = sp.sympify(p.value)
            out.append(ParameterInfo(name=p.symbol.name, symbol=p.symbol, value=v, numeric=float(v), unit=p.unit,
                                     meaning=p.meaning))
    return tuple(out)


def _symbols(s: Servoed) -> tuple[list[sp.Symbol], list[sp.Symbol]]:
    """Set points r_k and servo accelerations a_k, one per actuator."""
    r = [sp.Symbol(f"servo_r{k}", real=True) for k in range(len(s.actuators))]
    a = [sp.Symbol(f"servo_a{k}", real=True) for k in range(len(s.actuators))]
    return r, a


def _names(model: ModelArtefact, s: Servoed) -> Names:
    n = len(model.x)
    params = {p.symbol for p in model.parameters} | {p.symbol for a in s.actuators for p in a.parameters}
    return Names().fields("p", sorted(params, key=lambda x: x.name)).array("x", model.x).array("x", model.xd, n)


def _servo_law(model: ModelArtefact, s: Servoed, r: list[sp.Symbol]) -> list[sp.Expr]:
    out = []
    for k, (a, i) in enumerate(zip(s.actuators, s.rows, strict=True)):
        wn, zeta = a.natural_frequency.symbol, a.damping.symbol
        out.append(wn * wn * (r[k] - model.x[i]) - 2 * zeta * wn * model.xd[i])
    return out


def _accelerations(model: ModelArtefact, s: Servoed, b: Builder, acc: list[sp.Expr]) -> list[sp.Expr]:
    """ẍ_c with the servoed rows given (``acc``) and the others solved from M_FF ẍ_F = r₀_F − M_FS ẍ_S."""
    n = len(model.x)
    xdv = sp.Matrix(model.xd)
    r0 = model.matrix("Q_c") - model.matrix("C_c") * xdv - model.matrix("F_gc")
    M = model.matrix("M_c")
    free = [i for i in range(n) if i not in s.rows]
    xdd: list[sp.Expr] = [sp.Integer(0)] * n
    for k, i in enumerate(s.rows):
        xdd[i] = acc[k]
    if free:
        rhs = sp.Matrix([r0[i] - sum((M[i, j] * acc[k] for k, j in enumerate(s.rows)), sp.Integer(0)) for i in free])
        Mff = M.extract(free, free)
        Mc, rr = b.cse_matrices([Mff, rhs])
        sol = b.solve_ldlt(b.named(Mc, "mc"), b.named(rr, "rc"), "s", simplify=simplify_pivot)
        for k, i in enumerate(free):
            xdd[i] = sol[k]
    return xdd


def _inputs(model: ModelArtefact, s: Servoed, xdd: list[sp.Expr]) -> list[sp.Expr]:
    """u_k = (M_c[k, :] ẍ_c − r₀_k)/B_c[k, k] for each servoed row k."""
    xdv = sp.Matrix(model.xd)
    r0 = model.matrix("Q_c") - model.matrix("C_c") * xdv - model.matrix("F_gc")
    M, B = model.matrix("M_c"), model.matrix("B_c")
    u: list[sp.Expr] = [sp.Integer(0)] * len(model.u)
    for i, j in zip(s.rows, s.inputs, strict=True):
        u[j] = sp.expand((sum((M[i, c] * xdd[c] for c in range(len(model.x))), sp.Integer(0)) - r0[i]) / B[i, j])
    return u


def _without_stale_comments(prog: Program) -> Program:
    """The solve's comments are left over when none of its temporaries is needed (a diagonal M_c)."""
    return prog if prog.temps else dataclasses.replace(prog, comments=())


def _body(name: str, args: tuple[str, ...], doc: str, body: str, names: Names) -> CFunction:
    return CFunction(name=name, args=args, doc=doc, program=Program((), ()), names=names.table(), body=body)


def functions(model: ModelArtefact, spec: Any, c: CNames) -> list[CFunction]:
    """The servo-actuated plant's functions: servo law, computed inputs, right-hand side, set point, RK4 step.

    ``spec`` (codegen.spec.CodegenSpec) is not needed beyond model.json, which holds the actuators.
    """
    del spec
    s = servoed(model)
    na, nx, nu = len(s.actuators), len(model.x) + len(model.xd), len(model.u)
    rt, P = c.real, c.prefix
    pa = f"const {c.params} *p"
    r, a = _symbols(s)
    names = _names(model, s)
    law = _servo_law(model, s, r)
    accel = CFunction(
        name=f"{P}_servo_accel", args=(pa, f"const {rt} x[{nx}]", f"const {rt} r[{na}]", f"{rt} a[{na}]"),
        doc="Accelerations of the servoed coordinates (" + ", ".join(m.coordinate.name for m in s.actuators)
            + ") at state x and set points r: a = wn^2 (r - x_k) - 2 zeta wn x_k'.",
        program=cse_program([(f"a[{k}]", e) for k, e in enumerate(law)], reserved=names.symbols),
        names=_names(model, s).array("r", r).table())
    b = Builder(reserved=names.symbols | set(a))
    xdd = _accelerations(model, s, b, list(a))
    u = _inputs(model, s, xdd)
    inputs = CFunction(
        name=f"{P}_actuator_inputs", args=(pa, f"const {rt} x[{nx}]", f"const {rt} a[{na}]", f"{rt} u[{nu}]"),
        doc="The inputs the actuators exert (" + ", ".join(m.input.name for m in s.actuators) + ") at state x "
            "when the servoed coordinates accelerate by a:\nthe servoed rows of the equations of motion solved for "
            "the inputs.",
        program=_without_stale_comments(b.program([(f"u[{j}]", e) for j, e in enumerate(u)])),
        names=_names(model, s).array("a", a).table())
    b2 = Builder(reserved=names.symbols | set(r))
    acc_r = [b2.let(e) for e in law]
    xdd_r = _accelerations(model, s, b2, acc_r)
    kin = model.matrix("x_kinematics") if "x_kinematics" in model.doc else sp.Matrix(model.xd)
    rhs = CFunction(
        name=f"{P}_actuated_rhs", args=(pa, f"const {rt} x[{nx}]", f"const {rt} r[{na}]", f"{rt} xdot[{nx}]"),
        doc="x' of the servo-actuated plant at state x = [x_c; x_c'] and servo set points r.",
        program=b2.program([(f"xdot[{i}]", e) for i, e in enumerate([*kin, *xdd_r])]),
        names=_names(model, s).array("r", r).table())
    return [accel, inputs, rhs, *_hand_written(model, s, c)]


def _hand_written(model: ModelArtefact, s: Servoed, c: CNames) -> list[CFunction]:
    na, nx = len(s.actuators), len(model.x) + len(model.xd)
    rt, P, R = c.real, c.prefix, f"{c.macro}R"
    pa = f"const {c.params} *p"
    printer = RealCPrinter(names={sym: f"p->{sym.name}" for sym in model.parameter_symbols}, macro_prefix=c.macro)
    lines = [f"  {rt} lo, hi, d, dmax;"]
    for k, (a, center) in enumerate(zip(s.actuators, s.centers, strict=True)):
        ctr, st, rate = printer.doprint(center), f"p->{a.stroke.symbol.name}", f"p->{a.rate_limit.symbol.name}"
        lines += [f"  /* {a.coordinate.name}: within {st} of {ctr}, at most {rate} per second */",
                  f"  lo = {ctr} - {st};", f"  hi = {ctr} + {st};", f"  dmax = {rate} * h;",
                  f"  d = cmd[{k}];", "  if (d < lo) d = lo;", "  if (d > hi) d = hi;", f"  d -= r[{k}];",
                  "  if (d > dmax) d = dmax;", "  if (d < -dmax) d = -dmax;", f"  r_next[{k}] = r[{k}] + d;"]
    advance = _body(
        f"{P}_servo_advance", (pa, f"const {rt} r[{na}]", f"const {rt} cmd[{na}]", f"{rt} h", f"{rt} r_next[{na}]"),
        "The servo set points after h: from r towards the commands cmd, clipped to the stroke, at most the rate\n"
        "limit times h (r_next may be r).", "\n".join(lines), Names())
    step = _body(
        f"{P}_actuated_step", (pa, f"{rt} x[{nx}]", f"const {rt} r0[{na}]", f"const {rt} r1[{na}]", f"{rt} h"),
        "One classical Runge-Kutta step of length h of the servo-actuated plant, in place, the set points moving\n"
        "linearly from r0 to r1 over the step.",
        "\n".join([
            f"  {rt} k1[{nx}], k2[{nx}], k3[{nx}], k4[{nx}], z[{nx}], rm[{na}];",
            "  int i;",
            f"  for (i = 0; i < {na}; ++i) rm[i] = {R}(0.5) * (r0[i] + r1[i]);",
            f"  {P}_actuated_rhs(p, x, r0, k1);",
            f"  for (i = 0; i < {nx}; ++i) z[i] = x[i] + {R}(0.5) * h * k1[i];",
            f"  {P}_actuated_rhs(p, z, rm, k2);",
            f"  for (i = 0; i < {nx}; ++i) z[i] = x[i] + {R}(0.5) * h * k2[i];",
            f"  {P}_actuated_rhs(p, z, rm, k3);",
            f"  for (i = 0; i < {nx}; ++i) z[i] = x[i] + h * k3[i];",
            f"  {P}_actuated_rhs(p, z, r1, k4);",
            f"  for (i = 0; i < {nx}; ++i) x[i] += h / {R}(6.0) * (k1[i] + {R}(2.0) * k2[i] + {R}(2.0) * k3[i] "
            "+ k4[i]);"]), Names())
    return [advance, step]
