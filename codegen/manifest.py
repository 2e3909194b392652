"""``generated/<m>/c/manifest.json``: what the generated C declares, written by codegen from its own data.

Codegen writes it beside the sources (:func:`build`) from the same :mod:`underact.codegen.layout` values it renders
into the headers: every public function with its C signature, the struct layouts, the enums and ``#define``
constant groups with their values (the controller's status, the batch simulator's plants, integrators, run
statuses and reject codes, the laws, the variants), the sizes, the laws (with the driver's names), the variants,
the plants, the scenarios, and the SHA-256 of every file of the folder. Sorted keys, no timestamp.

Every reader of the generated C (firmware, bench, the fuzz harness, the ctypes binding, the batch simulator)
reads it through :func:`load`, which refuses, in one line, a folder whose files do not match (a file edited after
codegen, a changed hash, a missing file): :class:`ManifestError`. It reads and checks a folder once per process
and state of its files (a cache keyed by path, size and modification time of the manifest and every listed file).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from underact.codegen.errors import CodegenError
from underact.codegen.layout import Arg, Enum, Field, Function, HeaderLayout, Member, Struct

NAME = "manifest.json"
FORMAT = 1
_FIX = "regenerate the folder with `underact codegen` (do not edit generated C by hand)"


class ManifestError(CodegenError):
    """A generated C folder whose manifest is missing, unreadable or does not match its files."""


def sha256(text: str | bytes) -> str:
    """The hex SHA-256 of a file's text (UTF-8) or bytes."""
    return hashlib.sha256(text.encode("utf-8") if isinstance(text, str) else text).hexdigest()


def variant_order(design: Any) -> list[tuple[str, float | None]]:
    """(label, Ts or None) of each design variant at its C index.

    :attr:`DesignArtefact.variants` (continuous first, then discrete by increasing Ts); a kind whose design the
    loader does not parse into gains gets the same order from design.json's ``continuous`` and ``discrete`` keys,
    a sampled-only kind (oscillator) one variant per declared sample time, in declaration order.
    """
    doc = design.doc
    if design.variants:
        return [(g.label, None if not g.Ts else float(g.Ts)) for g in design.variants]
    if "discrete" in doc or "continuous" in doc:
        order: list[tuple[str, float | None]] = [("continuous", None)] if "continuous" in doc else []
        return order + [(f"Ts{k}", float(k)) for k in sorted(doc.get("discrete", {}), key=float)]
    return [(f"Ts{float(t)!r}", float(t)) for t in doc.get("controller", {}).get("sample_times", [])]


def build(*, model: str, kind: str, model_sha256: str, design_sha256: str, headers: Sequence[HeaderLayout],
          laws: Sequence[tuple[str, str, int]], law_macros: Sequence[tuple[str, int]],
          variants: Sequence[tuple[str, str, int, float | None]],
          plants: Sequence[str], scenarios: Sequence[str], files: Mapping[str, str],
          provenance: Sequence[str]) -> str:
    """The manifest's text for generated ``files`` (name → text; the manifest itself not among them).

    ``laws``: (driver name, macro without the prefix, C number) of the laws the driver names; ``law_macros``:
    every law macro of the header (without the prefix) and its number; ``variants``: (label, macro, index, Ts or None);
    ``provenance``: the lines every generated file starts with (key ``_provenance``, first of the sorted keys).
    """
    functions: dict[str, Any] = {}
    structs: dict[str, Any] = {}
    enums: dict[str, Any] = {}
    constants: dict[str, int] = {}
    for h in headers:
        for f in h.functions:
            if f.name in functions:
                raise CodegenError(f"{f.name} is declared twice in the layout ({functions[f.name]['header']}, "
                                   f"{h.header})")
            functions[f.name] = {"header": h.header, **f.doc_dict()}
        for s in h.structs:
            structs[s.name] = {"header": h.header, **s.doc_dict()}
        for e in h.enums:
            enums[e.key] = {"header": h.header, **e.doc_dict()}
        constants.update(h.constants or {})
    P = model.upper()
    enums["ctrl_law"] = {"header": f"{model}_ctrl.h", "type": None, "prefix": f"{P}_",
                         "members": [{"name": m, "value": v} for m, v in law_macros]}
    enums["ctrl_variant"] = {"header": f"{model}_ctrl.h", "type": None, "prefix": f"{P}_CTRL_",
                             "members": [{"name": m, "value": i} for _, m, i, _ in variants]}
    constants[f"{P}_CTRL_NVARIANTS"] = len(variants)
    doc = {
        "_provenance": list(provenance), "format": FORMAT, "model": model, "prefix": model, "macro": P, "kind": kind,
        "inputs": {"model.json": model_sha256, "design.json": design_sha256},
        "functions": functions, "structs": structs, "enums": enums, "constants": constants,
        "laws": [{"name": n, "macro": m, "value": v} for n, m, v in laws],
        "variants": [{"label": lab, "macro": m, "index": i, "Ts": ts} for lab, m, i, ts in variants],
        "plants": list(plants), "scenarios": list(scenarios),
        "files": {name: sha256(text) for name, text in sorted(files.items())},
    }
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


