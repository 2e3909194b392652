"""model.json's expressions read as data: ``sympy.srepr`` text parsed into whitelisted SymPy nodes, never evaluated.

:func:`parse` is the inverse of :func:`ex` (STYLE item 21; :func:`load_expr` adds the JSON path to its errors).
The text is parsed with ``ast.parse(mode="eval")`` and the tree walked here: only calls of the bare names below,
with the argument shapes srepr writes, build anything, and each is the same constructor call that ``eval`` of the
text made, so the result is equal, with the same srepr. Everything else raises :class:`ArtefactParseError`, naming
the construct and its position.
"""

from __future__ import annotations

import ast
import gc
import re
from typing import Any, NoReturn

import sympy as sp

from underact.base.errors import ArtefactParseError

#: Longest text accepted, in characters (the largest committed expression has 2.6 million).
MAX_TEXT = 8_000_000
#: Deepest nesting of calls and lists accepted (committed expressions nest at most 17 deep).
MAX_DEPTH = 100
#: Largest Float precision (bits) accepted, and largest size (bits) of an exact numeric power SymPy would compute.
MAX_BITS = 1 << 16

_FIX = "the artefact is damaged or was not written by underact; regenerate it with `underact derive`"

#: Calls whose arguments are all expressions (srepr writes sqrt as Pow). Nothing underact writes uses Piecewise,
#: Max, Min or Dummy, so they are refused; add a name here only together with a model that needs it.
_OPERATORS: dict[str, Any] = {
    "Add": sp.Add, "Mul": sp.Mul, "Pow": sp.Pow, "Tuple": sp.Tuple,
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "atan2": sp.atan2,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "exp": sp.exp, "log": sp.log, "Abs": sp.Abs, "sign": sp.sign,
}
#: Matrix constructors: ``M([[...], ...])`` or, for an empty matrix, ``M(rows, cols, [])``.
_MATRICES: dict[str, Any] = {"ImmutableDenseMatrix": sp.ImmutableDenseMatrix, "ImmutableMatrix": sp.ImmutableMatrix,
                             "MutableDenseMatrix": sp.MutableDenseMatrix}
#: Bare names srepr writes for constants.
CONSTANTS: dict[str, Any] = {"pi": sp.pi, "E": sp.E}
#: Bare names srepr writes for non-finite numbers, refused: model.json holds finite expressions only.
_NONFINITE_NAMES = ("oo", "nan", "zoo")
_NONFINITE = frozenset(map(id, (sp.S.NaN, sp.S.Infinity, sp.S.NegativeInfinity, sp.S.ComplexInfinity)))
#: The assumptions Symbol accepts (sympy.core.assumptions), the only keyword arguments Symbol may have.
ASSUMPTIONS = frozenset({
    "algebraic", "antihermitian", "commutative", "complex", "composite", "even", "extended_negative",
    "extended_nonnegative", "extended_nonpositive", "extended_nonzero", "extended_positive", "extended_real",
    "finite", "hermitian", "imaginary", "infinite", "integer", "irrational", "negative", "noninteger", "nonnegative",
    "nonpositive", "nonzero", "odd", "polar", "positive", "prime", "rational", "real", "transcendental", "zero"})
#: The keyword arguments a call may have.
_KEYWORDS = {"Symbol": ASSUMPTIONS, "Float": frozenset({"precision"})}
#: Every name a call may have.
WHITELIST = frozenset({"Symbol", "Integer", "Rational", "Float", *_OPERATORS, *_MATRICES})

_SYMBOL_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_FLOAT_DIGITS = re.compile(r"-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?\Z")


