"""Straight-line programs: what one generated C function computes, before it is printed.

A :class:`Program` is a list of temporaries (symbol = expression of the inputs and earlier temporaries) and a list
of outputs (C lvalue = expression). :class:`Builder` makes one: common subexpression elimination with temporaries
named ``t0, t1, …`` in SymPy's canonical order, and unrolled linear algebra (an LDLᵀ solve of a small symmetric
positive definite system, a diagonal solve) whose every intermediate is a named temporary, so nothing grows into
the explicit inverse. The same program goes to the SymPy printer (:func:`print_body`) or to CasADi
(``codegen.casadi_backend``), so the two backends compute the same arithmetic.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import sympy as sp

from underact.codegen.errors import CodegenError
from underact.codegen.printer import RealCPrinter


@dataclass(frozen=True)
class Program:
    """Temporaries then outputs; ``comments`` maps a temporary's index to a line printed above it."""

    temps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    comments: tuple[tuple[int, str], ...] = ()

    @property
    def temp_symbols(self) -> tuple[sp.Symbol, ...]:
        """The temporaries' symbols, in order."""
        return tuple(s for s, _ in self.temps)


def _is_atom(e: sp.Expr) -> bool:
    return bool(e.is_Atom) or (e.is_Mul and len(e.args) == 2 and e.args[0] == -1 and e.args[1].is_Atom)


