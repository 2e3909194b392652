"""The one strict JSON reader of underact's artefacts (model.json, design.json, metrics, sweep and bench files).

``json.loads`` accepts what no stage writes: a duplicate key (the last one silently wins), the constants ``NaN``,
``Infinity`` and ``-Infinity``, a number such as ``1e400`` that becomes an infinity, nesting deep enough to end in a
``RecursionError``, a file of any size. :func:`loads` and :func:`read` refuse each of them in one line naming the
file, the JSON path and the fix (:class:`ArtefactFormatError`, a domain error: exit 2). Every writer of an artefact
writes finite numbers, unique keys, at most a few levels of nesting and files of a few MB, so the bounds below
refuse nothing underact writes.

:class:`At` is a value with the file and path it came from; its typed accessors (``text``, ``number``,
``integer``, ``indices``, ``table``, ``only`` …) refuse a wrong type (``"kind": ["lqr"]``, ``"name": null``), a
number out of its range, an index list with an entry out of bounds or repeated, and a key the reader does not
know. Unknown keys: a reader checks with :meth:`At.only` the sections it reads whole; a file whose
``format_version`` is newer than the reader's is refused as a whole (:func:`check_version`), so a key added by a
newer version is never mistaken for damage, and within one version an unknown key is damage.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from underact.base.errors import ArtefactParseError

#: Largest artefact read (bytes); the largest model.json a shipped example writes has 2.6 MB.
MAX_BYTES = 64 * 2**20
#: Deepest nesting of arrays and objects read; underact writes at most 7 levels.
MAX_DEPTH = 32


class ArtefactFormatError(ArtefactParseError):
    """An artefact that is not JSON as underact writes it, or a value of the wrong type or range in one."""


class _Bad:
    """A number no stage writes (NaN, an infinity, a literal that overflows a double), kept to name its path."""

    def __init__(self, text: str) -> None:
        self.text = text


class _Duplicated(dict[str, Any]):
    """An object with a repeated key (the key is kept to name its path)."""

    key: str = ""


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            dup = _Duplicated(out)
            dup.key = k
            return dup
        out[k] = v
    return out


def _float(text: str) -> float | _Bad:
    v = float(text)
    return v if math.isfinite(v) else _Bad(text)


_STRINGS = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)
_BRACKETS = re.compile(r"[\[\]{}]")


def _depth(text: str) -> int:
    """The deepest nesting of ``text`` (brackets inside strings not counted), without recursion."""
    deepest = depth = 0
    for m in _BRACKETS.finditer(_STRINGS.sub("", text)):
        depth += 1 if m.group() in "[{" else -1
        deepest = max(deepest, depth)
    return deepest


def _path(keys: Iterable[str | int]) -> str:
    return "".join(f"[{k!r}]" if isinstance(k, str) else f"[{k}]" for k in keys) or "(top)"


def _scan(v: Any, keys: list[str | int]) -> str | None:
    """The cause (with its path) of the first value no writer makes, or None."""
    if isinstance(v, _Bad):
        return f"non-finite number at {_path(keys)} ({v.text}); underact writes finite numbers only"
    if isinstance(v, _Duplicated):
        return f"duplicate key {v.key!r} at {_path(keys)} (the second would silently replace the first)"
    items: Iterable[tuple[str | int, Any]] = v.items() if isinstance(v, dict) else \
        enumerate(v) if isinstance(v, list) else ()
    for k, x in items:
        found = _scan(x, [*keys, k])
        if found is not None:
            return found
    return None


def _fix(stage: str) -> str:
    return f"regenerate it with `underact {stage}`" if stage else "regenerate it with the stage that writes it"


def loads(raw: bytes | str, *, where: str, stage: str = "") -> Any:
    """The JSON document of ``raw`` (the bytes of ``where``, an artefact written by ``stage``), read strictly."""
    size = len(raw)
    if size > MAX_BYTES:
        raise ArtefactFormatError(f"{where} has {size} bytes, more than the {MAX_BYTES} an artefact may have; it "
                                  f"is not one underact wrote: {_fix(stage)}")
    try:
        text = raw.decode("utf-8") if isinstance(raw, bytes) else raw
    except UnicodeDecodeError as e:
        raise ArtefactFormatError(f"{where} is not UTF-8 text ({e}); it is damaged: {_fix(stage)}") from e
    if (deep := _depth(text)) > MAX_DEPTH:
        raise ArtefactFormatError(f"{where} nests arrays and objects {deep} levels deep, more than the {MAX_DEPTH} an "
                                  f"artefact may have; it is damaged: {_fix(stage)}")
    try:
        doc = json.loads(text, object_pairs_hook=_pairs, parse_constant=_Bad, parse_float=_float)
    except (ValueError, RecursionError) as e:  # JSONDecodeError; depth is bounded above
        raise ArtefactFormatError(f"{where} is not valid JSON ({e}); it is damaged (a write cut short?): "
                                  f"{_fix(stage)}") from e
    bad = _scan(doc, [])
    if bad is not None:
        raise ArtefactFormatError(f"{where} has a {bad}: the file is damaged, {_fix(stage)}")
    return doc


def read(path: Path, *, stage: str = "") -> Any:
    """The JSON document of the file ``path`` (written by ``stage``), read strictly; a file too large is not read."""
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise ArtefactFormatError(f"{path} has {size} bytes, more than the {MAX_BYTES} an artefact may have; it is "
                                  f"not one underact wrote: {_fix(stage)}")
    return loads(path.read_bytes(), where=str(path), stage=stage)


def check_version(doc: Any, *, where: str, stage: str, supported: int) -> None:
    """A ``format_version`` newer than ``supported`` (written by a newer underact) is refused as a whole."""
    v = doc.get("format_version", supported) if isinstance(doc, dict) else supported
    if type(v) is not int or v < 1:
        raise ArtefactFormatError(f"{where}: format_version {v!r} is not a whole number >= 1; {_fix(stage)}")
    if v > supported:
        raise ArtefactFormatError(f"{where} has format_version {v}, newer than the {supported} this underact reads; "
                                  f"use the underact that wrote it, or {_fix(stage)} with this one")


def _type(v: Any) -> str:
    return "null" if v is None else {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
                                     int: "a number", float: "a number"}.get(type(v), type(v).__name__)


@dataclass(frozen=True)
class At:
    """A value of an artefact, with the file it came from, its JSON path and the stage that writes the file."""

    value: Any
    file: str
    stage: str = ""
    keys: tuple[str | int, ...] = ()

    @classmethod
    def root(cls, doc: Any, file: str | Path, stage: str = "") -> At:
        """The whole document of ``file``."""
        return cls(doc, str(file), stage)

    @property
    def path(self) -> str:
        """The JSON path, e.g. ``['names']['design_state_indices'][0]``."""
        return _path(self.keys)

    def fail(self, cause: str) -> NoReturn:
        """Refuse this value: ``<file>: <path> <cause>; <fix>``."""
        raise ArtefactFormatError(f"{self.file}: {self.path} {cause}; the file is damaged or not one underact wrote: "
                                  f"{_fix(self.stage)}")

    def _want(self, what: str) -> NoReturn:
        self.fail(f"is {_type(self.value)} ({_short(self.value)}), not {what}")

    # --- structure -----------------------------------------------------------------------------------------------

    def table(self) -> dict[str, Any]:
        """The value as an object."""
        if not isinstance(self.value, dict):
            self._want("an object")
        return self.value

    def array(self) -> list[Any]:
        """The value as an array."""
        if not isinstance(self.value, list):
            self._want("an array")
        return self.value

    def __getitem__(self, key: str | int) -> At:
        if isinstance(key, int):
            seq = self.array()
            if not 0 <= key < len(seq):
                self.fail(f"has {len(seq)} entries, no entry {key}")
            return At(seq[key], self.file, self.stage, (*self.keys, key))
        t = self.table()
        if key not in t:
            self.fail(f"lacks the key {key!r}")
        return At(t[key], self.file, self.stage, (*self.keys, key))

    def has(self, key: str) -> bool:
        """Whether the object has ``key``."""
        return key in self.table()

    def get(self, key: str) -> At | None:
        """``self[key]``, or None when the key is absent or null."""
        t = self.table()
        return None if t.get(key) is None else self[key]

    def items(self) -> Iterator[tuple[str, At]]:
        """The object's (key, value) pairs in file order."""
        for k in list(self.table()):
            yield k, self[k]

    def elements(self) -> Iterator[At]:
        """The array's entries."""
        for i in range(len(self.array())):
            yield self[i]

    def only(self, allowed: Iterable[str]) -> At:
        """The object, refused when it has a key outside ``allowed`` (a key no reader reads: damage)."""
        known = set(allowed)
        extra = sorted(k for k in self.table() if k not in known)
        if extra:
            self.fail(f"has the key(s) {', '.join(map(repr, extra))}, which this version does not write (known: "
                      f"{', '.join(sorted(known))})")
        return self

    # --- scalars -------------------------------------------------------------------------------------------------

    def text(self, *, nullable: bool = False) -> str:
        """The value as a string ('' for null when ``nullable``)."""
        if nullable and self.value is None:
            return ""
        if not isinstance(self.value, str):
            self._want("a string")
        return self.value

    def flag(self) -> bool:
        """The value as a boolean."""
        if not isinstance(self.value, bool):
            self._want("true or false")
        return self.value

    def number(self, *, low: float | None = None, high: float | None = None, positive: bool = False) -> float:
        """The value as a finite number, > 0 with ``positive``, within [low, high] when given."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self._want("a number")
        f = float(v)
        if not math.isfinite(f):
            self.fail(f"is {f}, not a finite number")
        if positive and not f > 0.0:
            self.fail(f"is {f!r}, not a number > 0")
        if (low is not None and f < low) or (high is not None and f > high):
            self.fail(f"is {f!r}, outside [{low}, {high}]")
        return f

    def integer(self, *, low: int | None = None, high: int | None = None) -> int:
        """The value as a whole number (a JSON integer, not a boolean) within [low, high] when given."""
        v = self.value
        if type(v) is not int:
            self._want("a whole number")
        if (low is not None and v < low) or (high is not None and v > high):
            self.fail(f"is {v}, outside {low}..{high}")
        return v

    def numbers(self) -> list[float]:
        """The value as an array of finite numbers."""
        return [e.number() for e in self.elements()]

    def texts(self) -> list[str]:
        """The value as an array of strings."""
        return [e.text() for e in self.elements()]

    def indices(self, n: int, what: str = "index") -> tuple[int, ...]:
        """An array of distinct whole numbers in 0..n-1 (indices into something of ``n`` entries), at least one."""
        seq = self.array()
        if not seq:
            self.fail(f"is empty; it needs at least one {what} in 0..{n - 1}")
        out = tuple(self[i].integer() for i in range(len(seq)))
        bad = [i for i in out if not 0 <= i < n]
        if bad:
            self.fail(f"= {list(out)} has the {what}(es) {bad} outside 0..{n - 1}")
        twice = sorted({i for i in out if out.count(i) > 1})
        if twice:
            self.fail(f"= {list(out)} repeats the {what}(es) {twice}; each may appear once")
        return out


def _short(v: Any) -> str:
    text = json.dumps(v) if not isinstance(v, (_Bad, _Duplicated)) else repr(v)
    return text if len(text) <= 40 else text[:37] + "..."
