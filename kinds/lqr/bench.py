"""Benchmark plug-in of controller kind ``lqr``: one sample of u = u_eq − K (x_k − x_eq), clipped to [u_min, u_max].

x_k are the design states (the reduced state without the excluded coordinates, design.json's indices); the gains,
operating point and limits are runtime fields of the config struct in every variant, and the command is stored in
the state as the held input (``st->u``).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from underact.bench.kernels import Kernel
from underact.bench.kinds import ContinuousLaw, KindContext, SymbolicLaw, ctrl_setup, sample_guards

#: The law benchmarked: the driver's name for it and its C number.
LAW = ("lqr", 0)


def ctrl_kernel(ctx: KindContext) -> Kernel:
    """``<p>_ctrl_step``; its explicit outputs u and the held command st->u."""
    m, d, c = ctx.model, ctx.design, ctx.c
    xs = [*m.x, *m.xd]
    nu, kept = len(m.u), d.kept
    names: dict[sp.Symbol, str] = {s: f"x[{i}]" for i, s in enumerate(xs) if i in kept}
    us = []
    for i in range(nu):
        ueq, umin, umax = (sp.Symbol(f"{k}_{i}", real=True) for k in ("u_eq", "u_min", "u_max"))
        names |= {ueq: f"cfg->u_eq[{i}]", umin: f"cfg->u_min[{i}]", umax: f"cfg->u_max[{i}]"}
        acc: sp.Expr = ueq
        for j, xi in enumerate(kept):
            K, xeq = sp.Symbol(f"K_{i}_{j}", real=True), sp.Symbol(f"x_eq_{j}", real=True)
            names |= {K: f"cfg->K[{i}][{j}]", xeq: f"cfg->x_eq[{j}]"}
            acc -= K * (xs[xi] - xeq)
        us.append(sp.Min(umax, sp.Max(umin, acc)))
    outs = [(f"u[{i}]", e) for i, e in enumerate(us)] + [(f"st->u[{i}]", e) for i, e in enumerate(us)]
    inputs = tuple((f"cfg->u_{k}[{i}]", sign * 0.2, 0.05) for i in range(nu) for k, sign in (("min", -1), ("max", 1)))
    guard_names, guard_inputs = sample_guards(len(kept))
    names |= guard_names
    inputs += guard_inputs
    return Kernel("ctrl_step", ctx.step, tuple(outs), tuple(sorted(names.items(), key=lambda kv: kv[1])), None,
                  extra_setup=ctrl_setup(ctx, LAW[1]), ops_of=(f"{c.prefix}_ctrl_step",), ops_loops=True,
                  inputs=inputs)


def continuous_law(ctx: KindContext) -> ContinuousLaw:
    """u = u_eq − K (x_k − x_eq) with the continuous gains (no limits: the config's default), no integrators."""
    d = ctx.design
    g = d.continuous
    if g is None:
        raise ValueError(f"{ctx.model.name}: design.json has no continuous design")
    kept = np.array(d.kept, dtype=int)
    K, ueq, xeq = g.K_F, d.u_g, d.x_op[kept]

    def law(tt: float, x: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return ueq - K @ (x[kept] - xeq), np.zeros(0)

    return ContinuousLaw(0, law)


def symbolic_law(ctx: KindContext) -> SymbolicLaw:
    """:func:`continuous_law` as SymPy expressions (no integrators)."""
    m, d = ctx.model, ctx.design
    g = d.continuous
    if g is None:
        raise ValueError(f"{m.name}: design.json has no continuous design")
    xs = (*m.x, *m.xd)
    xk = sp.Matrix([xs[i] for i in d.kept]) - sp.Matrix([d.x_op[i] for i in d.kept])
    u = sp.Matrix(d.u_g) - sp.Matrix(g.K_F) * xk
    return SymbolicLaw(ctx.spec.time, xs, (), tuple(u), ())
