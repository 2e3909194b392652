"""The simulation driver of the state-feedback kinds (``lq_servo``, ``lqr``): ``state_feedback_sim.c.in``.

The same driver for constrained and unconstrained plants, with and without integrators and reference: the
parts a model does not have are left out by ``SIM_*`` feature macros, so no array has size zero and nothing reads
a quantity the model lacks.
"""

from __future__ import annotations

from collections.abc import Sequence

from underact.base import text
from underact.codegen import layout_batch
from underact.codegen.emit_common import (
    DIVERGE_LIMIT,
    DIVERGE_RATE_LIMIT,
    csv_columns,
    diverge_limits,
    template,
    template_parts,
)
from underact.codegen.kinds import KindContext
from underact.codegen.layout import HeaderLayout
from underact.codegen.printer import real_literal

#: ``<p>_batch.c`` in three templates: the loop and its check points; input checks and the runs; the entry points.
BATCH_PARTS = ("state_feedback_batch.c.in", "state_feedback_batch_runs.c.in", "state_feedback_batch_api.c.in")


def _lit(macro: str, v: float) -> str:
    return ("-" if v < 0 else "") + f"{macro}R({real_literal(abs(float(v)))})"


def _diverge_table(ctx: KindContext) -> str:
    """The initializer of ``diverge_limit[NX]``: each entry's bound on |x - x0| (1e300, finite only, if cyclic)."""
    limits = diverge_limits(len(ctx.model.x), len(ctx.model.xd), ctx.design.kept)
    return ", ".join("1e300" if v is None else repr(v) for v in limits)


def sim_driver(ctx: KindContext, *, laws: Sequence[tuple[str, int]], integrators: bool, reference: bool) -> str:
    """``<p>_sim.c`` for a state-feedback controller."""
    m, spec, c = ctx.model, ctx.spec, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    constrained = spec.constrained
    contact = spec.contact_frame is not None and constrained
    features = {"SIM_CONSTRAINED": constrained, "SIM_CONTACT": contact, "SIM_HAS_W": integrators,
                "SIM_HAS_REFERENCE": reference}
    names = [g.label for g in ctx.design.variants]
    scs = spec.scenarios
    x0 = ",\n".join("  {" + ", ".join(_lit(c.macro, v) for v in sc.x0) + "}" for sc in scs)
    normal = spec.normal_index if spec.normal_index is not None else 0
    cols = csv_columns(m, spec, integrators=integrators, reference=reference)
    return template_parts("state_feedback_sim.c.in", "state_feedback_sim_main.c.in").substitute(
        prefix=p, PREFIX=P, NU=len(m.u),
        provenance=ctx.prov("underact.codegen.kinds.state_feedback",
                            "state_feedback_sim.c.in + state_feedback_sim_main.c.in"),
        feature_defines="\n".join(f"#define {k} {int(v)}" for k, v in features.items()),
        plant_list="full | reduced" if constrained else "reduced",
        law_list=text.c_comment(" | ".join(n for n, _ in laws)), NLAWS=len(laws),
        law_list_str=text.c_string(" | ".join(n for n, _ in laws)),
        law_names=", ".join(f'"{text.c_string(n)}"' for n, _ in laws), law_numbers=", ".join(str(v) for _, v in laws),
        variant_list=text.c_comment(" | ".join(names)), variant_list_str=text.c_string(" | ".join(names)),
        variant_names=", ".join(f'"{text.c_string(n)}"' for n in names),
        scenario_doc="\n".join(f" *   {text.c_comment(f'{sc.name}: {sc.description}')}" for sc in scs),
        scenario_list=text.c_comment(" | ".join(sc.name for sc in scs)), NSC=len(scs),
        scenario_list_str=text.c_string(" | ".join(sc.name for sc in scs)),
        scenario_names=", ".join(f'"{text.c_string(sc.name)}"' for sc in scs), scenario_x0=x0,
        durations=", ".join(_lit(c.macro, sc.duration) for sc in scs),
        steps=", ".join(_lit(c.macro, sc.step) for sc in scs),
        diverge_limit=real_literal(DIVERGE_LIMIT), diverge_rate_limit=real_literal(DIVERGE_RATE_LIMIT),
        diverge_table=_diverge_table(ctx), csv_header=text.c_string(",".join(cols)),
        normal=normal, tangential=1 - normal,
    )