@dataclass(frozen=True)
class Manifest:
    """A checked manifest of one generated C folder (see the module docstring)."""

    folder: Path
    model: str
    kind: str
    inputs: dict[str, str]
    functions: dict[str, Function]
    structs: dict[str, Struct]
    enums: dict[str, Enum]
    headers: dict[str, str]                         # function or struct name -> the header that declares it
    constants: dict[str, int]
    laws: tuple[tuple[str, str, int], ...]          # (driver name, macro without prefix, value)
    variants: tuple[tuple[str, str, int, float | None], ...]
    plants: tuple[str, ...]
    scenarios: tuple[str, ...]
    files: dict[str, str]

    def header_functions(self, header: str) -> list[Function]:
        """The functions ``header`` declares, in declaration order."""
        return [f for f in self.functions.values() if self.headers[f.name] == header]

    def enum(self, key: str) -> Enum:
        """An enum by key (``ctrl_status``, ``sim_status``, …), refused in one line without it."""
        if key not in self.enums:
            raise ManifestError(f"{self.folder / NAME} has no enum {key!r} (it has {', '.join(sorted(self.enums))}); "
                                f"{_FIX}")
        return self.enums[key]

    def struct(self, name: str) -> Struct:
        """A struct by C name, refused in one line without it."""
        if name not in self.structs:
            raise ManifestError(f"{self.folder / NAME} has no struct {name}; {_FIX}")
        return self.structs[name]


def _parse(folder: Path, doc: Any) -> Manifest:
    where = folder / NAME
    try:
        if doc["format"] != FORMAT:
            raise ManifestError(f"{where} has format {doc['format']!r}, this reader reads {FORMAT}; {_FIX}")
        fns = {n: Function(n, f["returns"], tuple(
            Arg(a["type"], a["name"], bool(a["pointer"]), bool(a["const"]), tuple(int(d) for d in a["dims"]))
            for a in f["args"])) for n, f in doc["functions"].items()}
        sts = {n: Struct(n, tuple(Field(f["type"], f["name"], tuple(int(d) for d in f["dims"]))
                                  for f in s["fields"])) for n, s in doc["structs"].items()}
        ens = {k: Enum(k, e["prefix"], tuple(Member(m["name"], int(m["value"])) for m in e["members"]), e["type"])
               for k, e in doc["enums"].items()}
        headers = {n: str(x["header"]) for n, x in (*doc["functions"].items(), *doc["structs"].items())}
        return Manifest(
            folder=folder, model=str(doc["model"]), kind=str(doc["kind"]), inputs=dict(doc["inputs"]),
            functions=fns, structs=sts, enums=ens, headers=headers,
            constants={k: int(v) for k, v in doc["constants"].items()},
            laws=tuple((str(x["name"]), str(x["macro"]), int(x["value"])) for x in doc["laws"]),
            variants=tuple((str(x["label"]), str(x["macro"]), int(x["index"]),
                            None if x["Ts"] is None else float(x["Ts"])) for x in doc["variants"]),
            plants=tuple(doc["plants"]), scenarios=tuple(doc["scenarios"]), files=dict(doc["files"]))
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        if isinstance(e, ManifestError):
            raise
        raise ManifestError(f"{where} is not a manifest this reader understands ({type(e).__name__}: {e}); "
                            f"{_FIX}") from e


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_size, st.st_mtime_ns


