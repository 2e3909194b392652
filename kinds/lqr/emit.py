"""Controller kind ``lqr``: state feedback u = u_eq − K (x_k − x_eq) over the design states, continuous or sampled.

The gains of every design of design.json are ``static const`` tables; the feedback reads the design states (the
reduced state without the coordinates the model excluded) through an index table. The simulation driver is the
state-feedback driver shared with ``lq_servo``.
"""

from __future__ import annotations

from underact.base import kinds, text
from underact.codegen import indices, layout_ctrl, outliers
from underact.codegen.artefacts import DesignArtefact
from underact.codegen.controller import lit, variant_symbol
from underact.codegen.emit_common import template
from underact.codegen.kinds import KindContext, identity, index_blocks
from underact.codegen.kinds.state_feedback import batch_files, batch_layout, sim_driver
from underact.codegen.layout import HeaderLayout
from underact.codegen.printer import real_literal

#: This kind's package: its templates are in its folder's templates/.
PACKAGE = "underact.kinds.lqr"
LAWS = kinds.get("lqr").laws


def law_macros(design: dict[str, object]) -> tuple[tuple[str, int], ...]:
    """``<P>_LAW_LQR`` (without the prefix) and its number."""
    del design
    return tuple((f"LAW_{n.upper()}", v) for n, v in LAWS)


def variant_macros(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """``<P>_CTRL_CONTINUOUS``, ``<P>_CTRL_TS0_01``, … (without the prefix): design.json's designs in order."""
    return tuple((variant_symbol(g.label), i) for i, g in enumerate(design.variants))


def _tables(ctx: KindContext) -> str:
    d, c = ctx.design, ctx.c
    p, rt = c.prefix, c.ctrl_real
    vs = d.variants
    nu, nk = vs[0].K_F.shape

    def mat(a: list[list[float]]) -> str:
        return "  {\n" + ",\n".join("    {" + ", ".join(lit(c, v) for v in row) + "}" for row in a) + "\n  }"

    k = ",\n".join(f"  /* {text.c_comment(g.label)} */\n" + mat(g.K_F.tolist()) for g in vs)
    ts = ", ".join(lit(c, g.Ts or 0.0) for g in vs)
    ueq = ", ".join(lit(c, v) for v in d.u_g)
    xeq = ", ".join(lit(c, d.x_op[i]) for i in d.kept)
    kept = ", ".join(str(i) for i in d.kept)
    names = [s.name for s in (*ctx.model.x, *ctx.model.xd)]
    bound = outliers.table(c, "x_bound", outliers.bounds(d, names))
    return (f"static const {rt} {p}_ctrl_K[{len(vs)}][{nu}][{nk}] = {{\n{k}\n}};\n\n"
            f"static const {rt} {p}_ctrl_Ts[{len(vs)}] = {{{ts}}};\n\n"
            f"static const {rt} {p}_ctrl_u_eq[{nu}] = {{{ueq}}};\n\n"
            f"static const {rt} {p}_ctrl_x_eq[{nk}] = {{{xeq}}};\n\n"
            "/* The largest |x - x_eq| of a real sample, per design state (design.json outlier_bounds). */\n"
            f"{bound}\n\n"
            f"/* Index in x of each design state. */\nstatic const int {p}_ctrl_kept[{nk}] = {{{kept}}};")


def _identity_extra(P: str) -> tuple[tuple[str, str, str], ...]:
    return (("nk", f"{P}_CTRL_NK", "the number of design states (columns of K)"),)


def layout(ctx: KindContext) -> tuple[HeaderLayout, ...]:
    """What ``<p>_ctrl.h`` and ``<p>_batch.h`` declare, as data (the manifest's)."""
    m, d, c = ctx.model, ctx.design, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    ctrl = layout_ctrl.lqr(p, P, nx=len(m.x) + len(m.xd), nu=len(m.u), nk=len(d.kept),
                           identity=indices.ctrl_identity(p, P, extra=_identity_extra(P)).functions)
    return ctrl, batch_layout(ctx, integrators=False)


def emit(ctx: KindContext) -> dict[str, str]:
    """``<p>_ctrl.h``, ``<p>_ctrl.c`` and ``<p>_sim.c``."""
    m, d, c = ctx.model, ctx.design, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    states = [*m.x, *m.xd]
    variants = d.variants
    variant_defines = "\n".join(f"#define {P}_CTRL_{variant_symbol(g.label)} {i}"
                                f"{'  /* Ts = ' + real_literal(g.Ts) + ' s */' if g.Ts else ''}"
                                for i, g in enumerate(variants))
    names = [s.name for s in states]
    cc = dict(prefix=p, PREFIX=P, NX=len(states), NU=len(m.u), NK=len(d.kept), NV=len(variants),
              state_doc=text.c_comment(", ".join(s.name for s in states)),
              input_doc=text.c_comment(", ".join(s.name for s in m.u)),
              bound_doc=outliers.doc(names, d.kept, outliers.bounds(d, names), field="x_bound"))
    xs = indices.reduced_state(m)
    kept = [indices.Entry(xs[i].name, k, xs[i].unit, xs[i].meaning) for k, i in enumerate(d.kept)]
    ids = identity(ctx, extra=_identity_extra(P))
    blocks = index_blocks(ctx, extra=(("XK", kept, f"Index of each design state in the columns of K and in x_eq "
                                                   f"({P}_CTRL_NK)."),))
    files = {
        f"{p}_ctrl.h": template("lqr_ctrl.h.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.lqr.emit", "lqr_ctrl.h.in"), variant_defines=variant_defines,
            index_defines=blocks, **ids, **layout_ctrl.ctrl_text(layout(ctx)[0])),
        f"{p}_ctrl.c": template("lqr_ctrl.c.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.lqr.emit", "lqr_ctrl.c.in"), tables=_tables(ctx), **ids),
        f"{p}_sim.c": sim_driver(ctx, laws=LAWS, integrators=False, reference=False),
    }
    files.update(batch_files(ctx, integrators=False))
    return files
