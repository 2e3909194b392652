"""Controller kind ``oscillator``: a van der Pol frequency observer commanding a servoed coordinate.

The controller (``oscillator_ctrl.{h,c}.in``) advances the observer x'' − ε(1 − x'²)x' + Ω²x = K y by one
Runge–Kutta–Gill step per sample (y read from the measured state with design.json's weights, held over the step)
and commands the servo's set point u = center − s γ x x' (s = ±1 by the law) or, open loop, center + a sin 2πft,
clipped to the actuator's stroke. ``ctrl_step`` has the contract of every kind (``<p>_ctrl_status_t``, the same
names and values as lq_servo's and lqr's): t and every entry of x are checked, and y against the model's option
``measurement_bound`` (a physically impossible sample: REJECTED_MEASUREMENT; without the option only NaN and
infinities are refused); a rejected sample holds the last accepted command and changes no state, except that an
observer state that is no longer finite is reset to its configured start (the sample is then rejected too, and
``st->resets`` counted: no status of its own, so that the enum stays the one of every kind); a clipped command
is SATURATED; Ts <= 0 is NO_PERIOD (the observer not advanced).

The simulation driver (``oscillator_sim.c.in``) runs it on the servo-actuated plant of :mod:`underact.codegen.actuator`
through every scenario of model.json, with the scenarios' optional settings (law and law switches, controller
options, parameters, measurement noise and bias, impulses) as ``KEY=VALUE`` settings that the command line can
extend; it refuses parameters that ``<p>_params_check`` refuses, goes on through rejected samples (counting them)
and stops on any other status but OK and SATURATED. Python prints the tables, the observed combination and the
settings; the arithmetic is in the templates.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from underact.base import kinds, text
from underact.codegen import actuator, indices, layout_ctrl
from underact.codegen.artefacts import DesignArtefact
from underact.codegen.controller import lit, variant_symbol
from underact.codegen.emit_common import template, template_parts
from underact.codegen.errors import ArtefactError
from underact.codegen.kinds import KindContext, identity, index_blocks
from underact.codegen.layout import HeaderLayout
from underact.codegen.printer import RealCPrinter, real_literal
from underact.derive import spec_json

#: The configuration fields of the kind that ``opt.NAME=V`` may set (model options with these names go there), and
#: the driver's open-loop settings (the scenario law ``OPEN_LOOP``: u = center + amplitude sin 2πft, in the driver).
OPTION_FIELDS = ("Ts", "K", "eps", "Omega", "gamma", "x0", "x_dot0", "center", "u_min", "u_max", "measurement_bound")
OPEN_LOOP_FIELDS = ("open_loop_frequency_hz", "open_loop_amplitude")
#: The driver's open-loop mode, a law name of the scenarios and the driver's command line but not of the controller.
OPEN_LOOP = ("OPEN_LOOP", 0)


#: The laws of the kind, name → C number, the default first (kinds/oscillator/design.py LAWS, in design.json).
#: This kind's package: its templates are in its folder's templates/.
PACKAGE = "underact.kinds.oscillator"
LAWS = kinds.get("oscillator").laws


def laws(design: dict[str, Any]) -> tuple[tuple[str, int], ...]:
    """The laws design.json lists (``controller.laws``), which must be :data:`LAWS`."""
    got = tuple((str(n), int(v)) for n, v in design["controller"]["laws"])
    if got != LAWS:
        raise ArtefactError(f"design.json lists the laws {got}; this codegen emits {LAWS}; regenerate it with "
                            "`underact synth`")
    return got


def law_macros(design: dict[str, Any]) -> tuple[tuple[str, int], ...]:
    """``<P>_LAW_PUMP``, ``<P>_LAW_DAMP`` (without the prefix) and their numbers, as design.json lists them."""
    return tuple((f"LAW_{n}", v) for n, v in laws(design))


def variant_macros(design: DesignArtefact) -> tuple[tuple[str, int], ...]:
    """``<P>_CTRL_TS0_02``, … (without the prefix): design.json's controller.sample_times in order."""
    ts = [float(t) for t in design.doc["controller"]["sample_times"]]
    return tuple((variant_symbol(f"Ts{t!r}"), i) for i, t in enumerate(ts))


