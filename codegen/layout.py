"""The declarations of the generated C API as data: structs, enums, functions; one source for the C and the manifest.

A header's struct typedefs and enums are :class:`Struct` and :class:`Enum` values rendered into its template
(:meth:`Struct.c`, :meth:`Enum.c`), and the same values go into ``manifest.json`` (:meth:`Struct.doc`, …), so the
text and its description cannot disagree. A function is a :class:`Function`: the hand-written prototypes of the
templates are declared here (:func:`plant_functions`, :func:`batch_functions`, and each controller kind's in
:mod:`underact.codegen.layout_ctrl`), the printed ones come from their :class:`~underact.codegen.functions.CFunction`
(:func:`from_cfunction`). Array lengths are numbers, as the header declares them once substituted.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

#: Where the trailing comment of a struct member starts (members longer than this put it one space after).
_COMMENT_COLUMN = 40
_WIDTH = 120


def _comment_lines(lead: str, doc: str, *, column: int) -> list[str]:
    """``lead`` followed by ``/* doc */``, wrapped at the line width with continuation lines under the comment."""
    if not doc:
        return [lead]
    start = max(column, len(lead) + 1)
    room = max(_WIDTH - start - 3, 30)
    parts = textwrap.wrap(doc, room - 3) or [""]
    pad = " " * start
    if len(parts) == 1:
        return [f"{lead.ljust(start)}/* {parts[0]} */"]
    out = [f"{lead.ljust(start)}/* {parts[0]}"]
    out += [f"{pad} * {p}" for p in parts[1:-1]]
    out.append(f"{pad} * {parts[-1]} */")
    return out


def block_comment(doc: str, indent: str = "") -> str:
    """``doc`` as a C block comment of lines of at most 120 characters (empty for no doc)."""
    if not doc:
        return ""
    parts = textwrap.wrap(doc, _WIDTH - 6 - len(indent))
    if len(parts) == 1 and len(parts[0]) + len(indent) + 6 <= _WIDTH:
        return f"{indent}/* {parts[0]} */"
    lines = [f"{indent}/* {parts[0]}"] + [f"{indent} * {p}" for p in parts[1:]]
    lines[-1] += " */"
    return "\n".join(lines)


@dataclass(frozen=True)
class Field:
    """One struct member: C type (a ``*_real_t``, ``int``, ``long``, ``unsigned long``), name, array lengths."""

    ctype: str
    name: str
    dims: tuple[int, ...] = ()
    doc: str = ""

    def doc_dict(self) -> dict[str, Any]:
        """The manifest's entry."""
        return {"type": self.ctype, "name": self.name, "dims": list(self.dims)}


@dataclass(frozen=True)
class Struct:
    """A ``typedef struct { ... } name;`` of a header."""

    name: str
    fields: tuple[Field, ...]
    doc: str = ""

    def c(self) -> str:
        """The typedef with its comment."""
        lines = [block_comment(self.doc)] if self.doc else []
        lines.append("typedef struct {")
        for f in self.fields:
            decl = f"  {f.ctype} {f.name}" + "".join(f"[{d}]" for d in f.dims) + ";"
            lines += _comment_lines(decl, f.doc, column=_COMMENT_COLUMN)
        lines.append(f"}} {self.name};")
        return "\n".join(lines)

    def doc_dict(self) -> dict[str, Any]:
        """The manifest's entry."""
        return {"fields": [f.doc_dict() for f in self.fields]}

    def field(self, name: str) -> Field:
        """The member ``name`` (KeyError without it)."""
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name} has no member {name}")


@dataclass(frozen=True)
class Member:
    """One value of an enum (``name`` without the enum's prefix: ``OK`` of ``<P>_CTRL_OK``)."""

    name: str
    value: int
    doc: str = ""