def _flat_copy(blocks: Sequence[tuple[str, int, int]], *, into_config: bool) -> str:
    """C loops copying config gain matrices (member, rows, columns) to or from a flat array ``g``, in order."""
    lines = []
    for member, rows, cols in blocks:
        body = f"cfg->{member}[i][j] = g[c++];" if into_config else f"g[c++] = cfg->{member}[i][j];"
        lines += [f"  for (i = 0; i < {rows}; ++i) {{", f"    for (j = 0; j < {cols}; ++j) {{", f"      {body}",
                  "    }", "  }"]
    return "\n".join(lines)


def batch_shape(ctx: KindContext, *, integrators: bool) -> layout_batch.BatchShape:
    """The sizes of the batch API: errors (the servo's r - y, or x - x_eq of the design states), flat gains, rows."""
    m, d, spec = ctx.model, ctx.design, ctx.spec
    nx, nu, ny = len(m.x) + len(m.xd), len(m.u), len(m.outputs) if integrators else 0
    constrained = spec.constrained
    ng = nu * nx + nu * ny if integrators else nu * len(d.kept)
    return layout_batch.BatchShape(
        nx=nx, nu=nu, ny=ny, ne=ny if integrators else len(d.kept), ng=ng,
        traj_cols=1 + (2 * len(m.q) if constrained else 0) + nx + ny + nu, constrained=constrained,
        contact=constrained and spec.contact_frame is not None, contact_frame=text.c_comment(spec.contact_frame or ""))


def batch_layout(ctx: KindContext, *, integrators: bool) -> HeaderLayout:
    """What ``<p>_batch.h`` declares, as data (rendered into it by :func:`batch_text`, and into the manifest)."""
    c, m = ctx.c, ctx.model
    P, p = c.macro.rstrip("_"), c.prefix
    s = batch_shape(ctx, integrators=integrators)
    es = layout_batch.enums(p, P, diverge=real_literal(DIVERGE_LIMIT), diverge_rate=real_literal(DIVERGE_RATE_LIMIT),
                            nparams=len(m.parameters))
    return HeaderLayout(f"{p}_batch.h",
                        structs=(layout_batch.settings_struct(p, P, s), layout_batch.result_struct(p, P, s)),
                        enums=tuple(es.values()), functions=tuple(layout_batch.functions(p, s)),
                        constants={f"{P}_SIM_NE": s.ne, f"{P}_SIM_NG": s.ng, f"{P}_SIM_TRAJ_COLS": s.traj_cols})


def batch_text(ctx: KindContext, *, integrators: bool) -> dict[str, str]:
    """The placeholders of state_feedback_batch.h.in that :func:`batch_layout` fills."""
    lay = batch_layout(ctx, integrators=integrators)
    es = {e.key: e for e in lay.enums}
    settings, result = lay.structs
    return {"plant_defines": es["sim_plant"].c(), "integrator_defines": es["sim_integrator"].c(),
            "status_defines": es["sim_status"].c(), "reject_defines": es["sim_reject"].c(),
            "settings_struct": settings.c(), "result_struct": result.c(), **lay.prototypes(ctx.c.prefix)}


