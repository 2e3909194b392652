"""ctypes layouts and Python enums of a generated C API, built from its manifest (:mod:`underact.codegen.manifest`).

What the binding, the batch simulator and the benchmark lay out is what codegen declared: a struct of the
manifest becomes a ``ctypes.Structure`` (reals as the build's real type), an enum an ``IntEnum``.
"""

from __future__ import annotations

import ctypes as ct
from enum import IntEnum
from itertools import product
from typing import Any

from underact.codegen.layout import Enum, Field, Struct
from underact.codegen.manifest import ManifestError

_INTS: dict[str, Any] = {"int": ct.c_int, "long": ct.c_long, "unsigned long": ct.c_ulong, "unsigned": ct.c_uint,
                         "size_t": ct.c_size_t}


def is_real(ctype: str) -> bool:
    """Whether a C type is one of the generated real types (or double/float)."""
    return ctype.endswith("_real_t") or ctype in ("double", "float")


def scalar_type(ctype: str, *, real: Any = ct.c_double, ctrl_real: Any = None) -> Any:
    """The ctypes type of a scalar C type: the plant's reals as ``real``, the controller's as ``ctrl_real``."""
    if ctype.endswith("_ctrl_real_t"):
        return ctrl_real if ctrl_real is not None else real
    if is_real(ctype):
        return real
    if ctype in _INTS:
        return _INTS[ctype]
    raise ManifestError(f"the manifest declares a member of type {ctype!r}, which no reader lays out; regenerate "
                        "the C with `underact codegen`")


def field_type(f: Field, *, real: Any = ct.c_double, ctrl_real: Any = None) -> Any:
    """The ctypes type of a member (arrays nested, row-major)."""
    base = scalar_type(f.ctype, real=real, ctrl_real=ctrl_real)
    for d in reversed(f.dims):
        base = base * d
    return base


def structure(s: Struct, *, real: Any = ct.c_double, ctrl_real: Any = None,
              name: str | None = None) -> type[ct.Structure]:
    """A ``ctypes.Structure`` with the layout of a manifest struct."""
    fields = [(f.name, field_type(f, real=real, ctrl_real=ctrl_real)) for f in s.fields]
    return type(name or s.name, (ct.Structure,), {"_fields_": fields})


def scalar_paths(f: Field) -> list[str]:
    """Every scalar of a member in memory order: ``K[0][0]``, ``K[0][1]``, … (the name itself for a scalar)."""
    return [f.name + "".join(f"[{i}]" for i in idx) for idx in product(*(range(d) for d in f.dims))]


def int_enum(e: Enum, name: str, doc: str = "") -> type[IntEnum]:
    """An IntEnum of a manifest enum (member names without the C prefix)."""
    cls = IntEnum(name, [(m.name, m.value) for m in e.members])  # type: ignore[misc]
    cls.__doc__ = doc or f"{e.ctype or e.key} of the generated C ({e.prefix}*), from its manifest."
    return cls
