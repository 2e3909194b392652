"""What the benchmark reads of a generated C API: struct layouts and prototypes, parsed from the headers.

The plant's ``<p>_params_t`` (with its cache) and ``<p>_baumgarte_t``, every controller kind's
``<p>_ctrl_config_t`` and ``<p>_ctrl_state_t``, and the prototypes of the benchmarked functions come from
``<p>_plant.h`` and ``<p>_ctrl.h`` as ``underact codegen`` wrote them, so the harness follows whatever a kind declares.
Reals (the ``*_real_t`` types, double in the default build) come first in every struct, integer fields after them
(a law number, a counter), which is what CasADi's wrappers (a struct as a vector of its reals) rely on.
"""

from __future__ import annotations

import ctypes as ct
import re
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Any

from underact.codegen.errors import CodegenError
from underact.codegen.functions import CFunction
from underact.codegen.program import Program

_INTS: dict[str, Any] = {"int": ct.c_int, "long": ct.c_long, "unsigned": ct.c_uint}


def _is_real(ctype: str) -> bool:
    return ctype.endswith("_real_t") or ctype in ("double", "float")


@dataclass(frozen=True)
class Field:
    """One member of a struct: C type, name and array dimensions (empty for a scalar)."""

    ctype: str
    name: str
    dims: tuple[int, ...]

    @property
    def paths(self) -> list[str]:
        """Every scalar in memory order: ``K[0][0]``, ``K[0][1]``, … (the name itself for a scalar)."""
        return [self.name + "".join(f"[{i}]" for i in idx) for idx in product(*(range(d) for d in self.dims))]


@dataclass(frozen=True)
class Struct:
    """A ``typedef struct {...} name;`` of a generated header."""

    name: str
    fields: tuple[Field, ...]

    @property
    def reals(self) -> list[str]:
        """The scalar paths of the real members, in memory order."""
        return [p for f in self.fields if _is_real(f.ctype) for p in f.paths]

    @property
    def ints(self) -> list[str]:
        """The scalar paths of the integer members."""
        return [p for f in self.fields if not _is_real(f.ctype) for p in f.paths]

    def ctypes_type(self) -> type[ct.Structure]:
        """A ctypes Structure with this layout (reals as double: the default build)."""
        members = []
        for f in self.fields:
            base: Any = ct.c_double if _is_real(f.ctype) else _INTS[f.ctype]
            for d in reversed(f.dims):
                base = base * d
            members.append((f.name, base))
        return type(self.name, (ct.Structure,), {"_fields_": members})


def _strip_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/", " ", text, flags=re.S)


def structs(header: str) -> dict[str, Struct]:
    """Every typedef'd struct of ``header``, by name; refuses a real member after an integer one."""
    out: dict[str, Struct] = {}
    text = _strip_comments(header)
    for body, name in re.findall(r"typedef struct \{([^{}]*)\}\s*(\w+)\s*;", text):
        fields = []
        seen_int = False
        for decl in body.split(";"):
            m = re.fullmatch(r"\s*(\w+)\s+(\w+)((?:\s*\[\s*\d+\s*\])*)\s*", decl)
            if m is None:
                if decl.strip():
                    raise CodegenError(f"{name}: cannot parse the member {decl.strip()!r}")
                continue
            typ, fname, dims = m.groups()
            if not _is_real(typ) and typ not in _INTS:
                raise CodegenError(f"{name}: member {fname} has type {typ}, neither a real nor an integer")
            if _is_real(typ) and seen_int:
                raise CodegenError(f"{name}: the real member {fname} follows an integer one; the benchmark passes "
                                   "structs to CasADi as vectors of their leading reals")
            seen_int = seen_int or not _is_real(typ)
            fields.append(Field(typ, fname, tuple(int(d) for d in re.findall(r"\d+", dims))))
        out[name] = Struct(name, tuple(fields))
    return out


def prototype(header: str, name: str) -> CFunction:
    """The declaration of ``name`` in ``header`` as a :class:`CFunction` with an empty program (signature only)."""
    text = _strip_comments(header)
    m = re.search(r"^(\w+)\s+" + re.escape(name) + r"\(([^)]*)\);", text, flags=re.M)
    if m is None:
        raise CodegenError(f"no declaration of {name} in the generated header")
    args = tuple(" ".join(a.split()) for a in m.group(2).split(","))
    return CFunction(name=name, args=args, doc="", program=Program((), ()), names=(), returns=m.group(1))


def declares(header: str, name: str) -> bool:
    """Whether ``header`` declares a function ``name``."""
    return re.search(r"^\w+\s+" + re.escape(name) + r"\(", _strip_comments(header), flags=re.M) is not None


@dataclass(frozen=True)
class Layout:
    """The structs of one model's generated C API (plant and controller headers)."""

    structs: dict[str, Struct]

    @property
    def fields(self) -> dict[str, list[str]]:
        """Real members per struct (what the CasADi functions index)."""
        return {k: s.reals for k, s in self.structs.items()}

    @property
    def sizes(self) -> dict[str, int]:
        """Reals per struct."""
        return {k: len(s.reals) for k, s in self.structs.items()}


def read_layout(src: Path, prefix: str) -> Layout:
    """The structs of ``<prefix>_plant.h`` and ``<prefix>_ctrl.h`` in the generated folder ``src``."""
    found: dict[str, Struct] = {}
    for h in (f"{prefix}_plant.h", f"{prefix}_ctrl.h"):
        path = src / h
        if path.is_file():
            found |= structs(path.read_text(encoding="utf-8"))
    return Layout(found)
