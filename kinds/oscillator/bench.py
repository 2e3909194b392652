"""Benchmark plug-in of controller kind ``oscillator``: one sample of the van der Pol observer and its command.

y = Σ_i w_i x_i (design.json's ``observer.observe``), held over the sample; one Runge–Kutta–Gill step over
h = Ts of z' = (z₁, ε(1 − z₁²) z₁ − Ω² z₀ + K y) (its coefficients from design.json's ``integrator``); then
u = min(u_max, max(u_min, center − s γ z₀ z₁)) at the new state, s the law's number (the default feedback law,
PUMP = +1). Every coefficient but the Gill table is a runtime field of the config struct in every variant. The
kind has no continuous design, so no closed loop against SciPy.
"""

from __future__ import annotations

import sympy as sp

from underact.bench.kernels import Kernel
from underact.bench.kinds import KindContext, ctrl_setup

#: The observer's runtime fields, by the config struct's member names.
_FIELDS = ("K", "eps", "Omega", "gamma", "center", "u_min", "u_max", "Ts")


def law(ctx: KindContext) -> tuple[str, int]:
    """The law benchmarked: the first feedback law (number ±1) of design.json's ``controller.laws``."""
    laws = [(str(n), int(v)) for n, v in ctx.design.doc["controller"]["laws"]]
    return next(((n, v) for n, v in laws if v in (1, -1)), laws[0])


def ctrl_kernel(ctx: KindContext) -> Kernel:
    """``<p>_ctrl_step``; its explicit outputs: the command u[0] and the advanced observer st->z."""
    m, c, ctl = ctx.model, ctx.c, ctx.design.doc["controller"]
    name, s = law(ctx)
    if s not in (1, -1):
        raise ValueError(f"{m.name}: the oscillator has no feedback law to benchmark (laws {ctl['laws']})")
    f = {k: sp.Symbol(k, real=True) for k in _FIELDS}
    xs = [*m.x, *m.xd]
    by_name = {v.name: (i, v) for i, v in enumerate(xs)}
    y = sum((sp.Float(w) * by_name[k][1] for k, w in ctl["observer"]["observe"].items()), sp.Integer(0))
    g = {k: sp.Float(v) for k, v in ctl["integrator"]["coefficients"].items()}
    z = (sp.Symbol("z0", real=True), sp.Symbol("z1", real=True))
    h = f["Ts"]

    def rhs(w: list[sp.Expr] | tuple[sp.Expr, ...]) -> list[sp.Expr]:
        return [w[1], f["eps"] * (1 - w[1] * w[1]) * w[1] - f["Omega"] * f["Omega"] * w[0] + f["K"] * y]

    k1 = rhs(z)
    k2 = rhs([z[i] + h * g["A21"] * k1[i] for i in range(2)])
    k3 = rhs([z[i] + h * (g["A31"] * k1[i] + g["A32"] * k2[i]) for i in range(2)])
    k4 = rhs([z[i] + h * (g["A42"] * k2[i] + g["A43"] * k3[i]) for i in range(2)])
    zn = [z[i] + h * (g["B1"] * k1[i] + g["B2"] * k2[i] + g["B3"] * k3[i] + g["B4"] * k4[i]) for i in range(2)]
    u = sp.Min(f["u_max"], sp.Max(f["u_min"], f["center"] - s * f["gamma"] * zn[0] * zn[1]))
    names = {sym: f"cfg->{k}" for k, sym in f.items()} | {z[0]: "st->z[0]", z[1]: "st->z[1]"}
    names |= {v: f"x[{i}]" for k, (i, v) in by_name.items() if k in ctl["observer"]["observe"]}
    names[sp.Symbol("measurement_bound", real=True)] = "cfg->measurement_bound"
    obs, cmd = ctl["observer"], ctl["command"]
    design = {"K": obs["K"], "eps": obs["eps"], "Omega": obs["Omega"], "gamma": cmd["gamma"], "center": cmd["center"],
              "u_min": cmd["limits"][0], "u_max": cmd["limits"][1], "Ts": ctl["sample_times"][0]}
    # The check samples around the design (the limits exactly), the observer over its range, y over ±2.
    inputs = tuple((f"cfg->{k}", float(v), 0.0 if k in ("center", "u_min", "u_max") else 0.2 * abs(float(v)))
                   for k, v in design.items())
    inputs += (("st->z[0]", 0.0, 0.1), ("st->z[1]", 0.0, 1.0), ("cfg->measurement_bound", 1e300, 0.0))
    inputs += tuple((f"x[{by_name[k][0]}]", 0.0, 2.0) for k in obs["observe"])
    # Ops: the measured y and the Gill step with its four observer evaluations (loops once per iteration), the
    # law's branch of the command (one subtraction, three multiplications) and the two finiteness tests of the
    # step (one subtraction each); the open-loop branch the law does not take is left out.
    return Kernel("ctrl_step", ctx.step, (("u[0]", u), ("st->z[0]", zn[0]), ("st->z[1]", zn[1])),
                  tuple(sorted(names.items(), key=lambda kv: kv[1])), None, extra_setup=ctrl_setup(ctx, s),
                  ops_of=(f"{c.prefix}_ctrl_observed", f"{c.prefix}_ctrl_gill"), ops_extra=(3, 3, 0, 0),
                  ops_loops=True, inputs=inputs, ints=(("cfg->law", s),))
