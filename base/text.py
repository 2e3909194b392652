"""Text from a model file or an artefact, made safe for every file it is written into: validate, then escape.

Every string a model declares (names, title, source, notes, units, meanings, descriptions, labels) ends up in
generated C (comments and string literals), in build files (Makefile, CMake), in the FMU's modelDescription.xml and
in Markdown reports. Two layers keep it data:

* **Validation** (:func:`check`, :func:`check_model_json`, :func:`check_design_json`): each field belongs to a
  :class:`FieldClass` with a length limit and a character whitelist. No text field may hold a control character
  (NUL, CR, tab, ...; LF only in a multi-line field), a Unicode format character (the bidirectional controls
  U+202A–U+202E, U+2066–U+2069, U+200E/U+200F, zero-width characters, BOM), a surrogate, a private-use or
  unassigned code point, a line or paragraph separator, a comment delimiter ``*/`` or ``/*``, a trigraph introducer
  ``??`` or a backslash that ends a line (a line splice). derive refuses such a model file; every stage that reads
  an artefact re-validates it, so a tampered model.json or design.json is refused before anything is generated.
* **Escaping**: one total function per target (:func:`c_comment`, :func:`c_string`, :func:`makefile`,
  :func:`cmake`, :func:`xml`, :func:`markdown`, :func:`html`). Whatever string it is given, its result is inert
  in that context (defence in depth: emitters escape even what was validated).

The module imports nothing of the stages: each caller passes its own error type (``error=ModelError``), which is
raised with a one-line message naming the field, what is wrong and the fix.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

#: Longest name (identifier, scenario, sweep, law, parameter, coordinate...), title/unit/meaning line, and text.
NAME_MAX = 64
LINE_MAX = 200
TEXT_MAX = 4000
#: Longest string of an artefact that is not a text field (an exact expression, a hash): 16 MiB.
DATA_MAX = 16 * 1024 * 1024


@dataclass(frozen=True)
class FieldClass:
    """A kind of text field: its length limit, whether it may span lines, and its character whitelist.

    ``pattern``: a regular expression the whole value must match (names); ``allowed``: the extra test every
    character must pass (units); ``what``: the whitelist in words, for the fix of a refusal.
    """

    name: str
    max_len: int
    multiline: bool = False
    pattern: re.Pattern[str] | None = None
    allowed: Callable[[str], bool] | None = None
    what: str = "letters, digits, spaces and punctuation"


IDENTIFIER = FieldClass("identifier", NAME_MAX, pattern=re.compile(r"[A-Za-z_][A-Za-z0-9_]*"),
                        what="ASCII letters, digits and '_', starting with a letter or '_' (a C identifier)")
NAME = FieldClass("name", NAME_MAX, pattern=re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.]*"),
                  what="ASCII letters, digits, '_' and '.', not starting with '.'")
#: A name that may be left empty (a sweep's scenario or law: empty means the default).
OPTIONAL_NAME = FieldClass("name", NAME_MAX, pattern=re.compile(r"(?:[A-Za-z0-9_][A-Za-z0-9_.]*)?"),
                           what="ASCII letters, digits, '_' and '.', not starting with '.', or nothing")
_UNIT_CHARS = frozenset("0123456789 /^()-.·⋅²³°")
UNIT = FieldClass("unit", LINE_MAX, allowed=lambda ch: ch in _UNIT_CHARS or ch.isalpha(),
                  what="letters, digits, spaces and / ^ ( ) - . · ² ³ ° (e.g. 'N m s/rad')")
LINE = FieldClass("line", LINE_MAX)
TEXT = FieldClass("text", TEXT_MAX)
PARAGRAPHS = FieldClass("paragraphs", TEXT_MAX, multiline=True)
#: A string of an artefact that is no text field (srepr of an expression, a hash): the forbidden characters and
#: sequences only, up to :data:`DATA_MAX`.
DATA = FieldClass("data", DATA_MAX, multiline=False)

#: Unicode general categories a text character may have: letters, marks, numbers, punctuation, symbols, spaces.
_ALLOWED_CATEGORIES = ("L", "M", "N", "P", "S", "Zs")
_BIDI = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u200e\u200f\u061c")
_SEQUENCES = (("*/", "a C comment terminator '*/'"), ("/*", "a C comment opener '/*'"),
              ("??", "a trigraph introducer '??'"))


def preview(value: str) -> str:
    """The start of ``value`` as one line of ASCII (control and non-ASCII characters escaped)."""
    head = ascii(value[:40])
    return head + (f" ... ({len(value)} characters)" if len(value) > 40 else "")


def _char_problem(ch: str, multiline: bool) -> str | None:
    if ch == "\n":
        return None if multiline else "a line break"
    if ch in _BIDI:
        return f"the bidirectional control U+{ord(ch):04X}"
    cat = unicodedata.category(ch)
    if cat == "Cc":
        return "a NUL character" if ch == "\0" else f"the control character U+{ord(ch):04X}"
    if not (cat in _ALLOWED_CATEGORIES or cat[0] in _ALLOWED_CATEGORIES):
        kinds = {"Cf": "format", "Cs": "surrogate (not UTF-8)", "Co": "private-use", "Cn": "unassigned",
                 "Zl": "line separator", "Zp": "paragraph separator"}
        return f"the {kinds.get(cat, cat)} character U+{ord(ch):04X}"
    return None


def problem(value: object, cls: FieldClass) -> str | None:
    """What makes ``value`` unfit for a field of class ``cls`` (None: it is fit)."""
    if not isinstance(value, str):
        return f"is a {type(value).__name__}, not a string"
    if len(value) > cls.max_len:
        return f"is {len(value)} characters long, more than {cls.max_len}"
    if cls.pattern is not None:
        if not cls.pattern.fullmatch(value):
            return f"is {preview(value)}, not a name of " + cls.what
        return None
    for ch in value:
        bad = _char_problem(ch, cls.multiline)
        if bad is None and cls.allowed is not None and not cls.allowed(ch) and ch != "\n":
            bad = f"the character {ascii(ch)}, which a {cls.name} may not hold"
        if bad is not None:
            return f"holds {bad} ({preview(value)})"
    for seq, what in _SEQUENCES:
        if seq in value:
            return f"holds {what} ({preview(value)})"
    if re.search(r"\\(\n|$)", value):
        return f"has a backslash at the end of a line, which splices lines in C and make ({preview(value)})"
    return None


def fix(cls: FieldClass) -> str:
    """The fix of a refusal of a ``cls`` field, in words."""
    lines = "lines" if cls.multiline else "one line"
    if cls.pattern is not None:
        return f"use at most {cls.max_len} characters: {cls.what}"
    if cls is DATA:
        return "the file is damaged or was edited by hand: regenerate it"
    return (f"give {lines} of at most {cls.max_len} characters ({cls.what}), without control or bidirectional "
            "characters, '*/', '/*', '??' or a backslash at the end of a line")


def check(value: object, cls: FieldClass, *, field: str, error: type[Exception] = ValueError,
          fix_hint: str = "") -> str:
    """``value`` if it is fit for a ``cls`` field, else ``error("<field> <problem>; <fix>")``."""
    bad = problem(value, cls)
    if bad is not None or not isinstance(value, str):
        raise error(f"{field} {bad}; {fix_hint or fix(cls)}")
    return value


# --- the text fields of the artefacts ------------------------------------------------------------------------------

#: (path, class) of every text field of model.json. A path's parts are keys; ``*`` is any key, ``[]`` any item,
#: ``{}`` the key itself at that place (the names of a mapping). Strings that no rule names are :data:`DATA`.
_PARAM = (("unit", UNIT), ("meaning", LINE), ("source", TEXT))
MODEL_JSON_FIELDS: tuple[tuple[str, FieldClass], ...] = (
    ("model.name", IDENTIFIER), ("model.title", LINE), ("model.source", TEXT), ("model.notes.[]", PARAGRAPHS),
    ("parameters.{}", IDENTIFIER), *((f"parameters.*.{k}", c) for k, c in _PARAM),
    ("outputs.{}", IDENTIFIER), ("constraint_frames.{}", IDENTIFIER), ("contact_normals.{}", IDENTIFIER),
    ("linearisation.outputs.[]", IDENTIFIER),
    ("quantities.symbols.{}", IDENTIFIER), ("quantities.outputs.{}", IDENTIFIER),
    ("quantities.*.*.unit", UNIT), ("quantities.*.*.meaning", LINE),
    ("null_space.meaning.[]", LINE),
    ("controller.kind", IDENTIFIER), ("controller.source", TEXT), ("controller.excluded.{}", IDENTIFIER),
    ("controller.excluded.*", TEXT), ("controller.options.{}", NAME),
    ("controller.reference.r.{}", IDENTIFIER), ("controller.reference.parameters.{}", IDENTIFIER),
    *((f"controller.reference.parameters.*.{k}", c) for k, c in _PARAM),
    ("scenarios.[].name", NAME), ("scenarios.[].description", TEXT), ("scenarios.[].law", OPTIONAL_NAME),
    ("scenarios.[].law_switches.[].[]", IDENTIFIER), ("scenarios.[].impulses.[].state", IDENTIFIER),
    ("scenarios.[].controller_options.{}", NAME),
    *((f"scenarios.[].{k}.{{}}", IDENTIFIER) for k in ("initial", "parameter_overrides",
                                                        "measurement_noise", "measurement_bias")),
    ("actuators.[].kind", IDENTIFIER), ("actuators.[].coordinate", IDENTIFIER), ("actuators.[].input", IDENTIFIER),
    ("actuators.[].description", TEXT), *((f"actuators.[].*.{k}", c) for k, c in _PARAM),
    ("printed_linearisations.[].name", NAME), ("printed_linearisations.[].label", LINE),
    ("printed_linearisations.[].note", TEXT),
    ("sweeps.[].name", NAME), ("sweeps.[].description", TEXT), ("sweeps.[].scenario", OPTIONAL_NAME),
    ("sweeps.[].law", OPTIONAL_NAME), ("sweeps.[].units.{}", IDENTIFIER), ("sweeps.[].units.*", UNIT),
    ("sweeps.[].controller_options.{}", NAME),
    *((f"sweeps.[].{k}.{{}}", IDENTIFIER) for k in ("parameters", "noise", "initial",
                                                     "success")),
    ("audit.[].label", LINE), ("audit.[].note", PARAGRAPHS), ("audit.[].verdict", IDENTIFIER),
    ("audit.[].printed", DATA), ("audit.[].derived", DATA),
)

#: The text fields of design.json that reach generated files (the rest is :data:`DATA`; keys are names).
DESIGN_JSON_FIELDS: tuple[tuple[str, FieldClass], ...] = (
    ("kind", IDENTIFIER), ("model", IDENTIFIER), ("discrete.{}", LINE), ("names.*.[]", IDENTIFIER),
    ("controller.laws.[].[]", IDENTIFIER), ("controller.command.coordinate", IDENTIFIER),
    ("controller.observer.observe.{}", IDENTIFIER), ("controller.integrator.coefficients.{}", IDENTIFIER),
    ("controller.options.{}", NAME), ("units.*.{}", IDENTIFIER), ("units.*.*", UNIT),
    ("actuators.[].*.name", IDENTIFIER), ("actuators.[].*.unit", UNIT), ("actuators.[].coordinate", IDENTIFIER),
    ("actuators.[].input", IDENTIFIER),
)


def _parts(path: str) -> tuple[str, ...]:
    return tuple(path.split("."))


def _match(rule: tuple[str, ...], path: tuple[str, ...]) -> bool:
    return len(rule) == len(path) and all(r == p or (r == "*" and p not in ("[]", "{}")) for r, p in
                                          zip(rule, path, strict=True))


def _walk(v: Any, path: tuple[str, ...], shown: str) -> Iterator[tuple[tuple[str, ...], str, object]]:
    """(path, JSON path as shown, value) of every string and every key of a JSON document."""
    if isinstance(v, dict):
        for k, x in v.items():
            sub = f"{shown}[{ascii(k) if isinstance(k, str) else k}]"
            yield (*path, "{}"), sub, k
            yield from _walk(x, (*path, str(k)), sub)
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from _walk(x, (*path, "[]"), f"{shown}[{i}]")
    elif isinstance(v, str):
        yield path, shown, v


def _classify(rules: tuple[tuple[tuple[str, ...], FieldClass], ...], path: tuple[str, ...]) -> FieldClass:
    for rule, cls in rules:
        if _match(rule, path):
            return cls
    if path and path[-1] == "{}":
        return LINE  # a key no rule names: one short line
    return DATA


def check_document(doc: object, fields: tuple[tuple[str, FieldClass], ...], *, file: str,
                   error: type[Exception] = ValueError, fix_hint: str = "") -> None:
    """Every string and key of the JSON document ``doc`` is fit for its field's class (``fields``; else DATA)."""
    rules = tuple((_parts(p), c) for p, c in fields)
    for path, shown, value in _walk(doc, (), ""):
        check(value, _classify(rules, path), field=f"{file}{shown}", error=error, fix_hint=fix_hint)