def parse(text: str) -> Any:
    """The expression, matrix or tuple that ``ex`` wrote as ``text``; refuses anything else (ArtefactParseError)."""
    if not isinstance(text, str):
        raise ArtefactParseError(f"expected srepr text, found a JSON {type(text).__name__}; {_FIX}")
    if len(text) > MAX_TEXT:
        raise ArtefactParseError(f"expression text of {len(text)} characters exceeds the limit of {MAX_TEXT}; {_FIX}")
    collecting = gc.isenabled()
    gc.disable()  # neither the tree nor the nodes hold cycles; collecting while ~10^6 are made costs 3-5x the parse
    try:
        try:
            tree = ast.parse(text, mode="eval")
        except (SyntaxError, ValueError, RecursionError, MemoryError) as e:
            raise ArtefactParseError(_syntax_message(text, e)) from None
        return _Reader().expr(tree.body, 1)
    finally:
        if collecting:
            gc.enable()


def _syntax_message(text: str, e: BaseException) -> str:
    depth = deepest = 0
    for m in re.finditer(r"[][()]", text):
        depth += 1 if m.group() in "([" else -1
        deepest = max(deepest, depth)
    if deepest > MAX_DEPTH:
        return f"expression nests {deepest} deep, beyond the limit of {MAX_DEPTH}; {_FIX}"
    if isinstance(e, SyntaxError):
        return f"not srepr text ({e.msg}) at line {e.lineno}, col {e.offset}; {_FIX}"
    return f"not srepr text ({type(e).__name__}: too complex to parse); {_FIX}"


def _what(n: ast.AST) -> str:
    if isinstance(n, ast.Constant):
        return f"literal {str(repr(n.value))[:40]}"
    if isinstance(n, ast.Name):
        return f"name {n.id!r}"
    if isinstance(n, ast.Attribute):
        return f"attribute access '.{n.attr}'"
    if isinstance(n, ast.Call):
        return f"call of {_what(n.func)}" if not isinstance(n.func, ast.Name) else f"call of {n.func.id!r}"
    return {ast.Subscript: "subscript", ast.Lambda: "lambda", ast.List: "list"}.get(type(n), type(n).__name__)