def csv_columns(ctx: KindContext) -> list[str]:
    """The columns of the driver's CSV, in order (what the sim part reads)."""
    m = ctx.model
    states = [s.name for s in (*m.x, *m.xd)]
    coord = ctx.design_doc["controller"]["command"]["coordinate"]
    return (["t"] + [f"x.{s}" for s in states] + [f"u.{coord}", f"servo.{coord}"] + [f"input.{s.name}" for s in m.u]
            + [f"meas.{s}" for s in states] + ["obs.x", "obs.x_dot", "law", "energy"])


def _check(ctx: KindContext) -> dict[str, Any]:
    d = ctx.design_doc
    if d.get("kind") != "oscillator":
        raise ArtefactError(f"design.json is of kind {d.get('kind')!r}, not 'oscillator'; regenerate it with "
                            "`underact synth`")
    c = d["controller"]
    names = [s.name for s in (*ctx.model.x, *ctx.model.xd)]
    bad = sorted(set(c["observer"]["observe"]) - set(names))
    coord = c["command"]["coordinate"]
    servoed = [a.coordinate.name for a in actuator.servoed(ctx.model).actuators]
    if bad or coord not in servoed or len(servoed) != 1:
        raise ArtefactError(f"design.json observes {bad or 'known states'} and commands {coord!r}, but model.json has "
                            f"the states {names} and the actuated coordinates {servoed}; regenerate with "
                            "`underact synth`")
    return c


def measurement_bound(ctl: dict[str, Any]) -> float | None:
    """The model's option ``measurement_bound`` (|y| beyond it is no real sample), or None when it declares none.

    Refused unless finite and positive: a zero or NaN bound would reject every sample.
    """
    v = ctl.get("options", {}).get("measurement_bound")
    if v is None:
        return None
    b = float(v)
    if not (math.isfinite(b) and b > 0.0):
        raise ArtefactError(f"design.json's controller option measurement_bound is {v!r}; it must be a finite "
                            "positive number (the largest |y| a real sample can have); correct the model's option")
    return b


def _lit(macro: str, v: float) -> str:
    return ("(-" if v < 0 else "") + f"{macro}R({real_literal(abs(float(v)))})" + (")" if v < 0 else "")


def _settings(ctx: KindContext, law_names: list[str]) -> list[tuple[str, str, str]]:
    """(name, description, settings) of every scenario; the default regulation run when the model has none."""
    m = ctx.model
    by_name = {s.name: s for s in (*m.x, *m.xd)}
    declared = spec_json.read_scenarios(m.doc, by_name)
    out = []
    if not declared:
        sc0 = ctx.spec.scenarios[0]
        x0 = " ".join(f"x0.{s.name}={v!r}" for s, v in zip((*m.x, *m.xd), sc0.x0, strict=True))
        return [(sc0.name, sc0.description, f"duration={sc0.duration!r} step={sc0.step!r} {x0}")]
    for sc in declared:
        laws_used = [sc.law] * bool(sc.law) + [law for _, law in sc.law_switches]
        unknown = [law for law in laws_used if law not in law_names] + \
            [k for k in sc.controller_options if k not in OPTION_FIELDS + OPEN_LOOP_FIELDS]
        if unknown:
            raise ArtefactError(f"scenario {sc.name!r} uses {unknown}, which the oscillator kind does not have (laws "
                                f"{law_names}, options {list(OPTION_FIELDS)}); correct the model's scenario")
        tok = [f"duration={sc.duration!r}", f"step={sc.step!r}"]
        tok += [f"law={sc.law}"] * bool(sc.law)
        tok += [f"x0.{s.name}={float(v)!r}" for s, v in sc.initial.items()]
        tok += [f"opt.{k}={float(v)!r}" for k, v in sorted(sc.controller_options.items())]
        tok += [f"param.{s.name}={float(v)!r}" for s, v in sc.parameter_overrides.items()]
        tok += [f"noise.{s.name}={float(v)!r}" for s, v in sc.measurement_noise.items()]
        tok += [f"bias.{s.name}={float(v)!r}" for s, v in sc.measurement_bias.items()]
        tok += [f"impulse={i.time!r}:{i.state.name}:{i.change!r}" for i in sc.impulses]
        tok += [f"switch={t!r}:{law}" for t, law in sc.law_switches]
        tok += [f"seed={sc.seed}"] * (sc.seed != 1)
        out.append((sc.name, sc.description, " ".join(tok)))
    return out