def check_model_json(doc: object, *, file: str = "model.json", error: type[Exception] = ValueError) -> None:
    """Every text field of a model.json document (:data:`MODEL_JSON_FIELDS`), as derive validated it."""
    check_document(doc, MODEL_JSON_FIELDS, file=file, error=error,
                   fix_hint="derive writes no such text: correct the model file and regenerate model.json with "
                            "`underact derive`")


def check_design_json(doc: object, *, file: str = "design.json", error: type[Exception] = ValueError) -> None:
    """Every text field of a design.json document (:data:`DESIGN_JSON_FIELDS`)."""
    check_document(doc, DESIGN_JSON_FIELDS, file=file, error=error,
                   fix_hint="synth writes no such text: regenerate design.json with `underact synth`")


# --- escaping, one function per target ------------------------------------------------------------------------------

_LINE_BREAKS = re.compile(r"\r\n|[\n\r\v\f\x85\u2028\u2029]")


def _visible(text: str, keep: Callable[[str], bool]) -> str:
    """``text`` with each character ``keep`` refuses shown as ``<U+XXXX>``."""
    return "".join(ch if keep(ch) else f"<U+{ord(ch):04X}>" for ch in text)


def _printable(ch: str) -> bool:
    return ch == " " or _char_problem(ch, False) is None


