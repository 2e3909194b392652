"""The LQ servo controller of seed 001 §3.4 and §4: reference, outputs and the gain tables of design.json.

Law 44 (u = −K_F x − K_I w + u_g) is a short loop in the template over runtime gains. Printed here, in the
controller's real type: the reference x_d(t) = [r(t); ṙ(t)] of §4.1, the outputs y(x) of eq. 38, and law 46
(u = −K_F (x − x_d) − K_I w + u_g, with the K_I that the printed eq. 46 drops) with the integrand r − y of eq. 39
as straight-line code over the runtime gains, whose reference sines and cosines are inputs (:class:`ReferenceTrig`)
so that the stateful step can advance them instead of calling sin and cos (ctrl.c.in).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from underact.base import text
from underact.codegen.artefacts import DesignArtefact, ModelArtefact
from underact.codegen.errors import ArtefactError
from underact.codegen.functions import CFunction, Names, outputs
from underact.codegen.kinds import feedforward
from underact.codegen.plant import CNames
from underact.codegen.printer import real_literal
from underact.codegen.program import cse_program
from underact.codegen.spec import CodegenSpec


def reference(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> CFunction:
    """x_d(t) = [r(t); ṙ(t)] over the control variables."""
    n = len(model.x)
    names = Names().fields("cfg", [s for s, *_ in spec.reference_parameters]).scalar(spec.time, "t")
    r = spec.reference
    rdot = r.diff(spec.time)
    prog = cse_program(outputs("xd", list(r)) + outputs("xd", list(rdot), n), reserved=names.symbols)
    return CFunction(
        name=f"{c.prefix}_ctrl_reference",
        args=(f"const {c.prefix}_ctrl_config_t *cfg", f"{c.ctrl_real} t", f"{c.ctrl_real} xd[{n + len(model.xd)}]"),
        doc="The desired state x_d = [r(t); r'(t)] of seed 001 eq. 46, with r(t) of §4.1.",
        program=prog, names=names.table(),
    )


def output_map(model: ModelArtefact, c: CNames) -> CFunction:
    """y(x) of eq. 38 (the model's outputs, which may use the state only)."""
    n = len(model.x)
    names = Names().array("x", model.x).array("x", model.xd, n)
    ys = [e for _, e in model.outputs]
    unbound = sorted({s.name for e in ys for s in e.free_symbols} - {s.name for s in names.symbols})
    if unbound:
        raise ArtefactError(f"the outputs use {', '.join(unbound)}; the controller only sees the state x, so an "
                            "output must be an expression of x_c and x_c'")
    prog = cse_program(outputs("y", ys), reserved=names.symbols)
    return CFunction(
        name=f"{c.prefix}_ctrl_outputs",
        args=(f"const {c.ctrl_real} x[{n + len(model.xd)}]", f"{c.ctrl_real} y[{len(ys)}]"),
        doc="Servo outputs y = C x (seed 001 eq. 38): " + ", ".join(k for k, _ in model.outputs) + ".",
        program=prog, names=names.table(),
    )


def integrator_symbols(ny: int) -> sp.Matrix:
    """The servo integrator states w (eq. 39) as the law's symbols."""
    return sp.Matrix([sp.Symbol(f"w_{j}", real=True) for j in range(ny)])


def servo_symbols(model: ModelArtefact, spec: CodegenSpec, *, w_c: str = "w") -> tuple[Names, sp.Matrix, sp.Matrix]:
    """Names of the law's inputs (runtime gains of the config), u of eq. 46 and r(t) − y(x) of eq. 39.

    ``w_c`` is the C array that holds the integrators (:func:`integrator_symbols`).
    """
    nu, nx, ny = len(model.u), 2 * len(model.x), len(model.outputs)
    xs = list(model.x) + list(model.xd)
    KF = sp.Matrix(nu, nx, lambda i, j: sp.Symbol(f"K_F_{i}_{j}", real=True))
    KI = sp.Matrix(nu, ny, lambda i, j: sp.Symbol(f"K_I_{i}_{j}", real=True))
    ug = sp.Matrix([sp.Symbol(f"u_g_{i}", real=True) for i in range(nu)])
    w = integrator_symbols(ny)
    t = spec.time
    xd = sp.Matrix(list(spec.reference) + list(spec.reference.diff(t)))
    ys = sp.Matrix([e for _, e in model.outputs])
    r = ys.subs(dict(zip(xs, xd, strict=True)), simultaneous=True)
    names = Names().array("x", model.x).array("x", model.xd, len(model.x)).array(w_c, list(w)).scalar(t, "t")
    names.fields("cfg", [s for s, *_ in spec.reference_parameters])
    for i in range(nu):
        names.scalar(ug[i], f"cfg->u_g[{i}]")
        for j in range(nx):
            names.scalar(KF[i, j], f"cfg->K_F[{i}][{j}]")
        for j in range(ny):
            names.scalar(KI[i, j], f"cfg->K_I[{i}][{j}]")
    return names, ug - KF * (sp.Matrix(xs) - xd) - KI * w, r - ys


@dataclass(frozen=True)
class ReferenceTrig:
    """The sines and cosines of the servo law whose argument is a function of time alone (the reference's phases).

    ``angles`` are the distinct arguments θ_i(t), in SymPy's canonical order; ``symbols`` are S_0, C_0, S_1, …
    (bound to the C array ``sc``: ``sc[2i] = sin θ_i``, ``sc[2i + 1] = cos θ_i``); :meth:`substitute` puts them
    in place of the calls. The controller keeps the last values in its state and advances them by the angle
    addition formula (``<p>_ctrl_ref_advance`` in ctrl.c.in) instead of calling sin and cos every sample.
    """

    angles: tuple[sp.Expr, ...]
    symbols: tuple[sp.Symbol, ...]

    @property
    def size(self) -> int:
        """The number of angles (at least one C array slot is always declared)."""
        return len(self.angles)

    def substitute(self, m: sp.Matrix) -> sp.Matrix:
        """``m`` with sin θ_i, cos θ_i replaced by the symbols."""
        rep: dict[sp.Basic, sp.Basic] = {}
        for i, a in enumerate(self.angles):
            rep[sp.sin(a)] = self.symbols[2 * i]
            rep[sp.cos(a)] = self.symbols[2 * i + 1]
        return m.xreplace(rep)


def reference_trig(model: ModelArtefact, spec: CodegenSpec) -> ReferenceTrig:
    """The time-only trigonometric arguments of the law and the integrand (see :class:`ReferenceTrig`).

    With law 46+FF, also the angle of its Fourier series (:func:`feedforward_angle`), when that is a new one.
    """
    _, u, wdot = servo_symbols(model, spec)
    base = _time_only_trig(spec, u, wdot)
    if not feedforward.requested(model):
        return base
    return _time_only_trig(spec, u, wdot, extra=feedforward_angle(spec, base))


def feedforward_angle(spec: CodegenSpec, base: ReferenceTrig) -> sp.Expr:
    """The angle θ(t) whose harmonics are law 46+FF's Fourier series.

    The reference's own angle when it has exactly one, c·t (then x_d and u_ff stay in phase with the reference,
    and the controller advances no further angle); otherwise a new angle ff_omega·t (a config field).
    """
    t = spec.time
    if len(base.angles) == 1:
        a = sp.expand(base.angles[0])
        if a.is_polynomial(t) and sp.Poly(a, t).degree() == 1 and a.subs(t, 0) == 0:
            return base.angles[0]
    return feedforward.FF_OMEGA * t


def feedforward_omega_field(model: ModelArtefact, spec: CodegenSpec) -> bool:
    """Whether law 46+FF's angle is a new one, ff_omega·t (the config then has the field ff_omega)."""
    if not feedforward.requested(model):
        return False
    _, u, wdot = servo_symbols(model, spec)
    return feedforward_angle(spec, _time_only_trig(spec, u, wdot)) == feedforward.FF_OMEGA * spec.time


def _time_only_trig(spec: CodegenSpec, u: sp.Matrix, wdot: sp.Matrix, *, extra: sp.Expr | None = None) -> ReferenceTrig:
    t = spec.time
    allowed = {t} | {s for s, *_ in spec.reference_parameters}
    found: set[sp.Expr] = {extra} if extra is not None else set()
    for e in list(u) + list(wdot):
        for f in e.atoms(sp.sin, sp.cos):
            arg = f.args[0]
            if t in arg.free_symbols and arg.free_symbols <= allowed:
                found.add(arg)
    angles = tuple(sorted(found, key=sp.default_sort_key))
    syms = tuple(sp.Symbol(f"ref_{k}{i}", real=True) for i in range(len(angles)) for k in ("sin", "cos"))
    return ReferenceTrig(angles, syms)


def servo_laws(model: ModelArtefact, spec: CodegenSpec, c: CNames) -> list[CFunction]:
    """Law 46 and the integrand printed as straight-line code over the config's runtime gains (static helpers).

    The reference's sines and cosines are inputs ``sc`` of these functions (:class:`ReferenceTrig`):
    ``<p>_ctrl_ref_angles`` prints the angles θ_i(t), ``<p>_ctrl_ref_trig`` their sines and cosines by direct
    calls (for the pure ``<p>_ctrl_law`` and ``<p>_ctrl_integrand``); ``<p>_ctrl_step46_sc``: u = u_g − K_F (x −
    x_d(t)) − K_I w (eq. 46 with K_I) and w' = r(t) − y(x) (eq. 39) together; ``<p>_ctrl_integrand_sc``: w'
    alone (for law 44). Printing (rather than a loop over x − x_d) drops the entries
    of x_d(t) that are identically zero and the loop and branch overhead.
    """
    names, u, wdot = servo_symbols(model, spec)
    ff = feedforward_omega_field(model, spec)
    trig = reference_trig(model, spec)
    u, wdot = trig.substitute(u), trig.substitute(wdot)
    names.array("sc", list(trig.symbols))
    nx, nu, ny = 2 * len(model.x), len(model.u), len(model.outputs)
    nsc = max(2 * trig.size, 1)
    rt = c.ctrl_real
    cfg, t_arg, sc_arg = f"const {c.prefix}_ctrl_config_t *cfg", f"{rt} t", f"const {rt} sc[{nsc}]"
    x_arg, w_arg = f"const {rt} x[{nx}]", f"const {rt} w[{ny}]"
    tn = Names().fields("cfg", [s for s, *_ in spec.reference_parameters]).scalar(spec.time, "t")
    if ff:
        tn.fields("cfg", [feedforward.FF_OMEGA])
    angles = CFunction(
        name=f"{c.prefix}_ctrl_ref_angles", args=(cfg, t_arg, f"{rt} th[{max(trig.size, 1)}]"), static=True,
        names=tn.table(), doc="The arguments th_i(t) of the reference's sines and cosines.",
        program=cse_program(outputs("th", list(trig.angles)), reserved=tn.symbols),
    )
    direct = [e for a in trig.angles for e in (sp.sin(a), sp.cos(a))]
    sincos = CFunction(
        name=f"{c.prefix}_ctrl_ref_trig", args=(cfg, t_arg, f"{rt} sc[{nsc}]"), static=True, names=tn.table(),
        doc="sc = [sin th_0, cos th_0, ...] of the reference's angles at t, by direct calls.",
        program=cse_program(outputs("sc", direct), reserved=tn.symbols),
    )
    step = CFunction(
        name=f"{c.prefix}_ctrl_step46_sc", args=(cfg, t_arg, sc_arg, x_arg, w_arg, f"{rt} u[{nu}]", f"{rt} wdot[{ny}]"),
        static=True, names=names.table(),
        doc="u = u_g - K_F (x - x_d(t)) - K_I w (seed 001 eq. 46 with K_I) and the integrand w' = r(t) - y(x) of\n"
            "eq. 39, sharing x_d(t); printed over the runtime gains; sc: the reference's sines and cosines at t.",
        program=cse_program(outputs("u", list(u)) + outputs("wdot", list(wdot)), reserved=names.symbols),
    )
    integrand = CFunction(
        name=f"{c.prefix}_ctrl_integrand_sc", args=(cfg, t_arg, sc_arg, x_arg, f"{rt} wdot[{ny}]"), static=True,
        names=names.table(), doc="The integrand w' = r(t) - y(x) of eq. 39.",
        program=cse_program(outputs("wdot", list(wdot)), reserved=names.symbols),
    )
    return [angles, sincos, step, integrand]


def lit(c: CNames, v: float) -> str:
    """A controller-real literal of v (negative sign outside the macro)."""
    v = float(v)
    if v == 0.0:
        return f"{c.ctrl_macro}R(0.0)"
    return ("-" if v < 0 else "") + f"{c.ctrl_macro}R({real_literal(abs(v))})"


def variant_symbol(label: str) -> str:
    """``Ts0.02`` → ``TS0_02``, ``continuous`` → ``CONTINUOUS``."""
    return label.upper().replace(".", "_")


def gain_tables(design: DesignArtefact, c: CNames) -> str:
    """``static const`` tables of K_F, K_I, Ts (one entry per variant) and u_g."""
    vs = design.variants
    nu, nx = vs[0].K_F.shape
    ny = vs[0].K_I.shape[1]
    rt = c.ctrl_real

    def mat(a: list[list[float]], indent: str) -> str:
        rows = [indent + "  {" + ", ".join(lit(c, v) for v in row) + "}" for row in a]
        return indent + "{\n" + ",\n".join(rows) + "\n" + indent + "}"

    kf = ",\n".join(f"  /* {text.c_comment(g.label)} */\n" + mat(g.K_F.tolist(), "  ") for g in vs)
    ki = ",\n".join(f"  /* {text.c_comment(g.label)} */\n" + mat(g.K_I.tolist(), "  ") for g in vs)
    ts = ", ".join(lit(c, g.Ts or 0.0) for g in vs)
    ug = ", ".join(lit(c, v) for v in design.u_g)
    p = c.prefix
    return (f"static const {rt} {p}_ctrl_K_F[{len(vs)}][{nu}][{nx}] = {{\n{kf}\n}};\n\n"
            f"static const {rt} {p}_ctrl_K_I[{len(vs)}][{nu}][{ny}] = {{\n{ki}\n}};\n\n"
            f"static const {rt} {p}_ctrl_Ts[{len(vs)}] = {{{ts}}};\n\n"
            f"static const {rt} {p}_ctrl_u_g[{nu}] = {{{ug}}};")


def check_design(model: ModelArtefact, design: DesignArtefact) -> None:
    """Refuse a design whose gravity compensation disagrees with the model's operating input."""
    op = model.doc.get("linearisation", {}).get("u_eq")
    if op is None:
        return
    from underact.derive.serialise import load_expr

    u_eq = sp.Matrix(load_expr(op)).subs(model.parameter_values())
    want = [float(v) for v in u_eq]
    if max(abs(a - b) for a, b in zip(want, design.u_g, strict=True)) > 1e-9 * max(1.0, max(map(abs, want))):
        raise ArtefactError(f"design.json u_g = {list(design.u_g)} but model.json's operating input is {want}; "
                            "regenerate design.json with `underact synth`")


def feedforward_laws(model: ModelArtefact, spec: CodegenSpec, c: CNames,
                     ff: feedforward.FeedForward) -> list[CFunction]:
    """Law 46+FF printed as straight-line code (static helpers), like law 46 (:func:`servo_laws`).

    ``<p>_ctrl_ff_sc``: x_d and u_ff from the reference angles' sines and cosines ``sc`` (harmonics of
    ff_omega·t by angle addition, the x_d coefficients from the ``static const`` table, u_ff's from the config,
    entries that are zero left out); ``<p>_ctrl_law46ff_sc``: u = u_ff − K_F (x − x_d) − K_I w and w' = r − y.
    """
    names, u46, wdot = servo_symbols(model, spec)
    trig = reference_trig(model, spec)
    angle = feedforward_angle(spec, _time_only_trig(spec, u46, wdot))
    wdot = trig.substitute(wdot)
    names.array("sc", list(trig.symbols))
    if angle == feedforward.FF_OMEGA * spec.time:
        names.fields("cfg", [feedforward.FF_OMEGA])
    else:
        defaults = {s: v for s, v, *_ in spec.reference_parameters}
        w = float(sp.diff(angle, spec.time).xreplace(defaults))
        if abs(w - ff.omega) > 1e-9 * ff.omega:
            raise ArtefactError(f"design.json's feed-forward has omega {ff.omega!r} rad/s but the reference's angle "
                                f"{angle} turns at {w!r} rad/s; regenerate design.json with `underact synth`")
    i = trig.angles.index(angle)
    basis = feedforward.harmonic_basis(trig.symbols[2 * i], trig.symbols[2 * i + 1], ff.harmonics)
    nx, nu, ny = 2 * len(model.x), len(model.u), len(model.outputs)
    nff = 2 * ff.harmonics + 1
    X = feedforward.coefficient_symbols("ff_x", nx, nff)
    U = feedforward.coefficient_symbols("ff_u", nu, nff)
    for r in range(nx):
        for k in range(nff):
            names.scalar(X[r, k], f"{c.prefix}_ctrl_ff_x[{r}][{k}]")
    for r in range(nu):
        for k in range(nff):
            names.scalar(U[r, k], f"cfg->ff_u[{r}][{k}]")
    u_any = np.any(np.array([h for v in ff.u.values() for h in v.values()]) != 0.0, axis=0)
    xd = sp.Matrix(feedforward.series(ff.x, X, basis))
    uff = sp.Matrix(feedforward.series(u_any.astype(float), U, basis))
    KF = sp.Matrix(nu, nx, lambda a, b: sp.Symbol(f"K_F_{a}_{b}", real=True))
    KI = sp.Matrix(nu, ny, lambda a, b: sp.Symbol(f"K_I_{a}_{b}", real=True))
    w = integrator_symbols(ny)
    xs = sp.Matrix(list(model.x) + list(model.xd))
    u = uff - KF * (xs - xd) - KI * w
    rt = c.ctrl_real
    nsc = max(2 * trig.size, 1)
    cfg, sc_arg = f"const {c.prefix}_ctrl_config_t *cfg", f"const {rt} sc[{nsc}]"
    ff_sc = CFunction(
        name=f"{c.prefix}_ctrl_ff_sc", args=(cfg, sc_arg, f"{rt} xd[{nx}]", f"{rt} uff[{nu}]"), static=True,
        names=names.table(), doc="x_d and u_ff of law 46+FF from the reference angles' sines and cosines sc.",
        program=cse_program(outputs("xd", list(xd)) + outputs("uff", list(uff)), reserved=names.symbols),
    )
    law = CFunction(
        name=f"{c.prefix}_ctrl_law46ff_sc",
        args=(cfg, f"{rt} t", sc_arg, f"const {rt} x[{nx}]", f"const {rt} w[{ny}]", f"{rt} u[{nu}]",
              f"{rt} wdot[{ny}]"),
        static=True, names=names.table(),
        doc="Law 46+FF: u = u_ff(t) - K_F (x - x_d(t)) - K_I w and the integrand w' = r(t) - y(x) of eq. 39;\n"
            "x_d, u_ff: the periodic stable inversion (design.json feedforward); sc: the reference's sines and\n"
            "cosines at t.",
        program=cse_program(outputs("u", list(u)) + outputs("wdot", list(wdot)), reserved=names.symbols),
    )
    return [ff_sc, law]