class _Reader:
    def refuse(self, n: ast.AST, what: str) -> NoReturn:
        line, col = getattr(n, "lineno", "?"), getattr(n, "col_offset", -1) + 1
        raise ArtefactParseError(f"{what} at line {line}, col {col}; {_FIX}")

    def expr(self, n: ast.expr, depth: int) -> Any:
        if depth > MAX_DEPTH:
            self.refuse(n, f"expression nested deeper than the limit of {MAX_DEPTH}")
        if isinstance(n, ast.Name) and n.id in CONSTANTS:
            return CONSTANTS[n.id]
        bare = n.operand if isinstance(n, ast.UnaryOp) else n
        if isinstance(bare, ast.Name) and bare.id in _NONFINITE_NAMES:
            self.refuse(n, f"non-finite number {bare.id!r} (model.json holds finite expressions only)")
        if not isinstance(n, ast.Call) or not isinstance(n.func, ast.Name):
            self.refuse(n, f"{_what(n)} where a SymPy node is expected")
        name = n.func.id
        if name not in WHITELIST:
            self.refuse(n, f"call of {name!r}, which is not a whitelisted SymPy node")
        for a in n.args:
            if isinstance(a, ast.Starred):
                self.refuse(a, f"starred argument to {name}")
        for k in n.keywords:
            if k.arg not in _KEYWORDS.get(name, ()):
                self.refuse(k.value, f"keyword argument {'**' if k.arg is None else k.arg + '='} to {name}")
        if name in _OPERATORS:
            args = [self.expr(a, depth + 1) for a in n.args]
            if name == "Pow" and len(args) == 2 and all(isinstance(a, sp.Rational) for a in args):
                base, power = args
                if max(abs(base.p), base.q).bit_length() * abs(power.p) > MAX_BITS:
                    self.refuse(n, f"exact numeric power of more than {MAX_BITS} bits")
            return self.build(n, _OPERATORS[name], args)
        if name in _MATRICES:
            return self.build(n, _MATRICES[name], [self.matrix_arg(a, depth + 1) for a in n.args])
        if name == "Symbol":
            sym = self.literal(n, str)
            if not _SYMBOL_NAME.match(sym) or "__" in sym:
                self.refuse(n.args[0], f"Symbol name {sym[:40]!r} (names are identifiers without '__')")
            assumptions = {str(k.arg): self.bool_literal(k.value) for k in n.keywords}
            return self.build(n, sp.Symbol, [sym], assumptions)
        if name == "Float":
            digits = self.literal(n, str)
            if not _FLOAT_DIGITS.match(digits):
                self.refuse(n.args[0], f"Float digits {digits[:40]!r} (a finite decimal number is expected)")
            precision = {str(k.arg): self.int_literal(k.value) for k in n.keywords}
            if not all(0 < p <= MAX_BITS for p in precision.values()):
                self.refuse(n, f"Float precision outside 1..{MAX_BITS} bits")
            return self.build(n, sp.Float, [digits], precision)
        if len(n.args) != (1 if name == "Integer" else 2):
            self.refuse(n, f"{name} with {len(n.args)} arguments")
        return self.build(n, sp.Integer if name == "Integer" else sp.Rational, [self.int_literal(a) for a in n.args])

    def build(self, n: ast.Call, ctor: Any, args: list[Any], kw: dict[str, Any] | None = None) -> Any:
        try:
            out = ctor(*args, **(kw or {}))
        except (TypeError, ValueError, ArithmeticError, IndexError, NotImplementedError) as e:
            why = (str(e).splitlines() or [type(e).__name__])[0][:80]
            self.refuse(n, f"{ctor.__name__}(...) rejects its arguments ({why})")
        if id(out) in _NONFINITE:
            self.refuse(n, f"{ctor.__name__}(...) is non-finite ({out}; model.json holds finite expressions only)")
        return out

    def literal(self, n: ast.Call, kind: type) -> Any:
        if len(n.args) != 1 or not isinstance(n.args[0], ast.Constant) or type(n.args[0].value) is not kind:
            self.refuse(n, f"{_what(n)} without exactly one {kind.__name__} literal argument")
        return n.args[0].value

    def int_literal(self, n: ast.expr) -> int:
        v = n.operand if isinstance(n, ast.UnaryOp) and isinstance(n.op, ast.USub) else n
        if not isinstance(v, ast.Constant) or type(v.value) is not int:
            self.refuse(n, f"{_what(n)} where an integer literal is expected")
        return -v.value if v is not n else v.value

    def bool_literal(self, n: ast.expr) -> bool:
        if not isinstance(n, ast.Constant) or type(n.value) is not bool:
            self.refuse(n, f"{_what(n)} where True or False is expected")
        return n.value

    def matrix_arg(self, n: ast.expr, depth: int) -> Any:
        if not isinstance(n, ast.List):
            return self.int_literal(n)
        return [[self.expr(e, depth + 2) for e in row.elts] if isinstance(row, ast.List) else self.expr(row, depth + 1)
                for row in n.elts]


def ex(e: sp.Basic) -> str:
    """Exact text of an expression or matrix; matrices are made immutable so the text does not depend on it."""
    if isinstance(e, sp.MatrixBase):
        e = sp.ImmutableMatrix(e)
    return sp.srepr(e)


def load_expr(text: str, where: str = "") -> Any:
    """Inverse of :func:`ex`: the exact expression or matrix back from its srepr text, parsed as data, never run.

    Raises :class:`derive.ArtefactParseError` (a ValueError) for text that is not srepr of whitelisted nodes;
    ``where`` (the JSON path of the text, e.g. ``model.json["xc_ddot"]``) then prefixes the message.
    """
    if not where:
        return parse(text)
    try:
        return parse(text)
    except ArtefactParseError as e:
        raise ArtefactParseError(f"{where}: {e}") from e