def _one_line(text: str) -> str:
    return _visible(_LINE_BREAKS.sub(" ", text.replace("\t", " ")), _printable)


def c_comment(text: str) -> str:
    """``text`` as one line inside a C block comment.

    ``*/``, ``/*`` and ``??`` are broken by a space; line breaks and control, format and bidirectional characters
    are made visible (``<U+202E>``); a backslash at its end gets a space after it (no line splice).
    """
    out = _one_line(text)
    out = re.sub(r"/(?=\*)", "/ ", out)
    out = re.sub(r"\*(?=/)", "* ", out)
    out = re.sub(r"\?(?=\?)", "? ", out)
    return out + " " if out.endswith("\\") else out


def c_string(text: str) -> str:
    r"""``text`` as the body of a C string literal (without the quotes), in printable ASCII.

    ``\`` and ``"`` are escaped, ``?`` is ``\?`` (no trigraph), and every other byte outside printable ASCII
    (controls, NUL, line breaks, UTF-8 of other characters) is a three-digit octal escape, which cannot run into a
    following digit.
    """
    out = []
    for b in text.encode("utf-8", "surrogatepass"):
        ch = chr(b)
        if ch in '\\"?':
            out.append("\\" + ch)
        elif 0x20 <= b < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{b:03o}")
    return "".join(out)


