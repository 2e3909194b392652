"""The index and identity blocks of the generated headers: positions of x, z, u, y, w, p; the library's identity.

Index macros (``<P>_X_p_Ox``, ``<P>_CTRL_U_tau``, ``<P>_PARAM_g`` …) give the position of an entry in its array
(or of a field in ``<p>_params_t``), each with its unit and meaning from model.json's ``quantities`` and
``parameters``. The identity functions (``<p>_real_size``, ``<p>_model_hash``, ``<p>_ctrl_design_hash``, the
sizes) let a binding refuse a library that is not the one it expects (:mod:`codegen.binding`). Python builds the
lines; the templates only place them.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

from underact.base import text
from underact.codegen.artefacts import ModelArtefact
from underact.codegen.errors import ArtefactError

_MACRO_SAFE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Entry:
    """One entry of an indexed array: its name in the artefacts, position, unit (None: not declared), meaning."""

    name: str
    index: int
    unit: str | None
    meaning: str

    def comment(self) -> str:
        """``unit: meaning`` for a C comment, escaped (:func:`~underact.base.text.c_comment`; derive refuses ``*/``)."""
        unit = self.unit if self.unit else "unit not declared"
        return text.c_comment(f"{unit}: {self.meaning}" if self.meaning else unit)


def _text(where: str, v: object, *, optional: bool = False) -> str | None:
    """Text of model.json that goes into a C comment: a one-line string without ``*/`` (artefacts are data)."""
    if v is None and optional:
        return None
    if not isinstance(v, str) or "*/" in v or "\n" in v or "\r" in v:
        raise ArtefactError(f"model.json {where} is {v!r}, not one line of text without '*/' (it goes into a C "
                            "comment); regenerate model.json with `underact derive`")
    return v


def _entries(model: ModelArtefact, names: Sequence[str], *, outputs: bool = False) -> list[Entry]:
    group = "outputs" if outputs else "symbols"
    table = model.doc.get("quantities", {}).get(group, {})
    out = []
    for i, n in enumerate(names):
        q = table.get(n, {})
        where = f"['quantities'][{group!r}][{n!r}]"
        out.append(Entry(n, i, _text(f"{where}['unit']", q.get("unit"), optional=True),
                         _text(f"{where}['meaning']", q.get("meaning", "")) or ""))
    return out


def reduced_state(model: ModelArtefact) -> list[Entry]:
    """x = [x_c; ẋ_c] (or [x_c; ν] for quasi-velocities), as the plant and every controller take it."""
    return _entries(model, [s.name for s in (*model.x, *model.xd)])


def full_state(model: ModelArtefact) -> list[Entry]:
    """z = [q; q̇] of the full constrained plant."""
    return _entries(model, [s.name for s in (*model.q, *model.qd)])


def inputs(model: ModelArtefact) -> list[Entry]:
    """u, the model's inputs."""
    return _entries(model, [s.name for s in model.u])


def outputs(model: ModelArtefact) -> list[Entry]:
    """y, the model's outputs in the order of the linearisation's C rows (the servo's integrators follow it)."""
    return _entries(model, [k for k, _ in model.outputs], outputs=True)


def integrators(model: ModelArtefact) -> list[Entry]:
    """w = ∫ (r − y) dt of the LQ servo (seed 001 eq. 39), one per output, named after it."""
    return [Entry(e.name, e.index, f"{e.unit} s" if e.unit else None, f"integral of r - y of {e.name}")
            for e in outputs(model)]


def parameters(model: ModelArtefact) -> list[Entry]:
    """The fields of ``<p>_params_t`` before ``cache``, in order (the numbering of ``<p>_params_check`` minus 1)."""
    return [Entry(p.name, i, _text(f"['parameters'][{p.name!r}]['unit']", p.unit),
                  _text(f"['parameters'][{p.name!r}]['meaning']", p.meaning) or "")
            for i, p in enumerate(model.parameters)]


def defines(prefix: str, entries: Sequence[Entry], what: str) -> str:
    """``#define <prefix><name> i  /* unit: meaning */`` for each entry, after a comment ``what``.

    The macro ends in the entry's name exactly as the artefacts spell it (``<P>_X_p_Ox``, ``<P>_PARAM_J_b``):
    names that differ only in case (``J_B`` and ``J_b`` of one model) stay distinct, and the macro of a field is
    found from the field. A name that is not a C identifier is refused.
    """
    for e in entries:
        if not _MACRO_SAFE.match(e.name):
            raise ArtefactError(f"the name {e.name!r} is not a C identifier, so it cannot end the index macro "
                                f"{prefix}...; rename it in the model")
    width = max((len(prefix + e.name) for e in entries), default=0)
    wrapped = textwrap.wrap(what, width=112, initial_indent="/* ", subsequent_indent=" * ")
    lines = [*wrapped[:-1], wrapped[-1] + " */"]
    lines += [f"#define {(prefix + e.name).ljust(width)} {e.index:<2} /* {e.comment()} */" for e in entries]
    return "\n".join(lines)


