"""The text fields of a model declaration, checked before the derivation (:mod:`underact.base.text`'s classes).

What reaches the generated files (names, units, meanings, sources, notes, descriptions) is listed once, by
:func:`text_fields`, and checked by :func:`check_text`: a 50 MB title is refused before anything is derived.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from underact.base import text
from underact.derive.errors import ModelError
from underact.derive.spec import Quantity, Sweep

if TYPE_CHECKING:
    from underact.derive.model import MechanicalModel
    from underact.derive.symbols import Parameter


def _parameter_text(what: str, p: Parameter) -> Iterator[tuple[str, object, text.FieldClass]]:
    yield f"{what} name", getattr(p.symbol, "name", p.symbol), text.IDENTIFIER
    yield f"the unit of {what} {p.symbol}", p.unit, text.UNIT
    yield f"the meaning of {what} {p.symbol}", p.meaning, text.LINE
    yield f"the source of {what} {p.symbol}", p.source, text.TEXT


def text_fields(m: MechanicalModel) -> Iterator[tuple[str, object, text.FieldClass]]:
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
    for what, value, cls in text_fields(m):
        text.check(value, cls, field=what, error=ModelError)