_CACHE: dict[Path, tuple[tuple[tuple[str, int, int], ...], Manifest]] = {}


def copy_into(src: Path, build_dir: Path) -> None:
    """Copy the (checked) manifest of ``src`` into a build folder, atomically and only when it changed."""
    from underact.base import golden

    text = (src / NAME).read_bytes()
    dst = build_dir / NAME
    if not (dst.is_file() and dst.read_bytes() == text):
        build_dir.mkdir(parents=True, exist_ok=True)
        golden.write_all_atomic({dst: text.decode("utf-8")})


def load_built(build_dir: Path) -> Manifest:
    """The manifest a build folder holds (:func:`copy_into`, checked against its sources when it was built).

    A library's own identity (the model.json and design.json hashes it reports) is then compared with the
    manifest's ``inputs`` by its reader. Raises :class:`ManifestError` without one.
    """
    folder = build_dir.resolve()
    where = folder / NAME
    if not where.is_file():
        raise ManifestError(f"{folder} holds no {NAME} beside the library: build it with underact.codegen.build.make "
                            f"(which copies it from the generated folder) or {_FIX}")
    key = folder / ".built"
    cached = _CACHE.get(key)
    stamp = _stamp(where)
    if cached is not None and cached[0] == ((NAME, *stamp),):
        return cached[1]
    man = _parse(folder, _read(where))
    _CACHE[key] = (((NAME, *stamp),), man)
    return man


def _read(where: Path) -> dict[str, Any]:
    try:
        doc = json.loads(where.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ManifestError(f"{where} cannot be read as JSON ({type(e).__name__}: {e}); {_FIX}") from e
    if not isinstance(doc, dict):
        raise ManifestError(f"{where} is not a JSON object; {_FIX}")
    return doc


def load(folder: Path) -> Manifest:
    """The manifest of a generated C folder, checked against every file it lists.

    Raises :class:`ManifestError` (one line: what does not match and how to fix it) for a missing or unreadable
    manifest, or a listed file that is missing or whose SHA-256 differs (edited after codegen). Files it does not
    list (a test's harness beside the sources) are none of its business: the Makefile builds the listed ones. The
    result is cached while no file changes.
    """
    folder = folder.resolve()
    where = folder / NAME
    if not where.is_file():
        raise ManifestError(f"{where} does not exist; {_FIX}")
    cached = _CACHE.get(folder)
    if cached is not None:
        stamps, man = cached
        try:
            if all(_stamp(folder / n) == (s, t) for n, s, t in stamps):
                return man
        except OSError:
            pass
    man = _parse(folder, _read(where))
    for name, want in sorted(man.files.items()):
        path = folder / name
        if not path.is_file():
            raise ManifestError(f"{path} is listed in {where} but missing; {_FIX}")
        got = sha256(path.read_bytes())
        if got != want:
            raise ManifestError(f"{path} does not match {where} (sha256 {got[:12]}..., listed {str(want)[:12]}...): "
                                f"it was changed after codegen; {_FIX}")
    stamps = tuple((n, *_stamp(folder / n)) for n in (NAME, *sorted(man.files)))
    _CACHE[folder] = (tuple((n, s, t) for n, s, t in stamps), man)
    return man