def hash_constants(P: str, model_sha256: str, design_sha256: str) -> str:
    """real.h's ``<P>_MODEL_SHA256`` and ``<P>_DESIGN_SHA256``: what the sources were generated from."""
    p = P.lower()
    return ("/* The SHA-256 of the model.json and design.json these sources were generated from (the library returns\n"
            f" * them from {p}_model_hash() and {p}_ctrl_design_hash(), so a binding can check them). */\n"
            f'#define {P}_MODEL_SHA256 "{model_sha256}"\n'
            f'#define {P}_DESIGN_SHA256 "{design_sha256}"')


def _typed(ret: str, name: str) -> str:
    return f"{ret}{name}" if ret.endswith("*") else f"{ret} {name}"


@dataclass(frozen=True)
class Identity:
    """Functions that report what a compiled library is: (C return type, name, body expression, doc)."""

    functions: tuple[tuple[str, str, str, str], ...]

    def declarations(self) -> str:
        """Prototypes with their comments, for a header."""
        return "\n".join(f"/* {doc} */\n{_typed(ret, name)}(void);" for ret, name, _, doc in self.functions)

    def definitions(self) -> str:
        """The definitions, for the C file."""
        return "\n".join(f"{_typed(ret, name)}(void)\n{{\n  return {body};\n}}\n"
                         for ret, name, body, _ in self.functions)


def plant_identity(p: str, P: str) -> Identity:
    """``<p>_real_size``, ``<p>_real_is_float``, ``<p>_model_hash`` and the plant's sizes."""
    return Identity((
        ("size_t", f"{p}_real_size", f"sizeof({p}_real_t)", f"sizeof {p}_real_t in this build"),
        ("int", f"{p}_real_is_float", f"{P}_REAL_IS_FLOAT", f"{P}_REAL_IS_FLOAT of this build: 1 float, 0 double"),
        ("const char *", f"{p}_model_hash", f"{P}_MODEL_SHA256", "the SHA-256 of the model.json the plant came from"),
        ("int", f"{p}_nq", f"{P}_NQ", "the number of generalised coordinates q"),
        ("int", f"{p}_nx", f"{P}_NX", "the length of the reduced state x"),
        ("int", f"{p}_nu", f"{P}_NU", "the number of inputs u"),
        ("int", f"{p}_ny", f"{P}_NY", "the number of outputs y"),
        ("int", f"{p}_nparams", f"{P}_NPARAMS", f"the number of fields of {p}_params_t before the cache"),
    ))


def ctrl_identity(p: str, P: str, *, extra: Sequence[tuple[str, str, str]] = ()) -> Identity:
    """The controller's ``<p>_ctrl_real_size``, ``_real_is_float``, ``_model_hash``, ``_design_hash`` and sizes.

    ``extra`` adds (name suffix, macro, doc) size functions of a kind (``ny`` of the servo, ``nk`` of lqr).
    """
    fns = [
        ("size_t", f"{p}_ctrl_real_size", f"sizeof({p}_ctrl_real_t)", f"sizeof {p}_ctrl_real_t in this build"),
        ("int", f"{p}_ctrl_real_is_float", f"{P}_CTRL_REAL_IS_FLOAT",
         f"{P}_CTRL_REAL_IS_FLOAT of this build: 1 float, 0 double"),
        ("const char *", f"{p}_ctrl_model_hash", f"{P}_MODEL_SHA256",
         "the SHA-256 of the model.json the controller came from"),
        ("const char *", f"{p}_ctrl_design_hash", f"{P}_DESIGN_SHA256",
         "the SHA-256 of the design.json the controller came from"),
        ("int", f"{p}_ctrl_nx", f"{P}_CTRL_NX", "the length of the state x the controller reads"),
        ("int", f"{p}_ctrl_nu", f"{P}_CTRL_NU", "the number of commands u"),
        ("int", f"{p}_ctrl_nvariants", f"{P}_CTRL_NVARIANTS", "the number of designs (variants)"),
    ]
    fns += [("int", f"{p}_ctrl_{suffix}", macro, doc) for suffix, macro, doc in extra]
    return Identity(tuple(fns))
