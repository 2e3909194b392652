"""Checks of a model's optional declarations (derive/spec.py) against its derivation, before anything is written.

Each failure is a :class:`~derive.errors.ModelError` whose message names the declaration, the cause and the fix.
"""

from __future__ import annotations

import keyword
import math
import re
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING

import sympy as sp

from underact.base import limits, text
from underact.derive.engine import DerivedModel
from underact.derive.errors import DimensionError, ModelError, UnboundSymbolError
from underact.derive.spec import (
    CONTROLLER_KINDS,
    DEFAULT_STEP,
    Choice,
    Controller,
    Distribution,
    Normal,
    Quantity,
    Scenario,
    Sweep,
    Uniform,
)
from underact.derive.trig import is_zero

if TYPE_CHECKING:
    from underact.derive.model import MechanicalModel, Parameter

#: C keywords (C99 and C11) and names the generated C itself uses as identifiers: a model may not be called so.
C_RESERVED = frozenset("""
auto break case char const continue default do double else enum extern float for goto if inline int long register
restrict return short signed sizeof static struct switch typedef union unsigned void volatile while _Bool _Complex
_Imaginary _Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local main
""".split())

_IDENTIFIER = re.compile(r"^[a-z][a-z0-9_]*$")


def check_name(name: str) -> None:
    """A model name is a lower-case C identifier, not a keyword: it prefixes every generated C symbol."""
    if not _IDENTIFIER.fullmatch(name) or name in C_RESERVED or keyword.iskeyword(name) or "__" in name:
        said = text.preview(name) if isinstance(name, str) else repr(name)
        raise ModelError(f"model name {said} is not usable as a C symbol prefix; use lower-case letters, digits "
                         "and single underscores, starting with a letter, and not a C keyword (e.g. 'my_model')")