def makefile(text: str) -> str:
    r"""``text`` as one line of a Makefile comment (``# ...``) or of a variable's value.

    ``$`` is doubled and ``#`` escaped; line breaks and control characters are made visible; a backslash at its end
    gets a space after it (it would continue the line).
    """
    out = _one_line(text).replace("$", "$$").replace("#", "\\#")
    return out + " " if out.endswith("\\") else out


def cmake(text: str) -> str:
    r"""``text`` as one line of a CMake comment (``# ...``) or inside a quoted argument.

    ``\``, ``"`` and ``$`` are backslash-escaped (no variable reference, no end of the argument); line breaks and
    control characters are made visible (a line comment ends at the end of its line).
    """
    return re.sub(r'([\\"$])', r"\\\1", _one_line(text))


def _xml_char(ch: str) -> bool:
    o = ord(ch)
    return o in (0x9, 0xA, 0xD) or 0x20 <= o <= 0xD7FF or 0xE000 <= o <= 0xFFFD or 0x10000 <= o <= 0x10FFFF


def xml(text: str) -> str:
    """``text`` as XML 1.0 character data or an attribute value (in double or single quotes).

    ``& < > " '`` are escaped, tab and line breaks are character references, characters XML forbids (NUL,
    controls, surrogates, U+FFFE/U+FFFF) and bidirectional controls are shown as ``<U+XXXX>`` (escaped).
    """
    out = []
    for ch in text:
        if not _xml_char(ch) or ch in _BIDI:
            out.append(f"&lt;U+{ord(ch):04X}&gt;")
        elif ch in "\t\n\r":
            out.append(f"&#{ord(ch)};")
        else:
            out.append({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&apos;"}.get(ch, ch))
    return "".join(out)


_MARKDOWN_SPECIAL = re.compile(r"([\\`*\[\]|$!])")


def markdown(text: str) -> str:
    r"""``text`` as inline Markdown (a paragraph, list item or table cell), on one line.

    No raw HTML (``& < >`` as entities), no link, image, code span, emphasis, math or cell break
    (``\ ` * [ ] | $ !`` backslash-escaped).
    """
    out = _one_line(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return _MARKDOWN_SPECIAL.sub(r"\\\1", out)


def html(text: str) -> str:
    """``text`` as HTML text or a quoted attribute value.

    ``& < > " '`` are entities; control, format and bidirectional characters are made visible.
    """
    out = _visible(text, lambda ch: ch in "\n\t" or _printable(ch))
    return (out.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
            .replace("'", "&#x27;"))