class Builder:
    """Accumulates the temporaries of one program, in order."""

    def __init__(self, *, reserved: Iterable[sp.Symbol] = ()) -> None:
        self._temps: list[tuple[sp.Symbol, sp.Expr]] = []
        self._comments: list[tuple[int, str]] = []
        self._count = 0
        self._known: dict[sp.Expr, sp.Symbol] = {}
        self._reserved = {s.name for s in reserved}

    def _fresh(self, name: str | None = None) -> sp.Symbol:
        if name is None:
            name = f"t{self._count}"
            self._count += 1
        if name in self._reserved or any(s.name == name for s, _ in self._temps):
            raise CodegenError(f"temporary name {name!r} collides with an input or an earlier temporary; rename "
                               "the model symbol or give the builder another name")
        return sp.Symbol(name)

    def comment(self, text: str) -> None:
        """A comment line printed above the next temporary."""
        self._comments.append((len(self._temps), text))

    def let(self, expr: sp.Expr, name: str | None = None) -> sp.Expr:
        """A temporary for ``expr``, or ``expr`` itself when it is a number, a symbol or its negation."""
        expr = sp.sympify(expr)
        if _is_atom(expr):
            return expr
        if expr in self._known:
            return self._known[expr]
        s = self._fresh(name)
        self._temps.append((s, expr))
        self._known[expr] = s
        return s

    def cse(self, exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
        """Common subexpressions of ``exprs`` as temporaries ``t<k>``; the reduced expressions are returned."""
        exprs = [sp.sympify(e) for e in exprs]
        names = {s.name for e in exprs for s in e.free_symbols}
        start = self._count

        def gen() -> Iterable[sp.Symbol]:
            k = start
            while True:
                if f"t{k}" in names:
                    raise CodegenError(f"an input symbol is called t{k}, the name of a CSE temporary")
                yield sp.Symbol(f"t{k}")
                k += 1

        repl, reduced = sp.cse(exprs, symbols=iter(gen()), order="canonical")
        for s, e in repl:
            self._temps.append((s, e))
            self._known.setdefault(e, s)
        self._count = start + len(repl)
        return list(reduced)

    def cse_matrices(self, mats: Sequence[sp.Matrix]) -> list[sp.Matrix]:
        """:meth:`cse` over every entry of several matrices at once; the reduced matrices are returned."""
        flat = [e for m in mats for e in m]
        red = self.cse(flat)
        out, k = [], 0
        for m in mats:
            n = m.rows * m.cols
            out.append(sp.Matrix(m.rows, m.cols, red[k:k + n]))
            k += n
        return out

    def named(self, m: sp.Matrix, stem: str) -> sp.Matrix:
        """Each non-trivial entry of ``m`` as a temporary ``<stem><i><j>`` (zeros and atoms stay as they are)."""
        return sp.Matrix(m.rows, m.cols, lambda i, j: self.let(m[i, j], f"{stem}{i}{j}" if m.cols > 1
                                                                else f"{stem}{i}"))

    def solve_diagonal(self, d: Sequence[sp.Expr], B: sp.Matrix, stem: str) -> sp.Matrix:
        """D⁻¹B for a diagonal D: one reciprocal per row, then products."""
        inv = [self.let(1 / sp.sympify(di), f"{stem}i{i}") for i, di in enumerate(d)]
        return sp.Matrix(B.rows, B.cols, lambda i, j: inv[i] * B[i, j])

    def expand_temps(self, e: sp.Expr) -> sp.Expr:
        """``e`` with every temporary replaced by its definition, down to the inputs."""
        defs = dict(self._temps)
        for _ in range(len(defs) + 1):
            nxt = e.xreplace(defs)
            if nxt == e:
                return e
            e = nxt
        raise CodegenError("the temporaries are cyclic")  # unreachable: each refers to earlier ones only

    def _simplified(self, e: sp.Expr, simplify: Callable[[sp.Expr], sp.Expr] | None) -> sp.Expr:
        """``e``, or its simplification over the inputs when that has fewer operations than ``e`` expanded."""
        if simplify is None:
            return e
        full = self.expand_temps(sp.sympify(e))
        simp = simplify(full)
        return simp if sp.count_ops(simp) < sp.count_ops(full) else e

    def solve_ldlt(self, M: sp.Matrix, B: sp.Matrix, stem: str, *,
                   simplify: Callable[[sp.Expr], sp.Expr] | None = None) -> sp.Matrix:
        """M⁻¹B for a symmetric positive definite M, by an unrolled LDLᵀ factorisation (lower triangle of M read).

        n reciprocals, no square roots; structural zeros of M drop out of the products. Intermediates:
        ``<stem>d<j>`` (D), ``<stem>e<i><j>`` (L D), ``<stem>l<i><j>`` (L), ``<stem>z``/``<stem>x`` (the sweeps).
        With ``simplify``, each entry of the factorisation (D⁻¹, L D, L) is also simplified over the inputs and the
        simpler form kept: in a mass matrix, sin² + cos² = 1 often makes pivots independent of the angles, which
        takes the reciprocals off the path that starts at the trigonometric calls.
        """
        n = M.rows
        if M.cols != n or B.rows != n:
            raise CodegenError(f"solve_ldlt needs a square M and a B with as many rows: got M {M.shape}, "
                               f"B {B.shape}")
        self.comment(f"LDL^T factorisation of the symmetric {n}x{n} matrix, unrolled")
        L: dict[tuple[int, int], sp.Expr] = {}
        E: dict[tuple[int, int], sp.Expr] = {}
        inv: list[sp.Expr] = []
        for j in range(n):
            d = M[j, j] - sum((L[j, k] * E[j, k] for k in range(j)), sp.Integer(0))
            d_s = self._simplified(d, simplify)
            dj = self.let(d_s, f"{stem}d{j}")
            # A simplified pivot p/q gives its reciprocal as q/p: one division, not two.
            inv.append(self.let(1 / d_s if d_s is not d else 1 / dj, f"{stem}id{j}"))
            for i in range(j + 1, n):
                e = M[i, j] - sum((L[i, k] * E[j, k] for k in range(j)), sp.Integer(0))
                E[i, j] = self.let(self._simplified(e, simplify), f"{stem}e{i}{j}")
                L[i, j] = self.let(self._simplified(E[i, j] * inv[j], simplify), f"{stem}l{i}{j}")
        self.comment("forward, diagonal and backward sweeps")
        X = sp.zeros(n, B.cols)
        for c in range(B.cols):
            z: list[sp.Expr] = []
            for i in range(n):
                zi = B[i, c] - sum((L[i, k] * z[k] for k in range(i)), sp.Integer(0))
                z.append(self.let(zi, f"{stem}z{i}_{c}" if B.cols > 1 else f"{stem}z{i}"))
            x: dict[int, sp.Expr] = {}
            for i in reversed(range(n)):
                xi = z[i] * inv[i] - sum((L[k, i] * x[k] for k in range(i + 1, n)), sp.Integer(0))
                x[i] = self.let(xi, f"{stem}x{i}_{c}" if B.cols > 1 else f"{stem}x{i}")
            for i in range(n):
                X[i, c] = x[i]
        return X

    def program(self, outputs: Sequence[tuple[str, sp.Expr]]) -> Program:
        """The program of the temporaries the outputs need (the others are dropped) and these outputs."""
        outs = tuple((k, sp.sympify(v)) for k, v in outputs)
        needed: set[sp.Basic] = set().union(*(e.free_symbols for _, e in outs)) if outs else set()
        keep = [False] * len(self._temps)
        for i in reversed(range(len(self._temps))):
            s, e = self._temps[i]
            if s in needed:
                keep[i] = True
                needed |= e.free_symbols
        index = {}
        kept: list[tuple[sp.Symbol, sp.Expr]] = []
        for i, t in enumerate(self._temps):
            index[i] = len(kept)
            if keep[i]:
                kept.append(t)
        index[len(self._temps)] = len(kept)
        comments = tuple((index[i], text) for i, text in self._comments)
        return Program(tuple(kept), outs, comments)


class Invariants:
    """Subexpressions over the parameters alone, hoisted out of the programs that use them.

    Loop-invariant code motion, "the loop" being every call between two parameter changes.
    :func:`hoist` replaces each maximal parameter-only subexpression of a program (a pivot 1/(m_F + m_O), a
    product m_F r_O, a sin of a constant angle) by a constant (``<stem><i>``), shared by every program that needs the
    same expression; :meth:`program` computes them all, in order (a constant may use earlier ones), for the
    function that refreshes them after a parameter change.
    """

    def __init__(self, parameters: Iterable[sp.Symbol], *, stem: str = "k") -> None:
        self.parameters = frozenset(parameters)
        self._stem = stem
        self._defs: list[tuple[sp.Symbol, sp.Expr]] = []
        self._known: dict[sp.Expr, sp.Symbol] = {}

    @property
    def constants(self) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
        """(k_i, its expression over the parameters and earlier constants), in order."""
        return tuple(self._defs)

    @property
    def symbols(self) -> frozenset[sp.Symbol]:
        """The constants' symbols."""
        return frozenset(s for s, _ in self._defs)

    def constant(self, e: sp.Expr) -> sp.Symbol:
        """The constant for ``e`` (a new one unless ``e`` was hoisted before)."""
        if e not in self._known:
            k = sp.Symbol(f"{self._stem}{len(self._defs)}", real=True)
            self._defs.append((k, e))
            self._known[e] = k
        return self._known[e]

    def invariant(self, e: sp.Basic) -> bool:
        """``e`` depends on parameters and constants only, and on at least one of them."""
        fs = e.free_symbols
        return bool(fs) and fs <= self.parameters | self.symbols

    def rewrite(self, e: sp.Expr) -> sp.Expr:
        """``e`` with its maximal non-trivial invariant subexpressions replaced by constants."""
        if not e.args:
            return e
        if self.invariant(e):
            return e if _is_atom(e) else self.constant(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            inv = [a for a in e.args if self.invariant(a)]
            if len(inv) >= 2 or (len(inv) == 1 and not _is_atom(inv[0])):
                nums = [a for a in e.args if a.is_Number]
                rest = [self.rewrite(a) for a in e.args if not a.is_Number and not self.invariant(a)]
                return e.func(self.constant(e.func(*nums, *inv)), *rest)
        return e.func(*(self.rewrite(a) for a in e.args))

    def program(self, lvalue: Callable[[int], str]) -> Program:
        """The constants as outputs ``lvalue(i) = expression`` in order."""
        return Program((), tuple((lvalue(i), e) for i, (_, e) in enumerate(self._defs)))


def hoist(prog: Program, inv: Invariants) -> Program:
    """``prog`` with its parameter-only temporaries and subexpressions taken out as constants of ``inv``.

    A temporary whose expression is invariant becomes a constant itself (and is dropped); the others, and the
    outputs, are rewritten by :meth:`Invariants.rewrite`. The program computes the same values as long as the
    constants are those of the current parameters.
    """
    rep: dict[sp.Symbol, sp.Expr] = {}
    temps: list[tuple[sp.Symbol, sp.Expr]] = []
    index: dict[int, int] = {}
    for i, (s, e) in enumerate(prog.temps):
        index[i] = len(temps)
        e = e.xreplace(rep)
        if inv.invariant(e):
            rep[s] = e if _is_atom(e) else inv.constant(e)
            continue
        temps.append((s, inv.rewrite(e)))
    index[len(prog.temps)] = len(temps)
    outs = tuple((k, inv.rewrite(e.xreplace(rep))) for k, e in prog.outputs)
    comments = tuple((index[i], text) for i, text in prog.comments)
    return Program(tuple(temps), outs, comments)


def cse_program(outputs: Sequence[tuple[str, sp.Expr]], *, reserved: Iterable[sp.Symbol] = ()) -> Program:
    """The simplest program: CSE over the output expressions."""
    b = Builder(reserved=reserved)
    red = b.cse([e for _, e in outputs])
    return b.program([(k, e) for (k, _), e in zip(outputs, red, strict=True)])


def print_body(prog: Program, printer: RealCPrinter, *, real_t: str, indent: str = "  ") -> str:
    """The C statements of ``prog``: ``const real_t t0 = …;`` lines, then ``out = …;`` (or ``return …;``) lines."""
    comments: dict[int, list[str]] = {}
    for i, text in prog.comments:
        comments.setdefault(i, []).append(text)
    lines = []
    for i, (s, e) in enumerate(prog.temps):
        lines += [f"{indent}/* {c} */" for c in comments.get(i, [])]
        lines.append(f"{indent}const {real_t} {s.name} = {printer.doprint(e)};")
    lines += [f"{indent}/* {c} */" for c in comments.get(len(prog.temps), [])]
    for lhs, e in prog.outputs:
        if lhs == "return":
            lines.append(f"{indent}return {printer.doprint(e)};")
        else:
            lines.append(f"{indent}{lhs} = {printer.doprint(e)};")
    return "\n".join(lines)


_TOKEN = re.compile(r"\s*(?:([A-Za-z_][A-Za-z_0-9]*)|(\d+\.?\d*(?:[eE][-+]?\d+)?f?|\.\d+(?:[eE][-+]?\d+)?f?)|(.))")


_KEYWORDS = frozenset({"if", "for", "while", "switch", "return", "sizeof"})


@dataclass(frozen=True)
class OpCount:
    """Arithmetic in a C function body, counted from its text (the same rule for both backends)."""

    add: int
    mul: int
    div: int
    call: int
    assignments: int

    @property
    def total(self) -> int:
        """Additions, multiplications, divisions and calls together."""
        return self.add + self.mul + self.div + self.call


def count_ops(body: str, *, literal_macro: str = "", square_calls: Sequence[str] = ("casadi_sq",)) -> OpCount:
    """Count binary +/- (subtractions included), *, /, and calls of functions or math macros in C text.

    Unary minus and member access (``p->m``) are free; the literal macro (``<P>R(…)``) is no call;
    ``casadi_sq(x)`` counts as a multiplication.
    """
    add = mul = div = call = assign = 0
    prev = ""
    body = re.sub(r"/\*.*?\*/", " ", body, flags=re.S).replace("->", ".")  # member access is no subtraction
    toks = [m.groups() for m in _TOKEN.finditer(body)]
    for i, (ident, num, op) in enumerate(toks):
        if ident:
            nxt = toks[i + 1][2] if i + 1 < len(toks) else None
            if nxt == "(" and ident != literal_macro and ident not in _KEYWORDS:
                if ident in square_calls:
                    mul += 1
                else:
                    call += 1
            prev = "operand"
        elif num:
            prev = "operand"
        elif op in "+-":
            if prev in ("operand", ")", "]"):
                add += 1
            prev = op
        elif op == "*":
            if prev in ("operand", ")", "]"):
                mul += 1
            prev = op
        elif op == "/":
            div += 1
            prev = op
        elif op == "=":
            assign += 1
            prev = op
        elif op is not None:
            prev = op
    return OpCount(add, mul, div, call, assign)
