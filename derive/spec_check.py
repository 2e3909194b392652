"""Checks of a model's optional declarations (derive/spec.py) against its derivation, before anything is written.

The sweeps' checks are :mod:`underact.derive.sweep_check`'s, the text fields' (run before the derivation)
:mod:`underact.derive.spec_text`'s.

Each failure is a :class:`~derive.errors.ModelError` whose message names the declaration, the cause and the fix.
"""

from __future__ import annotations

import keyword
import math
import re
from collections.abc import Mapping

import sympy as sp

from underact.base import kinds, limits, text
from underact.derive import sweep_check
from underact.derive.derived import DerivedModel
from underact.derive.errors import DimensionError, ModelError, UnboundSymbolError
from underact.derive.spec import (
    Controller,
    Quantity,
    Scenario,
)
from underact.derive.sweep_check import NORMAL_TRUNCATION
from underact.derive.trig import is_zero

__all__ = ["C_RESERVED", "NORMAL_TRUNCATION", "check", "check_name"]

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
        declared = kinds.get(c.kind) if c.kind is not None else None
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
        kind = declared or kinds.get(kinds.default_controller(n_inputs=len(m.inputs), n_outputs=ny))
        if kind.weights is not None:
            _weight_shape("controller.Q", c.Q, kept + (ny if kind.weights == "state+outputs" else 0))
            _weight_shape("controller.R", c.R, len(m.inputs))
        if kind.options is not None:
            unknown = sorted(set(c.options) - set(kind.options))
            if unknown:
                raise ModelError(f"controller options {unknown} are not options of the {kind.name} kind "
                                 f"({', '.join(kind.options) or 'it has none'}); remove them")
        if kind.name == "lq_servo":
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
    sweep_check.check_sweeps(d)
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


def _check_servo_options(c: Controller) -> None:
    """The lq_servo options: feedforward 0 or 1 with a reference, harmonics 1..64, 0 < tolerance < 1."""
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