def _finite(what: str, v: object) -> None:
    """``v`` is a finite real number (not a boolean, not a string)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ModelError(f"{what} = {v!r} is not a finite number; give a finite value")


def _check_scenario_numbers(sc: Scenario, positive: set[sp.Symbol]) -> None:
    """Every number of a scenario is finite; an override of a parameter declared positive is > 0."""
    what = f"scenario {sc.name!r}"
    for field_name, table in (("initial", sc.initial), ("parameter_overrides", sc.parameter_overrides),
                              ("measurement_noise", sc.measurement_noise),
                              ("measurement_bias", sc.measurement_bias), ("controller_options", sc.controller_options)):
        for k, v in table.items():
            _finite(f"{what}: {field_name}[{k}]", v)
    for k, v in sc.parameter_overrides.items():
        if k in positive and not v > 0:
            raise ModelError(f"{what}: parameter_overrides[{k}] = {v!r}, but {k} is declared positive; give a value "
                             "> 0")
    for t, _ in sc.law_switches:
        _finite(f"{what}: a law switch time", t)
    for i in sc.impulses:
        _finite(f"{what}: an impulse time", i.time)
        _finite(f"{what}: the impulse on {i.state}", i.change)
    if isinstance(sc.seed, bool) or not isinstance(sc.seed, int) or not 0 <= sc.seed < 2**53:
        raise ModelError(f"{what}: seed {sc.seed!r} is not a whole number in 0..2^53 - 1; give e.g. seed=1")


def _weight_shape(what: str, w: object, n: int) -> None:
    if w is None:
        return
    rows = list(w)  # type: ignore[call-overload]
    for r in rows:
        for v in (r if isinstance(r, (tuple, list)) else (r,)):
            _finite(f"{what} entry", v)
    if rows and isinstance(rows[0], (tuple, list)):
        shape = (len(rows), len(rows[0]))
        if shape != (n, n) or any(len(r) != n for r in rows):
            raise DimensionError(what, expected=(n, n), actual=shape, fix="give an n×n matrix or its n diagonal values")
    elif len(rows) != n:
        raise DimensionError(what, expected=(n,), actual=(len(rows),), fix="give one diagonal value per entry")


def _check_outlier_bounds(c: Controller, state: list[sp.Symbol]) -> None:
    """``controller.outlier_bounds``: states of the reduced state the controller reads, finite positive bounds."""
    if not isinstance(c.outlier_bounds, Mapping):
        raise ModelError(f"controller.outlier_bounds is a {type(c.outlier_bounds).__name__}; give a dict state "
                         "symbol -> bound, e.g. {theta: 1.0}")
    if not c.outlier_bounds:
        return
    if c.kind == "oscillator":
        raise ModelError("controller.outlier_bounds is for the state-feedback kinds (lq_servo, lqr); the oscillator "
                         "kind bounds its observed combination: give options={'measurement_bound': ...} instead")
    names = ", ".join(x.name for x in state)
    for s, v in c.outlier_bounds.items():
        if s not in set(state):
            raise ModelError(f"controller.outlier_bounds names {s}, which is not a state of the reduced state "
                             f"({names}); key it by one of those symbols")
        if s in c.excluded:
            raise ModelError(f"controller.outlier_bounds bounds {s}, which controller.excluded leaves out of the "
                             "design (the controller never reads it); remove one of the two")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(float(v)) and float(v) > 0):
            raise ModelError(f"controller.outlier_bounds[{s}] is {v!r}; it must be a finite positive number (the "
                             f"largest |{s} - operating value| a real sample can have), e.g. 10.0")


def check(d: DerivedModel) -> None:
    """Every declaration of ``d.model`` is consistent with the derivation."""
    m = d.model
    check_name(m.name)
    params = set(m.parameter_symbols)
    pos, vel = list(d.x), list(d.xd)
    state = set(pos) | set(vel)
    names = ", ".join(s.name for s in [*pos, *vel])
    c = m.controller
    if c is not None:
        if c.kind is not None and c.kind not in CONTROLLER_KINDS:
            raise ModelError(f"controller kind {c.kind!r} is unknown; use one of {', '.join(CONTROLLER_KINDS)} "
                             "(or None for the default)")
        for option, v in c.options.items():
            _finite(f"controller option {option}", v)
        bad_ts = [t for t in c.sample_times if not (isinstance(t, (int, float)) and 0.0 < float(t) < 1e3)]
        if bad_ts:
            raise ModelError(f"controller sample_times {bad_ts} are not finite positive seconds; give e.g. (0.01,)")
        for s in c.excluded:
            if s not in set(pos):
                raise ModelError(f"controller.excluded names {s}, which is not a position coordinate of the reduced "
                                 f"state ({', '.join(x.name for x in pos)})")
        kept = len(pos) + len(vel) - len(c.excluded)
        _check_outlier_bounds(c, pos + vel)
        ny = len(m.outputs)
        kind = c.kind or ("lq_servo" if ny == len(m.inputs) else "lqr")
        if kind != "oscillator":
            _weight_shape("controller.Q", c.Q, kept + (ny if kind == "lq_servo" else 0))
            _weight_shape("controller.R", c.R, len(m.inputs))
        if kind == "lq_servo":
            _check_servo_options(c)
        if c.reference is not None:
            r = c.reference
            rparams = {p.symbol for p in r.parameters}
            for s, e in r.r.items():
                if s not in set(pos):
                    raise ModelError(f"the reference sets {s}, which is not a position coordinate of the reduced "
                                     f"state ({', '.join(x.name for x in pos)})")
                extra = sorted(x.name for x in sp.sympify(e).free_symbols - params - rparams - {r.time})
                if extra:
                    raise UnboundSymbolError(f"the reference of {s}", extra, by="model")
            for p in r.parameters:
                v = sp.sympify(p.value)
                if v.free_symbols or not v.is_finite:
                    raise ModelError(f"reference parameter {p.symbol} needs a finite number as its value, not {v}")
    for sc in m.scenarios:
        if not re.match(r"^[A-Za-z][A-Za-z0-9_.]*$", sc.name):
            raise ModelError(f"scenario name {sc.name!r}: use letters, digits, '_' and '.'")
        unknown = sorted(s.name for s in sc.initial if s not in state)
        if unknown:
            raise ModelError(f"scenario {sc.name!r} sets {', '.join(unknown)}, which are not states of the reduced "
                             f"model ({names})")
        problem = limits.run_problem(sc.duration, sc.step)
        if problem is not None:
            raise ModelError(f"scenario {sc.name!r}: {problem}")
        _check_scenario_numbers(sc, {p.symbol for p in m.parameters if p.symbol.is_positive})
    frames = {k: R for k, R in m.constraint_frames.items()}
    for f, i in m.contact_normals.items():
        if f not in frames:
            raise ModelError(f"contact_normals names frame {f!r}, which is not among the constraint frames "
                             f"({', '.join(sorted(frames)) or 'none'})")
        if not 0 <= int(i) < frames[f].rows:
            raise ModelError(f"contact_normals[{f!r}] = {i} is not a component of that frame's force "
                             f"(0..{frames[f].rows - 1})")
    _check_quantities(d)
    _check_actuators(d)
    _check_scenario_options(d)
    _check_sweeps(d)
    _check_inverse(d)
    for pl in m.printed_linearisations:
        k, nu = len(pos), len(m.inputs)
        for what, mat, shape in (("mass", pl.mass, (k, k)), ("stiffness", pl.stiffness, (k, k)),
                                 ("input_matrix", pl.input_matrix, (k, nu))):
            if mat.shape != shape:
                raise DimensionError(f"printed linearisation {pl.name!r} {what}", expected=shape,
                                     actual=tuple(mat.shape))
            extra = sorted(s.name for s in mat.free_symbols - params)
            if extra:
                raise UnboundSymbolError(f"printed linearisation {pl.name!r} {what}", extra, by="model")


def _parameter_text(what: str, p: Parameter) -> Iterator[tuple[str, object, text.FieldClass]]:
    yield f"{what} name", getattr(p.symbol, "name", p.symbol), text.IDENTIFIER
    yield f"the unit of {what} {p.symbol}", p.unit, text.UNIT
    yield f"the meaning of {what} {p.symbol}", p.meaning, text.LINE
    yield f"the source of {what} {p.symbol}", p.source, text.TEXT


def _text_fields(m: MechanicalModel) -> Iterator[tuple[str, object, text.FieldClass]]:
    """(what, value, class) of every text field of a model declaration: what reaches the generated files."""
    t = text
    yield "model name", m.name, t.IDENTIFIER
    yield f"the title of model {m.name!r}", m.title, t.LINE
    yield f"the source of model {m.name!r}", m.source, t.TEXT
    for i, n in enumerate(m.notes):
        yield f"note {i} of model {m.name!r}", n, t.PARAGRAPHS
    for p in m.parameters:
        yield from _parameter_text("parameter", p)
    syms = [*m.q, *m.qd, *m.inputs]
    if m.control is not None:
        syms += list(m.control.x)
        yield from ((f"the meaning of control variable {s}", w, t.LINE) for s, w in zip(m.control.x, m.control.meaning,
                                                                                       strict=False))
    if m.null_space is not None:
        syms += list(m.null_space.speeds)
        yield from ((f"the meaning of speed {s}", w, t.LINE) for s, w in zip(m.null_space.speeds,
                                                                            m.null_space.meaning, strict=False))
    yield from (("coordinate, velocity or input name", getattr(s, "name", s), t.IDENTIFIER) for s in syms)
    for what, keys in (("output", m.outputs), ("constraint frame", m.constraint_frames),
                       ("contact_normals frame", m.contact_normals)):
        yield from ((f"{what} name", k, t.IDENTIFIER) for k in keys)
    for entry in m.audit:
        yield "the label of an audit entry", entry.label, t.LINE
        yield f"the note of audit entry {text.preview(str(entry.label))}", entry.note, t.PARAGRAPHS
    c = m.controller
    if c is not None:
        yield "controller.source", c.source, t.TEXT
        yield from ((f"the reason controller.excluded gives for {s}", why, t.TEXT) for s, why in c.excluded.items())
        yield from (("a controller option name", k, t.NAME) for k in c.options)
        if c.reference is not None:
            for p in c.reference.parameters:
                yield from _parameter_text("reference parameter", p)
    for sc in m.scenarios:
        yield "scenario name", sc.name, t.NAME
        yield f"the description of scenario {sc.name!r}", sc.description, t.TEXT
        yield from ((f"a law name of scenario {sc.name!r}", law, t.IDENTIFIER)
                    for law in [sc.law] * bool(sc.law) + [law for _, law in sc.law_switches])
        yield from ((f"a controller option name of scenario {sc.name!r}", k, t.NAME) for k in sc.controller_options)
    for pl in m.printed_linearisations:
        yield "printed linearisation name", pl.name, t.NAME
        yield f"the label of printed linearisation {pl.name!r}", pl.label, t.LINE
        yield f"the note of printed linearisation {pl.name!r}", pl.note, t.TEXT
    for a in m.actuators:
        yield f"the description of the actuator on {a.coordinate}", a.description, t.TEXT
        for p in a.parameters:
            yield from _parameter_text(f"parameter of the actuator on {a.coordinate}:", p)
    for key, q in m.quantities.items():
        yield "a quantities key", key, t.IDENTIFIER
        if isinstance(q, Quantity):  # anything else is refused by _check_quantities, with the fix
            yield f"quantities[{key!r}].unit", q.unit, t.UNIT
            yield f"quantities[{key!r}].meaning", q.meaning, t.LINE
    for sw in m.sweeps:
        if not isinstance(sw, Sweep):
            continue  # refused by _check_sweeps
        yield "sweep name", sw.name, t.NAME
        yield f"the description of sweep {sw.name!r}", sw.description, t.TEXT
        yield f"the scenario of sweep {sw.name!r}", sw.scenario, t.OPTIONAL_NAME
        yield f"the law of sweep {sw.name!r}", sw.law, t.OPTIONAL_NAME
        for k, u in sw.units.items():
            yield f"a units key of sweep {sw.name!r}", k, t.IDENTIFIER
            yield f"units[{k!r}] of sweep {sw.name!r}", u, t.UNIT
        yield from ((f"a controller option name of sweep {sw.name!r}", k, t.NAME) for k in sw.controller_options)


def check_text(m: MechanicalModel) -> None:
    """Every text field of ``m`` is fit for the generated files (:mod:`underact.base.text`).

    Length, characters, no comment delimiter, trigraph or line splice; the first field that is not fit is a
    :class:`ModelError` naming it and the fix.
    """
    for what, value, cls in _text_fields(m):
        text.check(value, cls, field=what, error=ModelError)


def _check_quantities(d: DerivedModel) -> None:
    """``MechanicalModel.quantities`` names declared symbols and outputs, each with a unit of one line."""
    m = d.model
    known = [s.name for s in (*d.q, *d.x, *d.qd, *d.xd, *d.u)] + list(m.outputs)
    for key, q in m.quantities.items():
        if key not in known:
            raise ModelError(f"quantities names {key!r}, which is no coordinate, velocity, input or output of model "
                             f"{m.name!r} ({', '.join(dict.fromkeys(known))}); correct the key")
        if not isinstance(q, Quantity):
            raise ModelError(f"quantities[{key!r}] is a {type(q).__name__}; give Quantity(unit, meaning)")
        if not (isinstance(q.unit, str) and q.unit.strip()):
            raise ModelError(f"quantities[{key!r}] has the unit {q.unit!r}; give a unit such as 'm', 'rad' or '1'")


def _check_inverse(d: DerivedModel) -> None:
    m = d.model
    cv = m.control
    if cv is None or cv.x_of_q is None:
        return
    if cv.x_of_q.shape != (len(cv.x), 1):
        raise DimensionError("control.x_of_q", expected=(len(cv.x), 1), actual=tuple(cv.x_of_q.shape),
                             fix="x_c(q) gives every control variable")
    extra = sorted(s.name for s in cv.x_of_q.free_symbols - set(m.q) - set(m.parameter_symbols))
    if extra:
        raise UnboundSymbolError("control.x_of_q", extra, by="model")
    back = cv.x_of_q.subs(dict(zip(m.q, cv.q_of_x, strict=True)))
    bad = [f"{s.name}: {sp.simplify(e - s)}" for s, e in zip(cv.x, back, strict=True) if not is_zero(e - s)]
    if bad:
        raise ModelError(f"control.x_of_q is not the inverse of q_of_x: x_c(q(x_c)) − x_c = {'; '.join(bad)}; "
                         "correct x_of_q so that it maps q(x_c) back to x_c")


def _check_actuators(d: DerivedModel) -> None:
    """Each actuator servoes a position of the reduced state and supplies an input that acts on its row alone."""
    m = d.model
    pos = list(d.x)
    taken = {s.name for s in [*m.parameter_symbols, *m.q, *m.qd, *m.inputs, *d.x, *d.xd]}
    seen: set[sp.Symbol] = set()
    for a in m.actuators:
        what = f"actuator on {a.coordinate}"
        if a.coordinate not in pos:
            raise ModelError(f"{what}: {a.coordinate} is not a position coordinate of the reduced state "
                             f"({', '.join(s.name for s in pos)}); servo one of those")
        if a.input not in m.inputs:
            raise ModelError(f"{what}: {a.input} is not an input of the model ({', '.join(s.name for s in m.inputs)})")
        if a.coordinate in seen or a.input in seen:
            raise ModelError(f"{what}: the coordinate or the input {a.input} is already driven by another actuator")
        seen |= {a.coordinate, a.input}
        i, j = pos.index(a.coordinate), list(d.u).index(a.input)
        if not is_zero(d.x_kinematics[i] - d.xd[i]):
            raise ModelError(f"{what}: the velocity of {a.coordinate} is {d.x_kinematics[i]}, not a state; a position "
                             "servo needs a coordinate whose velocity is in the reduced state")
        column = d.B_c[:, j]
        others = [pos[k].name for k in range(len(pos)) if k != i and not is_zero(column[k])]
        if others or is_zero(column[i]):
            raise ModelError(f"{what}: the column of B_c for {a.input} is {list(column)}; the input must act on the "
                             f"row of {a.coordinate} alone (it also acts on {', '.join(others) or 'nothing'}) so that "
                             "the servo's acceleration determines it")
        for p in a.parameters:
            v = sp.sympify(p.value)
            if p.symbol.name in taken:
                raise ModelError(f"{what}: parameter name {p.symbol.name!r} is already used by the model; rename it")
            taken.add(p.symbol.name)
            if v.free_symbols or not v.is_finite or not (float(v) > 0 or (p is a.damping and float(v) >= 0)):
                raise ModelError(f"{what}: parameter {p.symbol.name} = {v} must be a finite positive number "
                                 "(the damping may be 0)")


#: The lq_servo kind's options (synth/inversion.py reads them): opt-in to the periodic stable inversion (law
#: 46+FF), the most harmonics it may use, and the residual it must reach.
SERVO_OPTIONS = ("feedforward", "feedforward_max_harmonics", "feedforward_tolerance")


def _check_servo_options(c: Controller) -> None:
    """The lq_servo options: known names, feedforward 0 or 1 with a reference, harmonics 1..64, 0 < tolerance < 1."""
    unknown = sorted(set(c.options) - set(SERVO_OPTIONS))
    if unknown:
        raise ModelError(f"controller options {unknown} are not options of the lq_servo kind "
                         f"({', '.join(SERVO_OPTIONS)}); remove them")
    o = {k: float(v) for k, v in c.options.items()}
    ff = o.get("feedforward", 0.0)
    if ff not in (0.0, 1.0):
        raise ModelError(f"controller option feedforward = {ff:g}: give 1 (law 46+FF, periodic stable inversion) or 0")
    if ff == 1.0 and c.reference is None:
        raise ModelError("controller option feedforward = 1 needs a periodic reference (Controller.reference); "
                         "declare one or drop the option")
    h = o.get("feedforward_max_harmonics", 24.0)
    if not (h == int(h) and 1 <= h <= 64):
        raise ModelError(f"controller option feedforward_max_harmonics = {h:g}: give an integer from 1 to 64")
    tol = o.get("feedforward_tolerance", 1e-9)
    if not (0.0 < tol < 1.0):
        raise ModelError(f"controller option feedforward_tolerance = {tol:g}: give a number between 0 and 1")


def _check_scenario_options(d: DerivedModel) -> None:
    """The optional fields of each scenario name declared states, parameters, options and times in the run."""
    m = d.model
    state = set(d.x) | set(d.xd)
    params = set(m.parameter_symbols) | {p.symbol for a in m.actuators for p in a.parameters}
    options = set(m.controller.options) if m.controller is not None else set()
    for sc in m.scenarios:
        what = f"scenario {sc.name!r}"
        laws = [sc.law] * bool(sc.law) + [law for _, law in sc.law_switches]
        bad = [law for law in laws if not re.match(r"^[A-Z][A-Z0-9_]*$", law)]
        if bad:
            raise ModelError(f"{what}: law names {bad} must be upper-case C identifiers (e.g. 'DAMP')")
        times = [t for t, _ in sc.law_switches] + [i.time for i in sc.impulses]
        if any(not 0.0 <= t <= sc.duration for t in times):
            raise ModelError(f"{what}: switch and impulse times {times} must lie in [0, {sc.duration}] s")
        for field_name, keys, allowed in (
                ("parameter_overrides", sc.parameter_overrides, params),
                ("measurement_noise", sc.measurement_noise, state), ("measurement_bias", sc.measurement_bias, state),
                ("impulses", [i.state for i in sc.impulses], state)):
            unknown = sorted(s.name for s in keys if s not in allowed)
            if unknown:
                raise ModelError(f"{what}: {field_name} names {', '.join(unknown)}, which the model does not declare "
                                 f"(allowed: {', '.join(sorted(s.name for s in allowed))})")
        unknown_opts = sorted(set(sc.controller_options) - options)
        if unknown_opts:
            raise ModelError(f"{what}: controller_options {unknown_opts} are not options of the model's controller "
                             f"({', '.join(sorted(options)) or 'none'})")
        if any(v < 0 for v in sc.measurement_noise.values()):
            raise ModelError(f"{what}: measurement noise is a standard deviation; give values >= 0")


#: A normal distribution is truncated at this many standard deviations (derive.spec.Normal; sweep samples so).
NORMAL_TRUNCATION = 6.0


def distribution_support(dist: Distribution) -> tuple[float, float]:
    """The smallest and largest value a distribution can give (a normal one truncated at ±6σ)."""
    if isinstance(dist, Uniform):
        return float(dist.low), float(dist.high)
    if isinstance(dist, Normal):
        return float(dist.mean) - NORMAL_TRUNCATION * float(dist.std), float(dist.mean) + NORMAL_TRUNCATION * float(
            dist.std)
    return min(float(v) for v in dist.values), max(float(v) for v in dist.values)


def _check_distribution(what: str, dist: object) -> tuple[float, float]:
    """A well-formed distribution (finite numbers, low < high, std > 0, values given); its support."""
    if not isinstance(dist, (Uniform, Normal, Choice)):
        raise ModelError(f"{what}: {dist!r} is no distribution; give Uniform(low, high), Normal(mean, std) or "
                         "Choice(values) from derive.spec")
    nums = ([dist.low, dist.high] if isinstance(dist, Uniform) else [dist.mean, dist.std]
            if isinstance(dist, Normal) else list(dist.values))
    if not nums or not all(isinstance(v, (int, float)) and math.isfinite(float(v)) for v in nums):
        raise ModelError(f"{what}: {dist} needs finite numbers (and Choice at least one value)")
    if isinstance(dist, Uniform) and not float(dist.low) < float(dist.high):
        raise ModelError(f"{what}: Uniform({dist.low}, {dist.high}) needs low < high")
    if isinstance(dist, Normal) and not float(dist.std) > 0:
        raise ModelError(f"{what}: Normal({dist.mean}, {dist.std}) needs std > 0")
    return distribution_support(dist)


def _describe(dist: Distribution) -> str:
    rel = ", relative" if dist.relative else ""
    if isinstance(dist, Uniform):
        return f"Uniform({dist.low:g}, {dist.high:g}{rel})"
    if isinstance(dist, Normal):
        return f"Normal({dist.mean:g}, {dist.std:g}{rel})"
    return f"Choice({', '.join(f'{v:g}' for v in dist.values)}{rel})"


def _check_sweeps(d: DerivedModel) -> None:
    """Each sweep names declared parameters, states, options, outputs and a scenario, and is physical.

    A parameter declared positive must stay above 0 over the whole range it is drawn from.
    """
    m = d.model
    state = set(d.x) | set(d.xd)
    actuator_params = {p.symbol: (p, a) for a in m.actuators for p in a.parameters}
    units = {p.symbol: p.unit for p in m.parameters} | {s: p.unit for s, (p, _) in actuator_params.items()}
    nominal = m.parameter_values() | {s: float(sp.sympify(p.value)) for s, (p, _) in actuator_params.items()}
    options = dict(m.controller.options) if m.controller is not None else {}
    scenarios = [s.name for s in m.scenarios]
    seen: set[str] = set()
    for sw in m.sweeps:
        what = f"sweep {sw.name!r}"
        if not isinstance(sw, Sweep) or not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", sw.name):
            raise ModelError(f"sweep name {getattr(sw, 'name', sw)!r}: use letters, digits and '_', starting with a "
                             "letter (it names build/<model>/sweep/<name>.parquet)")
        if sw.name in seen:
            raise ModelError(f"{what} is declared twice; give each sweep its own name")
        seen.add(sw.name)
        for sym, dist in sw.parameters.items():
            if sym not in nominal:
                raise ModelError(f"{what}: parameters names {sym}, which is no parameter of the model or its "
                                 f"actuators ({', '.join(sorted(s.name for s in nominal))})")
            lo, hi = _check_distribution(f"{what}: parameter {sym}", dist)
            base = nominal[sym]
            vals = (lo * base, hi * base) if dist.relative else (lo, hi)
            low = min(vals)
            damping = sym in actuator_params and actuator_params[sym][0] is actuator_params[sym][1].damping
            if (sym.is_positive or sym in actuator_params) and not (low > 0 or (damping and low >= 0)):
                bound = "at or above 0" if damping else "above 0"
                raise ModelError(f"{what}: {sym} drawn from {_describe(dist)} reaches {low:.6g} {units[sym]}, which "
                                 f"is non-physical ({sym} is declared positive); give a range that keeps it {bound}")
        if sw.sample_times is not None:
            lo, hi = _check_distribution(f"{what}: sample_times", sw.sample_times)
            if not isinstance(sw.sample_times, Choice) or sw.sample_times.relative:
                raise ModelError(f"{what}: sample_times must be a Choice of absolute seconds (the controller is "
                                 "designed once per distinct sample time)")
            if not (lo > 0 and hi < 1e3):
                raise ModelError(f"{what}: sample_times {list(sw.sample_times.values)} must be positive seconds "
                                 "below 1000")
        for name, dist in sw.controller_options.items():
            if name not in options:
                raise ModelError(f"{what}: controller_options names {name!r}, which is no option of the model's "
                                 f"controller ({', '.join(sorted(options)) or 'none'})")
            _check_distribution(f"{what}: controller option {name}", dist)
        for field_name, keys in (("noise", sw.noise), ("initial", sw.initial)):
            unknown = sorted(s.name for s in keys if s not in state)
            if unknown:
                raise ModelError(f"{what}: {field_name} names {', '.join(unknown)}, which are not states of the "
                                 f"reduced model ({', '.join(s.name for s in [*d.x, *d.xd])})")
        for sym, dist in sw.initial.items():
            _check_distribution(f"{what}: initial {sym}", dist)
        for sym, v in sw.noise.items():
            lo, _ = (_check_distribution(f"{what}: noise on {sym}", v) if not isinstance(v, (int, float))
                     else (float(v), float(v)))
            if not (math.isfinite(lo) and lo >= 0):
                raise ModelError(f"{what}: noise on {sym} is a standard deviation, {lo:g} < 0; give values >= 0")
        dists = [*sw.parameters.values(), *sw.controller_options.values(), *sw.initial.values(),
                 *(v for v in sw.noise.values() if not isinstance(v, (int, float)))]
        dists += [sw.sample_times] if sw.sample_times is not None else []
        if sw.runs is None:
            if not dists or not all(isinstance(x, Choice) for x in dists):
                raise ModelError(f"{what}: runs=None makes a grid, which needs every distribution to be a Choice; "
                                 "give runs=N to draw N runs")
        elif not (isinstance(sw.runs, int) and 1 <= sw.runs <= 10_000_000):
            raise ModelError(f"{what}: runs must be a whole number from 1 to 10^7 (or None for a grid), not "
                             f"{sw.runs!r}")
        if not (isinstance(sw.seed, int) and 0 <= sw.seed < 2**63):
            raise ModelError(f"{what}: seed must be a whole number >= 0, not {sw.seed!r}")
        if sw.scenario and sw.scenario not in scenarios:
            raise ModelError(f"{what}: scenario {sw.scenario!r} is not declared ({', '.join(scenarios) or 'none'})")
        sc = next((x for x in m.scenarios if x.name == sw.scenario), m.scenarios[0] if m.scenarios else None)
        step = sc.step if sc is not None else DEFAULT_STEP
        if sw.duration is not None and not (isinstance(sw.duration, (int, float)) and step <= sw.duration < 1e7):
            raise ModelError(f"{what}: duration {sw.duration!r} must be a number of seconds from the plant step "
                             f"({step:g} s) to 1e7")
        if sw.duration is not None and (problem := limits.run_problem(sw.duration, step)) is not None:
            raise ModelError(f"{what}: {problem}")
        if sw.sample_times is not None:
            off = [t for t in sw.sample_times.values if abs(round(t / step) * step - t) > 1e-4 * t or t < step]
            if off:
                raise ModelError(f"{what}: sample_times {off} are not whole multiples of the scenario's plant step "
                                 f"{step:g} s; choose multiples of it")
        if sw.law and not re.match(r"^[A-Za-z0-9_]+$", sw.law):
            raise ModelError(f"{what}: law {sw.law!r} must be the driver's law name (letters, digits, '_')")
        names = {*m.outputs, *(s.name for s in [*d.x, *d.xd])}
        unknown_units = sorted(set(sw.units) - names)
        if unknown_units:
            raise ModelError(f"{what}: units names {', '.join(unknown_units)}, which are neither outputs nor states")
        for name, tol in sw.success.items():
            if name not in m.outputs:
                raise ModelError(f"{what}: success names output {name!r}; the outputs are "
                                 f"{', '.join(m.outputs) or 'none'}")
            if not (isinstance(tol, (int, float)) and math.isfinite(float(tol)) and float(tol) > 0):
                raise ModelError(f"{what}: the success tolerance of {name} must be a positive number, not {tol!r}")