def batch_files(ctx: KindContext, *, integrators: bool) -> dict[str, str]:
    """``<p>_batch.h`` and ``<p>_batch.c``: single and batched closed loops, RK4 or adaptive DOPRI5 / DOP853.

    The tracked errors are the servo's r(t) − y(x) (``<p>_ctrl_integrand``) with integrators, the regulation
    error x − x_eq of the design states without; the flat gains are the config's gain matrices in order.
    """
    m, d, spec, c = ctx.model, ctx.design, ctx.spec, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    nx, nu = len(m.x) + len(m.xd), len(m.u)
    constrained = spec.constrained
    contact = spec.contact_frame is not None and constrained
    states = [s.name for s in (*m.x, *m.xd)]
    if integrators:
        ny = len(m.outputs)
        ne, error_doc = ny, "r(t) - y(x) per servo output (" + ", ".join(k for k, _ in m.outputs) + ")"
        blocks = [("K_F", nu, nx), ("K_I", nu, ny)]
        error_code = "\n".join([
            "  creal xc[NX], ec[NY];", "  int i;", "  for (i = 0; i < NX; ++i) xc[i] = (creal)x[i];",
            f"  {p}_ctrl_integrand(L->cfg, (creal)t, xc, ec);", "  for (i = 0; i < NE; ++i) e[i] = (double)ec[i];"])
        tables = ""
    else:
        ne = len(d.kept)
        error_doc = "x - x_eq per design state (" + ", ".join(states[i] for i in d.kept) + ")"
        blocks = [("K", nu, ne)]
        error_code = "\n".join([
            "  int i;", "  (void)t;",
            f"  for (i = 0; i < NE; ++i) e[i] = (double)x[{p}_sim_kept[i]] - (double)L->cfg->x_eq[i];"])
        tables = (f"/* Index in x of each design state (design.json). */\n"
                  f"static const int {p}_sim_kept[{ne}] = {{{', '.join(str(i) for i in d.kept)}}};\n")
    shape = batch_shape(ctx, integrators=integrators)
    ng = shape.ng
    gain_doc = ", ".join(f"{name} ({r}x{k}, row-major)" for name, r, k in blocks)
    cols = ["t"] + ([f"z ({2 * len(m.q)})"] if constrained else []) + [f"x ({nx})"] \
        + ([f"w ({len(m.outputs)})"] if integrators else []) + [f"u ({nu})"]
    traj_cols = shape.traj_cols
    init = []
    if contact:
        init += ["  res->fn_min = (real)HUGE_VAL;", "  res->mu_max = R(0.0);"]
    if constrained:
        init += ["  res->residual_max = R(0.0);", "  res->velocity_residual_max = R(0.0);"]
    if integrators:
        init.append("  for (i = 0; i < NY; ++i) res->w_final[i] = R(0.0);")
    sc = next((s for s in spec.scenarios if s.default), spec.scenarios[0])
    defaults = [f"  s->x0[{i}] = {_lit(c.macro, v)};" for i, v in enumerate(sc.x0)]
    defaults += [f"  s->duration = {_lit(c.macro, sc.duration)};", f"  s->h = {_lit(c.macro, sc.step)};",
                 f"  s->plant = {P}_SIM_{'FULL' if constrained else 'REDUCED'};"]
    features = {"SIM_CONSTRAINED": constrained, "SIM_CONTACT": contact, "SIM_HAS_W": integrators}
    normal = spec.normal_index if spec.normal_index is not None else 0
    common = dict(prefix=p, PREFIX=P, NX=nx, NU=nu, NE=ne, NG=ng, TRAJ_COLS=traj_cols,
                  diverge_limit=real_literal(DIVERGE_LIMIT), diverge_rate_limit=real_literal(DIVERGE_RATE_LIMIT),
                  diverge_table=_diverge_table(ctx))
    return {
        f"{p}_batch.h": template("state_feedback_batch.h.in").substitute(
            common, provenance=ctx.prov("underact.codegen.kinds.state_feedback", "state_feedback_batch.h.in"),
            NPARAMS=len(m.parameters), error_doc=text.c_comment(error_doc), gain_doc=gain_doc, traj_doc=", ".join(cols),
            **batch_text(ctx, integrators=integrators),
            default_doc=f"scenario '{text.c_comment(sc.name)}' (x0, duration {sc.duration:g} s, h {sc.step:g} s), "
                        f"{'full' if constrained else 'reduced'} plant, RK4; adaptive tolerances rtol 1e-9, atol "
                        "1e-12; the metrics over the whole run; check points every h; no noise, no disturbance, "
                        "no trajectory"),
        f"{p}_batch.c": template_parts(*BATCH_PARTS).substitute(
            common, provenance=ctx.prov("underact.codegen.kinds.state_feedback", " + ".join(BATCH_PARTS)),
            feature_defines="\n".join(f"#define {k} {int(v)}" for k, v in features.items()), tables=tables,
            error_code=error_code, result_init="\n".join(init), settings_defaults="\n".join(defaults),
            gains_get=_flat_copy(blocks, into_config=False), gains_set=_flat_copy(blocks, into_config=True),
            normal=normal, tangential=1 - normal),
    }
