"""Controller kind ``lq_servo``: the LQ servo with output integrators (seed 001 §3.4), laws 44 and 46.

The controller C (``lq_servo_ctrl.{h,c}.in``) prints the reference x_d(t), the outputs y(x) and law 46 as
straight-line code over runtime gains (:mod:`underact.codegen.controller`); the simulation driver is the state-feedback
driver shared with ``lqr`` (:mod:`underact.codegen.kinds.state_feedback`).
"""

from __future__ import annotations

from underact.base import kinds, text
from underact.codegen import controller, indices, layout_ctrl, outliers
from underact.codegen.artefacts import DesignArtefact
from underact.codegen.emit_common import template
from underact.codegen.errors import ArtefactError
from underact.codegen.functions import CFunction, prototype, render
from underact.codegen.kinds import KindContext, feedforward, identity, index_blocks
from underact.codegen.kinds.state_feedback import batch_files, batch_layout, sim_driver
from underact.codegen.layout import HeaderLayout
from underact.codegen.printer import real_literal

#: The laws of this kind: name on the driver's command line → C law number.
#: This kind's package: its templates are in its folder's templates/.
PACKAGE = "underact.kinds.lq_servo"
LAWS = kinds.get("lq_servo").laws


def law_macros(design: dict[str, object]) -> tuple[tuple[str, int], ...]:
    """``<P>_LAW44``, ``<P>_LAW46`` and their numbers, without the prefix; also the 46+FF laws of a feed-forward."""
    ff = tuple(("LAW" + k.replace("46+FF", "46FF").replace(":", "_").upper(), v)
               for k, v in feedforward.LAW_NUMBERS.items()) if "feedforward" in design else ()
    return tuple((f"LAW{n}", v) for n, v in LAWS) + ff