@dataclass(frozen=True)
class Enum:
    """A set of named integers of a header: a ``typedef enum`` (``ctype``) or ``#define`` constants (no ctype).

    The C names are ``prefix + member.name`` (``prefix`` = ``<P>_CTRL_``, ``<P>_SIM_``, …).
    """

    key: str
    prefix: str
    members: tuple[Member, ...]
    ctype: str | None = None
    doc: str = ""

    def c(self) -> str:
        """The C text: the typedef enum with a comment above each value, or the ``#define`` lines."""
        lines = [block_comment(self.doc)] if self.doc else []
        if self.ctype is None:
            for m in self.members:
                value = str(m.value) if m.value >= 0 else f"({m.value})"
                lines += _comment_lines(f"#define {self.prefix}{m.name} {value}", m.doc, column=36)
            return "\n".join(lines)
        lines.append("typedef enum {")
        for i, m in enumerate(self.members):
            if m.doc:
                lines.append(block_comment(m.doc, "  "))
            lines.append(f"  {self.prefix}{m.name} = {m.value}{',' if i < len(self.members) - 1 else ''}")
        lines.append(f"}} {self.ctype};")
        return "\n".join(lines)

    def values(self) -> dict[str, int]:
        """Member name (without the prefix) -> value."""
        return {m.name: m.value for m in self.members}

    def doc_dict(self) -> dict[str, Any]:
        """The manifest's entry."""
        return {"type": self.ctype, "prefix": self.prefix,
                "members": [{"name": m.name, "value": m.value} for m in self.members]}


@dataclass(frozen=True)
class Arg:
    """One parameter of a function: type without ``const`` and ``*``, name, pointer, const, array lengths."""

    ctype: str
    name: str
    pointer: bool = False
    const: bool = False
    dims: tuple[int, ...] = ()

    def c(self) -> str:
        """The C parameter declaration."""
        return (("const " if self.const else "") + self.ctype + (" *" if self.pointer else " ") + self.name
                + "".join(f"[{d}]" for d in self.dims))

    def doc_dict(self) -> dict[str, Any]:
        """The manifest's entry."""
        return {"type": self.ctype, "name": self.name, "pointer": self.pointer, "const": self.const,
                "dims": list(self.dims)}


@dataclass(frozen=True)
class Function:
    """A public function of a header: return type (``void``, ``int``, ``const char *``, a real type …) and args."""

    name: str
    returns: str
    args: tuple[Arg, ...] = ()

    def c(self) -> str:
        """The prototype (without the semicolon)."""
        ret = self.returns if self.returns.endswith("*") else self.returns + " "
        return f"{ret}{self.name}({', '.join(a.c() for a in self.args) or 'void'})"

    def declaration(self) -> str:
        """The prototype for a header, wrapped at 120 columns (continuation lines indented by four)."""
        ret = self.returns if self.returns.endswith("*") else self.returns + " "
        parts = [a.c() for a in self.args] or ["void"]
        lines, line = [], f"{ret}{self.name}("
        for i, part in enumerate(parts):
            piece = part + (", " if i < len(parts) - 1 else ");")
            if len(line) + len(piece.rstrip()) > _WIDTH and line.strip():
                lines.append(line.rstrip())
                line = "    "
            line += piece
        lines.append(line.rstrip())
        return "\n".join(lines)

    def doc_dict(self) -> dict[str, Any]:
        """The manifest's entry."""
        return {"returns": self.returns, "args": [a.doc_dict() for a in self.args]}


_DECL = re.compile(r"(?P<const>const\s+)?(?P<type>\w+(?:\s+\w+)*?)\s*(?P<ptr>\*?)\s*(?P<name>\w+)"
                   r"\s*(?P<dims>(?:\[\s*\d+\s*\])*)")


def arg_of(decl: str) -> Arg:
    """An :class:`Arg` of one parameter declaration the emitter wrote (``const <p>_real_t x[4]``)."""
    m = _DECL.fullmatch(" ".join(decl.split()))
    if m is None:
        raise ValueError(f"the parameter declaration {decl!r} is not 'type name' or 'type name[n]'")
    return Arg(m["type"], m["name"], pointer=m["ptr"] == "*", const=m["const"] is not None,
               dims=tuple(int(d) for d in re.findall(r"\d+", m["dims"])))


def from_cfunction(fn: Any) -> Function:
    """The :class:`Function` of a printed :class:`~underact.codegen.functions.CFunction`."""
    return Function(fn.name, fn.returns, tuple(arg_of(a) for a in fn.args))


def from_identity(functions: Sequence[tuple[str, str, str, str]]) -> list[Function]:
    """The identity functions (:class:`underact.codegen.indices.Identity`): no arguments."""
    return [Function(name, " ".join(ret.replace("*", " *").split())) for ret, name, _, _ in functions]


def fn(name: str, returns: str, *args: Arg) -> Function:
    """Shorthand for a :class:`Function`."""
    return Function(name, returns, tuple(args))


def ptr(ctype: str, name: str, *, const: bool = False) -> Arg:
    """A pointer parameter ``[const] ctype *name``."""
    return Arg(ctype, name, pointer=True, const=const)