def _bound_doc(ctl: dict[str, Any]) -> str:
    bound = measurement_bound(ctl)
    if bound is None:
        return "the largest finite real: the model declares no bound (only a NaN or infinite y is rejected)"
    return f"{real_literal(bound)}, the model's option measurement_bound (in y's units)"


def layout(ctx: KindContext) -> tuple[HeaderLayout, ...]:
    """What ``<p>_ctrl.h`` declares, as data (the manifest's); the kind has no batch API."""
    m, c = ctx.model, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    ctl = _check(ctx)
    obs = ctl["observer"]
    return (layout_ctrl.oscillator(
        p, P, nx=len(m.x) + len(m.xd), nu=1, bound_doc=_bound_doc(ctl),
        observed_doc=text.c_comment(" + ".join(f"{w:g} {k}" for k, w in obs["observe"].items())),
        identity=indices.ctrl_identity(p, P).functions),)


def emit(ctx: KindContext) -> dict[str, str]:
    """``<p>_ctrl.h``, ``<p>_ctrl.c`` and ``<p>_sim.c``."""
    m, c = ctx.model, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    ctl = _check(ctx)
    states = [*m.x, *m.xd]
    obs, cmd = ctl["observer"], ctl["command"]
    lw = laws(ctx.design_doc)
    ts = [float(t) for t in ctl["sample_times"]]
    variant_labels = [f"Ts{t!r}" for t in ts]
    cc = dict(prefix=p, PREFIX=P, NX=len(states), NU=1, NV=len(ts))
    y = sum((sp.Integer(int(w)) if float(w).is_integer() else sp.Float(w)) * sp.Symbol(k, real=True)
            for k, w in obs["observe"].items())
    printer = RealCPrinter(names={sp.Symbol(s.name, real=True): f"x[{i}]" for i, s in enumerate(states)},
                           macro_prefix=c.ctrl_macro)
    unused = "" if obs["observe"] else "  (void)x;\n"
    defaults = {"K": obs["K"], "eps": obs["eps"], "Omega": obs["Omega"], "gamma": cmd["gamma"], "x0": obs["x0"],
                "x_dot0": obs["x_dot0"], "center": cmd["center"], "u_min": cmd["limits"][0], "u_max": cmd["limits"][1]}
    default_lines = [f"  cfg->{k} = {lit(c, v)};" for k, v in defaults.items()]
    bound = measurement_bound(ctl)
    if bound is None:
        default_lines.append(f"  cfg->measurement_bound = {c.ctrl_macro}HUGE; /* the model declares no bound */")
        bound_doc = "the largest finite real: the model declares no bound (only a NaN or infinite y is rejected)"
    else:
        default_lines.append(f"  cfg->measurement_bound = {lit(c, bound)};")
        bound_doc = f"{real_literal(bound)}, the model's option measurement_bound (in y's units)"
    gill = "\n".join(f"#define {P}_GILL_{n} {_lit(c.ctrl_macro, v)}"
                     for n, v in ctl["integrator"]["coefficients"].items())
    coord = next(e for e in indices.reduced_state(m) if e.name == cmd["coordinate"])
    command = indices.Entry(coord.name, 0, coord.unit, f"set point of {coord.name}"
                            + (f" ({coord.meaning})" if coord.meaning else ""))
    ids = identity(ctx)
    files = {
        f"{p}_ctrl.h": template("oscillator_ctrl.h.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.oscillator.emit", "oscillator_ctrl.h.in"), **ids,
            index_defines=index_blocks(ctx, commands=[command]),
            state_doc=text.c_comment(", ".join(s.name for s in states)), command_doc=text.c_comment(cmd["coordinate"]),
            observed_doc=text.c_comment(" + ".join(f"{w:g} {k}" for k, w in obs["observe"].items())),
            bound_doc=bound_doc, **layout_ctrl.ctrl_text(layout(ctx)[0]),
            UNKNOWN_LAW=layout_ctrl.OSCILLATOR_UNKNOWN_LAW,
            variant_defines="\n".join(f"#define {P}_CTRL_{variant_symbol(lab)} {i}  /* Ts = {real_literal(t)} s */"
                                      for i, (lab, t) in enumerate(zip(variant_labels, ts, strict=True))),
            law_defines="\n".join(f"#define {P}_LAW_{n} {v if v >= 0 else f'({v})'}" for n, v in lw)),
        f"{p}_ctrl.c": template("oscillator_ctrl.c.in", package=PACKAGE).substitute(
            cc, provenance=ctx.prov("underact.kinds.oscillator.emit", "oscillator_ctrl.c.in"), gill=gill, **ids,
            sample_times=", ".join(lit(c, t) for t in ts),
            law_check=" && ".join(f"law != {P}_LAW_{n}" for n, _ in lw),
            law_check_cfg=" && ".join(f"cfg->law != {P}_LAW_{n}" for n, _ in lw),
            defaults="\n".join(default_lines),
            observed_body=f"{unused}  return {printer.doprint(y)};"),
        f"{p}_sim.c": _sim(ctx, lw, variant_labels),
    }
    return files


