"""Benchmark plug-in of controller kind ``lq_servo``: one sample of law 46 (seed 001 eq. 46 with K_I, eq. 39).

u = u_g − K_F (x − x_d(t)) − K_I w, then w ← w + Ts (r(t) − y(x)) (forward Euler); gains, Ts and the reference's
parameters are runtime fields of the config struct in every variant, the law printed exactly as
:func:`underact.codegen.controller.servo_symbols` gives it to the controller. Law 44 is a loop over the same gains.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from underact.bench.kernels import Kernel
from underact.bench.kinds import ContinuousLaw, KindContext, SymbolicLaw, ctrl_setup, sample_guards
from underact.codegen.controller import integrator_symbols, reference_trig, servo_symbols

#: The law benchmarked: the driver's name for it and its C number.
LAW = ("46", 46)


def ctrl_kernel(ctx: KindContext) -> Kernel:
    """``<p>_ctrl_step`` with law 46; its explicit outputs u and the advanced integrators st->w."""
    m, spec, c = ctx.model, ctx.spec, ctx.c
    ny = len(m.outputs)
    names, u, integrand = servo_symbols(m, spec, w_c="st->w")
    Ts = sp.Symbol("Ts", positive=True)
    names.scalar(Ts, "cfg->Ts")
    wn = integrator_symbols(ny) + Ts * integrand
    outs = [(f"u[{i}]", e) for i, e in enumerate(u)] + [(f"st->w[{j}]", wn[j]) for j in range(ny)]
    # Ops: the printed law-46 sample and the reference's angles, plus the template's incremental sine and cosine
    # (per angle 12 additions and 14 multiplications: the increment and its test, the two polynomials, the
    # rotation) and w += Ts * w' (ny additions and multiplications). The direct sin/cos of every RESYNC-th call
    # is left out.
    na = reference_trig(m, spec).size
    ops_of = (f"{c.prefix}_ctrl_step46_sc",) + ((f"{c.prefix}_ctrl_ref_angles",) if na else ())
    guard_names, guard_inputs = sample_guards(len(ctx.design.kept))
    table = tuple(sorted((*names.table(), *guard_names.items()), key=lambda kv: kv[1]))
    return Kernel("ctrl_step", ctx.step, tuple(outs), table, None, extra_setup=ctrl_setup(ctx, LAW[1]),
                  ops_of=ops_of, ops_extra=(ny + 12 * na, ny + 14 * na, 0, 0),
                  inputs=guard_inputs,
                  ints=(("cfg->law", LAW[1]), ("st->ref_age", 1 << 20)))


def continuous_law(ctx: KindContext) -> ContinuousLaw:
    """Law 46 with the continuous gains, and ẇ = r(t) − y(x), in NumPy (reference parameters at their defaults)."""
    m, spec, d = ctx.model, ctx.spec, ctx.design
    g = d.continuous
    if g is None:
        raise ValueError(f"{m.name}: design.json has no continuous design")
    xs = [*m.x, *m.xd]
    t = spec.time
    refp = {s: v for s, v, *_ in spec.reference_parameters}
    f_ref = sp.lambdify([t], list(spec.reference.subs(refp)) + list(spec.reference.diff(t).subs(refp)),
                        modules="math")
    f_y = sp.lambdify(xs, [e for _, e in m.outputs], modules="math")
    KF, KI, ug = g.K_F, g.K_I, d.u_g

    def law(tt: float, x: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xd = np.array(f_ref(tt), dtype=float)
        u = ug - KF @ (x - xd) - KI @ w
        return u, np.subtract(f_y(*xd), f_y(*x))

    return ContinuousLaw(len(m.outputs), law)


def symbolic_law(ctx: KindContext) -> SymbolicLaw:
    """:func:`continuous_law` as SymPy expressions: u = u_g − K_F (x − x_d(t)) − K_I w, ẇ = y(x_d(t)) − y(x)."""
    m, spec, d = ctx.model, ctx.spec, ctx.design
    g = d.continuous
    if g is None:
        raise ValueError(f"{m.name}: design.json has no continuous design")
    xs = (*m.x, *m.xd)
    t = spec.time
    refp = {s: v for s, v, *_ in spec.reference_parameters}
    xd = sp.Matrix(list(spec.reference.subs(refp)) + list(spec.reference.diff(t).subs(refp)))
    ws = sp.symbols(f"w0:{len(m.outputs)}", real=True)
    u = sp.Matrix(d.u_g) - sp.Matrix(g.K_F) * (sp.Matrix(xs) - xd) - sp.Matrix(g.K_I) * sp.Matrix(ws)
    sub = dict(zip(xs, xd, strict=True))
    wd = [e.subs(sub, simultaneous=True) - e for _, e in m.outputs]
    return SymbolicLaw(t, xs, tuple(ws), tuple(u), tuple(wd))