def arr(ctype: str, name: str, n: int, *, const: bool = False) -> Arg:
    """An array parameter ``[const] ctype name[n]``."""
    return Arg(ctype, name, const=const, dims=(n,))


def val(ctype: str, name: str) -> Arg:
    """A scalar parameter."""
    return Arg(ctype, name)


@dataclass(frozen=True)
class HeaderLayout:
    """What one generated header declares: structs, enums (and ``#define`` constant groups), functions, sizes."""

    header: str
    structs: tuple[Struct, ...] = ()
    enums: tuple[Enum, ...] = ()
    functions: tuple[Function, ...] = ()
    constants: dict[str, int] | None = None

    def prototypes(self, prefix: str) -> dict[str, str]:
        """``fn_<name without the prefix>`` → the rendered prototype: the template placeholders of its functions."""
        return {f"fn_{f.name.removeprefix(prefix + '_')}": f.declaration() for f in self.functions}


# The plant -----------------------------------------------------------------------------------------------------

def params_struct(p: str, params: Sequence[tuple[str, str]], ncache: int) -> Struct:
    """``<p>_params_t``: one real per parameter (name, comment), then the cache."""
    return Struct(f"{p}_params_t", tuple(Field(f"{p}_real_t", n, (), d) for n, d in params)
                  + (Field(f"{p}_real_t", "cache", (max(ncache, 1),),
                           f"{ncache} parameter-only subexpressions: {p}_params_update_cache"),))


def baumgarte_struct(p: str) -> Struct:
    """``<p>_baumgarte_t`` of a constrained plant."""
    r = f"{p}_real_t"
    return Struct(f"{p}_baumgarte_t", (Field(r, "alpha", (), "1/s"), Field(r, "beta", (), "1/s")),
                  doc="Baumgarte gains of the full model: the constraint error e obeys e'' + 2 alpha e' + beta^2 e "
                      "= 0.")


def plant_functions(p: str, *, nx: int, nu: int, nz: int, nl: int, constrained: bool,
                    contact: bool) -> list[Function]:
    """The hand-written prototypes of ``<p>_plant.h`` (plant.h.in, plant_constrained.h.in, plant_contact.h.in)."""
    r, P, B = f"{p}_real_t", f"{p}_params_t", f"{p}_baumgarte_t"
    out = [fn(f"{p}_params_default", "void", ptr(P, "p")), fn(f"{p}_params_update_cache", "void", ptr(P, "p")),
           fn(f"{p}_params_cache_size", "int"), fn(f"{p}_params_cache_stale", "int", ptr(P, "p", const=True)),
           fn(f"{p}_params_check", "int", ptr(P, "p", const=True)),
           fn(f"{p}_params_check_field", "const char *", val("int", "status")),
           fn(f"{p}_params_update_derived", "void", ptr(P, "p")),
           fn(f"{p}_reduced_rk4_step", "void", ptr(P, "p", const=True), arr(r, "x", nx, const=True),
              arr(r, "u", nu, const=True), val(r, "h"), arr(r, "x_next", nx))]
    if constrained:
        out += [fn(f"{p}_baumgarte_for_step", "void", val(r, "h"), ptr(B, "bg")),
                fn(f"{p}_full_rhs", "void", ptr(P, "p", const=True), ptr(B, "bg", const=True),
                   arr(r, "z", nz, const=True), arr(r, "u", nu, const=True), arr(r, "zdot", nz)),
                fn(f"{p}_reduced_residuals", "void", ptr(P, "p", const=True), arr(r, "x", nx, const=True),
                   arr(r, "res", 2 * nl)),
                fn(f"{p}_full_rk4_step", "void", ptr(P, "p", const=True), ptr(B, "bg", const=True),
                   arr(r, "z", nz, const=True), arr(r, "u", nu, const=True), val(r, "h"), arr(r, "z_next", nz))]
    if contact:
        out += [fn(f"{p}_full_contact_force", "void", ptr(P, "p", const=True), ptr(B, "bg", const=True),
                   arr(r, "z", nz, const=True), arr(r, "u", nu, const=True), arr(r, "f", nl)),
                fn(f"{p}_reduced_contact_force", "void", ptr(P, "p", const=True), arr(r, "x", nx, const=True),
                   arr(r, "u", nu, const=True), arr(r, "f", nl))]
    return out