def _sim(ctx: KindContext, lw: tuple[tuple[str, int], ...], variant_labels: list[str]) -> str:
    m, c = ctx.model, ctx.c
    P, p = c.macro.rstrip("_"), c.prefix
    states = [s.name for s in (*m.x, *m.xd)]
    modes = (*lw, OPEN_LOOP)
    scs = _settings(ctx, [n for n, _ in modes])
    servo = actuator.servoed(m)
    params = [q.name for q in m.parameters]
    x_op = ctx.design_doc["operating_point"]["x"]
    return template_parts("oscillator_sim.c.in", "oscillator_sim_main.c.in", package=PACKAGE).substitute(
        prefix=p, PREFIX=P, NX=len(states), NA=len(servo.actuators), NU=len(m.u), NSC=len(scs), NLAWS=len(modes),
        provenance=ctx.prov("underact.kinds.oscillator.emit", "oscillator_sim.c.in + oscillator_sim_main.c.in"),
        ol_frequency=real_literal(float(ctx.design_doc["controller"]["command"]["open_loop"]["frequency_hz"])),
        ol_amplitude=real_literal(float(ctx.design_doc["controller"]["command"]["open_loop"]["amplitude"])),
        two_pi=real_literal(2 * math.pi),
        scenario_list=text.c_comment(" | ".join(n for n, _, _ in scs)),
        law_list=text.c_comment(" | ".join(n for n, _ in modes)), state_list=text.c_comment(" ".join(states)),
        scenario_doc="\n".join(f" *   {text.c_comment(f'{n}: {d}')}\n *     {text.c_comment(s)}" for n, d, s in scs),
        scenario_names=", ".join(f'"{text.c_string(n)}"' for n, _, _ in scs),
        scenario_settings=",\n".join(f'  "{text.c_string(s)}"' for _, _, s in scs),
        state_names=", ".join(f'"{text.c_string(s)}"' for s in states),
        law_names=", ".join(f'"{text.c_string(n)}"' for n, _ in modes),
        law_numbers=", ".join(str(v) for _, v in modes),
        variant_names=", ".join(f'"{text.c_string(v)}"' for v in variant_labels),
        servo_rows=", ".join(str(i) for i in servo.rows), x_op=", ".join(real_literal(float(v)) for v in x_op),
        param_fields="\n".join(f'  if (strcmp(name, "{text.c_string(n)}") == 0) return &p->{n};' for n in params),
        option_fields="\n".join(f'  if (strcmp(name, "{n}") == 0) return &c->{n};' for n in OPTION_FIELDS),
        csv_header=text.c_string(",".join(csv_columns(ctx))),
    )
