"""What the benchmark reads of a generated C API: struct layouts and prototypes, from the folder's manifest.

The plant's ``<p>_params_t`` (with its cache) and ``<p>_baumgarte_t``, every controller kind's
``<p>_ctrl_config_t`` and ``<p>_ctrl_state_t``, and the prototypes of the benchmarked functions come from
``manifest.json`` as ``underact codegen`` wrote it (:func:`underact.codegen.manifest.load`, which refuses a folder
whose C does not match it), so the harness follows whatever a kind declares. Reals (the ``*_real_t`` types, double
in the default build) come first in every struct, integer fields after them (a law number, a counter), which is
what CasADi's wrappers (a struct as a vector of its reals) rely on.
"""

from __future__ import annotations

import ctypes as ct
from dataclasses import dataclass
from pathlib import Path

from underact.codegen import cstructs, layout, manifest
from underact.codegen.errors import CodegenError
from underact.codegen.functions import CFunction
from underact.codegen.program import Program


@dataclass(frozen=True)
class Struct:
    """A struct of the generated C API with the benchmark's views of it (its reals, its integers)."""

    decl: layout.Struct

    @property
    def name(self) -> str:
        """The C type name."""
        return self.decl.name

    @property
    def fields(self) -> tuple[layout.Field, ...]:
        """The members in declaration order."""
        return self.decl.fields

    @property
    def reals(self) -> list[str]:
        """The scalar paths of the real members, in memory order."""
        return [p for f in self.fields if cstructs.is_real(f.ctype) for p in cstructs.scalar_paths(f)]

    @property
    def ints(self) -> list[str]:
        """The scalar paths of the integer members."""
        return [p for f in self.fields if not cstructs.is_real(f.ctype) for p in cstructs.scalar_paths(f)]

    def ctypes_type(self) -> type[ct.Structure]:
        """A ctypes Structure with this layout (reals as double: the default build)."""
        return cstructs.structure(self.decl)


def _checked(s: layout.Struct) -> Struct:
    """Refuse a struct whose real member follows an integer one (CasADi gets the leading reals as a vector)."""
    seen_int = False
    for f in s.fields:
        real = cstructs.is_real(f.ctype)
        if real and seen_int:
            raise CodegenError(f"{s.name}: the real member {f.name} follows an integer one; the benchmark passes "
                               "structs to CasADi as vectors of their leading reals")
        seen_int = seen_int or not real
    return Struct(s)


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
    """The structs ``<prefix>_plant.h`` and ``<prefix>_ctrl.h`` of the generated folder ``src`` declare."""
    man = manifest.load(src)
    headers = (f"{prefix}_plant.h", f"{prefix}_ctrl.h")
    return Layout({n: _checked(s) for n, s in man.structs.items() if man.headers[n] in headers})


def declares(src: Path, name: str) -> bool:
    """Whether the generated C of ``src`` declares a function ``name``."""
    return name in manifest.load(src).functions


def prototype(src: Path, name: str) -> CFunction:
    """The declaration of ``name`` as a :class:`CFunction` with an empty program (signature only)."""
    fn = manifest.load(src).functions.get(name)
    if fn is None:
        raise CodegenError(f"the generated C of {src} declares no {name}")
    return CFunction(name=name, args=tuple(a.c() for a in fn.args), doc="", program=Program((), ()), names=(),
                     returns=fn.returns)