def variant_macros(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """``<P>_CTRL_CONTINUOUS``, ``<P>_CTRL_TS0_02``, … (without the prefix): design.json's designs in order."""
    return tuple((controller.variant_symbol(g.label), i) for i, g in enumerate(design.variants))


def driver_laws(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """The laws the simulation driver takes, name → C number: :data:`LAWS`, and the 46+FF ones of a feed-forward."""
    return LAWS + (tuple(feedforward.LAW_NUMBERS.items()) if "feedforward" in design.doc else ())


def extra_laws(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """Laws beyond :data:`LAWS` that this design has: 46+FF when design.json has a feed-forward (firmware runs it)."""
    return (("46+FF", feedforward.LAW_NUMBERS["46+FF"]),) if "feedforward" in design.doc else ()


def _ctrl_layout(ctx: KindContext, cfns: list[CFunction], ff: feedforward.FeedForward | None,
                 nk: int) -> HeaderLayout:
    m, spec, c = ctx.model, ctx.spec, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    nx = len(m.x) + len(m.xd)
    ffl = None if ff is None else (controller.feedforward_omega_field(m, spec), 2 * ff.harmonics + 1)
    return layout_ctrl.lq_servo(
        p, P, nx=nx, nu=len(m.u), ny=len(m.outputs), nk=nk,
        ref_fields=[(s.name, text.c_comment(f"{unit}: {meaning}"))
                    for s, _, unit, meaning in spec.reference_parameters],
        ff=ffl, cfunctions=cfns, identity=indices.ctrl_identity(p, P, extra=_IDENTITY_EXTRA(P)).functions)


def _IDENTITY_EXTRA(P: str) -> tuple[tuple[str, str, str], ...]:
    return (("ny", f"{P}_CTRL_NY", "the number of servo outputs y and integrators w"),)


def layout(ctx: KindContext) -> tuple[HeaderLayout, ...]:
    """What ``<p>_ctrl.h`` and ``<p>_batch.h`` declare, as data (the manifest's)."""
    m, d, spec, c = ctx.model, ctx.design, ctx.spec, ctx.c
    nx, nu = len(m.x) + len(m.xd), len(m.u)
    cfns = [controller.reference(m, spec, c), controller.output_map(m, c)]
    ff = feedforward.load(m, d, n_x=nx, n_u=nu)
    nk = max(controller.reference_trig(m, spec).size, 1)
    return _ctrl_layout(ctx, cfns, ff, nk), batch_layout(ctx, integrators=True)


def emit(ctx: KindContext) -> dict[str, str]:
    """``<p>_ctrl.h``, ``<p>_ctrl.c`` and ``<p>_sim.c``."""
    m, d, spec, c = ctx.model, ctx.design, ctx.spec, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    controller.check_design(m, d)
    nx, nu, ny = len(m.x) + len(m.xd), len(m.u), len(m.outputs)
    cfns: list[CFunction] = [controller.reference(m, spec, c), controller.output_map(m, c)]
    variants = d.variants
    variant_defines = "\n".join(f"#define {P}_CTRL_{controller.variant_symbol(g.label)} {i}"
                                f"{'  /* Ts = ' + real_literal(g.Ts) + ' s */' if g.Ts else ''}"
                                for i, g in enumerate(variants))
    ref_fields = "\n".join(f"  {c.ctrl_real} {s.name}; /* {text.c_comment(f'{unit}: {meaning}')} */"
                           for s, _, unit, meaning in spec.reference_parameters)
    ref_defaults = "\n".join(f"  cfg->{s.name} = {c.ctrl_macro}R({real_literal(v)});"
                             for s, v, *_ in spec.reference_parameters)
    trig = controller.reference_trig(m, spec)
    ff = feedforward.load(m, d, n_x=nx, n_u=nu)
    ff_fns = "" if ff is None else "\n".join(render(f, macro_prefix=c.ctrl_macro, real_t=c.ctrl_real)
                                              for f in controller.feedforward_laws(m, spec, c, ff))
    ffs = feedforward.substitutions(
        ff, prefix=p, PREFIX=P, macro=c.ctrl_macro, ctrl_real=c.ctrl_real, n_x=nx, n_u=nu,
        variants=tuple(g.label for g in variants), functions=ff_fns, nsc=max(2 * trig.size, 1),
        omega_field=controller.feedforward_omega_field(m, spec))
    cc = dict(prefix=p, PREFIX=P, NX=nx, NU=nu, NY=ny, NV=len(variants), NANGLES=trig.size,
              NK=max(trig.size, 1), NSC=max(2 * trig.size, 1),
              **{f"c{k}": real_literal(1.0 / k) for k in (6, 24, 120, 720, 5040, 40320, 362880)})
    names = [s.name for s in (*m.x, *m.xd)]
    if list(d.kept) != list(range(nx)):
        raise ArtefactError(f"design.json's design states are {list(d.kept)}; the lq_servo controller reads the whole "
                            f"state 0..{nx - 1}: regenerate it with `underact synth`")
    bound = outliers.bounds(d, names)
    tables = (controller.gain_tables(d, c) + "\n\n/* The operating state and the largest |x - x_eq| of a real sample "
              "(design.json outlier_bounds). */\n" + outliers.table(c, "x_eq", [float(v) for v in d.x_op]) + "\n"
              + outliers.table(c, "x_bound", bound))
    ids = identity(ctx, extra=_IDENTITY_EXTRA(P))
    files = {
        f"{p}_ctrl.h": template("lq_servo_ctrl.h.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.lq_servo.emit", "lq_servo_ctrl.h.in"),
            variant_defines=variant_defines,
            ref_fields=ref_fields, integrator_doc="w_{k+1} = w_k + Ts (r(t_k) - y(x_k)) (eq. 39, forward Euler)",
            prototypes="\n".join(prototype(f) for f in cfns), **ids, **ffs,
            **layout_ctrl.ctrl_text(_ctrl_layout(ctx, cfns, ff, max(trig.size, 1))),
            bound_doc=outliers.doc(names, d.kept, bound, field="x_bound"),
            index_defines=index_blocks(ctx, extra=(
                ("Y", indices.outputs(m), f"Index of each servo output in y ({P}_CTRL_NY)."),
                ("W", indices.integrators(m), f"Index of each integrator in st->w ({P}_CTRL_NY; eq. 39).")))),
        f"{p}_ctrl.c": template("lq_servo_ctrl.c.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.lq_servo.emit", "lq_servo_ctrl.c.in"),
            tables=tables, ref_defaults=ref_defaults, **ids,
            functions="\n".join(render(f, macro_prefix=c.ctrl_macro, real_t=c.ctrl_real)
                                for f in cfns + controller.servo_laws(m, spec, c)), **ffs),
    }
    files[f"{p}_sim.c"] = sim_driver(ctx, laws=driver_laws(d), integrators=True, reference=True)
    files.update(batch_files(ctx, integrators=True))
    return files
