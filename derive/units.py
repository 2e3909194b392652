"""Units of the state, inputs and outputs: declared by the model, or inferred by dimensional analysis of the mechanics.

A model declares a unit for every parameter ("kg m^2", "N s/m", ...); it may declare those of its coordinates,
velocities, inputs and outputs (``MechanicalModel.quantities``), and whatever it leaves out follows from the physics
(derive fills it into model.json's ``quantities`` with :func:`complete`, which also refuses a declared unit the
mechanics contradict). Every term of the kinetic and potential energy is in J, the virtual work
(B u)ᵢ δqᵢ and the dissipation Qᵢ δqᵢ too, the terms of each constraint row A(q) q̇ agree, q = q(x_c) and
q̇ = S ν hold dimensionally, and the argument of sin, cos, exp is dimensionless. Written as exponents of
(kg, m, s), each of these is a linear equation in the unknown exponents of the coordinates, speeds and inputs;
they are solved exactly (SymPy's Gauss–Jordan over the rationals) and an entry is known when the equations fix it.

Parameters keep the units they declare. Display: a coordinate or speed without kg and m is an angle, shown as
``rad`` (``rad/s``, ``rad/s^2``); an input in kg m s⁻² is ``N``, in kg m² s⁻² ``N m``. Units of derived
quantities (gains, matrix entries) are quotients of these (:func:`ratio`: ``N m/rad``, ``1/s``), with like
symbols cancelled and nothing converted. An entry the equations leave open (or a parameter unit this parser does
not know) is ``?``: never a guess.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy as sp

from underact.derive.errors import ModelError
from underact.derive.safe_expr import load_expr

#: Base dimensions (kg, m, s) of the unit symbols the parser knows; rad and 1 are dimensionless.
BASE: dict[str, tuple[int, int, int]] = {
    "kg": (1, 0, 0), "g": (1, 0, 0), "m": (0, 1, 0), "s": (0, 0, 1), "N": (1, 1, -2), "J": (1, 2, -2),
    "W": (1, 2, -3), "Hz": (0, 0, -1), "Pa": (1, -1, -2), "rad": (0, 0, 0), "deg": (0, 0, 0), "1": (0, 0, 0),
}
#: Order of symbols in a printed unit.
ORDER = ("N", "J", "W", "Pa", "kg", "g", "m", "rad", "deg", "s", "Hz")
UNKNOWN = "?"
J = (Fraction(1), Fraction(2), Fraction(-2))

Monomial = dict[str, Fraction]
Dims = tuple[Fraction, Fraction, Fraction]


class UnitParseError(ValueError):
    """A unit string this module cannot read."""


def parse(unit: str) -> Monomial:
    """``"N m s/rad"`` → {N: 1, m: 1, s: 1, rad: −1}; every ``/`` starts a denominator factor, ``^`` an exponent."""
    text = unit.replace("·", " ").replace("⋅", " ").replace("*", " ").replace("²", "^2").replace("³", "^3")
    parts = text.split("/")
    out: Monomial = {}
    for k, part in enumerate(parts):
        sign = 1 if k == 0 else -1
        for tok in part.replace("(", " ").replace(")", " ").split():
            mt = re.fullmatch(r"([A-Za-z]+|1)(?:\^(-?\d+(?:/\d+)?))?", tok)
            if mt is None or mt.group(1) not in BASE:
                raise UnitParseError(f"unit {unit!r}: unknown symbol {tok!r} (known: {', '.join(BASE)})")
            if mt.group(1) == "1":
                continue
            e = Fraction(mt.group(2)) if mt.group(2) else Fraction(1)
            out[mt.group(1)] = out.get(mt.group(1), Fraction(0)) + sign * e
    return {s: e for s, e in out.items() if e != 0}


def dims_of(mono: Monomial) -> Dims:
    """Exponents of (kg, m, s) of a monomial."""
    acc = [Fraction(0)] * 3
    for s, e in mono.items():
        for i in range(3):
            acc[i] += e * BASE[s][i]
    return (acc[0], acc[1], acc[2])


def render(mono: Monomial) -> str:
    """{N: 1, m: 1, rad: −1} → ``"N m/rad"``; {} → ``"1"``."""
    def tok(s: str, e: Fraction) -> str:
        return s if e == 1 else f"{s}^{e}"
    items = sorted(mono.items(), key=lambda kv: ORDER.index(kv[0]))
    num = [tok(s, e) for s, e in items if e > 0]
    den = [tok(s, -e) for s, e in items if e < 0]
    top = " ".join(num) if num else "1"
    if not den:
        return top
    return f"{top}/{den[0]}" if len(den) == 1 else f"{top}/({' '.join(den)})"


def ratio(numerator: str, denominator: str) -> str:
    """The unit of a quotient, like symbols cancelled (``N m`` over ``rad`` is ``N m/rad``); ``?`` if either is."""
    if UNKNOWN in (numerator, denominator):
        return UNKNOWN
    a, b = parse(numerator), parse(denominator)
    out = dict(a)
    for s, e in b.items():
        out[s] = out.get(s, Fraction(0)) - e
    return render({s: e for s, e in out.items() if e != 0})


def product(a: str, b: str) -> str:
    """The unit of a product (``m`` times ``s`` is ``m s``)."""
    if UNKNOWN in (a, b):
        return UNKNOWN
    return ratio(a, render({s: -e for s, e in parse(b).items()}))


def _display(d: Dims, *, angle: bool) -> str:
    """A unit for dimensions ``d``: ``rad``-based for angle-like quantities, N for forces, else kg m s."""
    kg, m, s = d
    if angle and kg == 0 and m == 0:
        return render({"rad": Fraction(1), "s": s})
    plain = {"kg": kg, "m": m, "s": s}
    newton = {"N": kg, "m": m - kg, "s": s + 2 * kg}
    def cost(x: Monomial) -> Fraction:
        return sum((abs(v) for v in x.values()), Fraction(0))
    best = newton if kg != 0 and cost(newton) <= cost(plain) else plain
    return render({k: v for k, v in best.items() if v != 0})


@dataclass(frozen=True)
class _Form:
    """An affine form in the unknown dimensions: const + Σ coeff[name] · dims(name)."""

    const: Dims
    coeff: tuple[tuple[str, Fraction], ...] = ()

    def __add__(self, o: _Form) -> _Form:
        c: dict[str, Fraction] = dict(self.coeff)
        for k, v in o.coeff:
            c[k] = c.get(k, Fraction(0)) + v
        return _Form(tuple(a + b for a, b in zip(self.const, o.const, strict=True)),  # type: ignore[arg-type]
                     tuple(sorted((k, v) for k, v in c.items() if v != 0)))

    def scale(self, f: Fraction) -> _Form:
        return _Form(tuple(f * a for a in self.const),  # type: ignore[arg-type]
                     tuple((k, f * v) for k, v in self.coeff if f * v != 0))

    def __sub__(self, o: _Form) -> _Form:
        return self + o.scale(Fraction(-1))


ZERO = _Form((Fraction(0), Fraction(0), Fraction(0)))


class _Unsupported(ValueError):
    pass


class _Analysis:
    """Dimensions of expressions, collecting the equations that their consistency imposes."""

    def __init__(self, known: Mapping[str, Dims], derived: Mapping[str, tuple[str, int]]) -> None:
        self.known = known
        self.derived = derived  # velocity name → (position name, power of s)
        self.equations: set[_Form] = set()

    def symbol(self, name: str) -> _Form:
        if name in self.known:
            return _Form(self.known[name])
        if name in self.derived:
            base, s = self.derived[name]
            return _Form((Fraction(0), Fraction(0), Fraction(s)), ((base, Fraction(1)),))
        return _Form(ZERO.const, ((name, Fraction(1)),))

    def equal(self, a: _Form, b: _Form) -> None:
        d = a - b
        if d.coeff or any(d.const):
            self.equations.add(d)

    def form(self, e: sp.Basic) -> _Form:
        if isinstance(e, sp.Symbol):
            return self.symbol(e.name)
        if e.is_number:
            return ZERO
        if isinstance(e, sp.Add):
            terms = [self.form(a) for a in e.args if not a.is_number]
            for t in terms[1:]:
                self.equal(t, terms[0])
            if len(terms) < len(e.args):  # a pure number in a sum makes the sum dimensionless
                for t in terms:
                    self.equal(t, ZERO)
            return terms[0] if terms else ZERO
        if isinstance(e, sp.Mul):
            out = ZERO
            for a in e.args:
                out = out + self.form(a)
            return out
        if isinstance(e, sp.Pow):
            if e.exp.is_Rational:
                return self.form(e.base).scale(Fraction(int(e.exp.p), int(e.exp.q)))
            self.equal(self.form(e.base), ZERO)
            self.equal(self.form(e.exp), ZERO)
            return ZERO
        if isinstance(e, sp.Abs):
            return self.form(e.args[0])
        if isinstance(e, sp.Function):
            for a in e.args:
                self.equal(self.form(a), ZERO)
            return ZERO
        raise _Unsupported(type(e).__name__)


def _solve(equations: Sequence[_Form], names: Sequence[str]) -> dict[str, Dims | None]:
    """The dimensions of each unknown that the equations determine (None where they leave it open)."""
    unknowns = sorted({k for eq in equations for k, _ in eq.coeff} | set(names))
    idx = {k: i for i, k in enumerate(unknowns)}
    rows = [[sp.Integer(0)] * len(unknowns) for _ in equations]
    rhs = [[sp.Integer(0)] * 3 for _ in equations]
    for r, eq in enumerate(equations):
        for k, v in eq.coeff:
            rows[r][idx[k]] = sp.Rational(v.numerator, v.denominator)
        for c in range(3):
            rhs[r][c] = -sp.Rational(eq.const[c].numerator, eq.const[c].denominator)
    M, b = sp.Matrix(rows), sp.Matrix(rhs)
    if not rows:
        return dict.fromkeys(names)
    try:
        sol, params = M.gauss_jordan_solve(b)
    except ValueError:  # inconsistent: some declared parameter unit contradicts the mechanics
        return dict.fromkeys(names)
    sol = sol.subs(dict.fromkeys(params, 0))
    null = M.nullspace()
    out: dict[str, Dims | None] = {}
    for k in names:
        i = idx[k]
        if any(v[i] != 0 for v in null):
            out[k] = None
        else:
            out[k] = (Fraction(str(sol[i, 0])), Fraction(str(sol[i, 1])), Fraction(str(sol[i, 2])))
    return out


@dataclass(frozen=True)
class Units:
    """Unit strings of the reduced state, the inputs, the outputs and the coordinates q (``?`` where not determined)."""

    state: dict[str, str]
    inputs: dict[str, str]
    outputs: dict[str, str]
    coordinates: dict[str, str]
    parameters: dict[str, str]

    def of(self, name: str) -> str:
        """The unit of a state, input or output by name (``?`` if unknown)."""
        for m in (self.state, self.inputs, self.outputs, self.coordinates, self.parameters):
            if name in m:
                return m[name]
        return UNKNOWN

    def as_json(self) -> dict[str, dict[str, str]]:
        """For design.json: name → unit maps."""
        return {"coordinates": dict(self.coordinates), "state": dict(self.state), "inputs": dict(self.inputs),
                "outputs": dict(self.outputs), "parameters": dict(sorted(self.parameters.items()))}


def _names(doc: Mapping[str, Any], key: str) -> list[str]:
    return [load_expr(s).name for s in doc.get(key) or []]


def infer(doc: Mapping[str, Any]) -> Units:
    """The units of a model.json document: those its ``quantities`` give, the rest inferred (module docstring)."""
    found = mechanics(doc)
    given = {**(doc.get("quantities") or {}).get("symbols", {}), **(doc.get("quantities") or {}).get("outputs", {})}

    def pick(table: dict[str, str]) -> dict[str, str]:
        return {n: (given[n]["unit"] if n in given and given[n].get("unit") else u) for n, u in table.items()}

    return Units(state=pick(found.state), inputs=pick(found.inputs), outputs=pick(found.outputs),
                 coordinates=pick(found.coordinates), parameters=found.parameters)


class UnitMismatchError(ModelError):
    """A declared unit that the mechanics contradict."""


def complete(doc: dict[str, Any]) -> None:
    """Check model.json's ``quantities`` against the mechanics and fill the units it leaves open.

    A declared unit whose dimensions differ from those the energy, the input work and the constraints fix is
    refused (:class:`UnitMismatchError`, naming both); an entry with no unit gets the inferred one (``inferred``
    true) when the equations fix it, and stays ``None`` otherwise.
    """
    found = mechanics(doc)
    q = doc.get("quantities")
    if not q:
        return
    for group in ("symbols", "outputs"):
        for name, entry in q.get(group, {}).items():
            derived = found.of(name)
            entry["inferred"] = False
            if entry.get("unit") is None:
                if derived != UNKNOWN:
                    entry["unit"], entry["inferred"] = derived, True
                continue
            if derived == UNKNOWN:
                continue
            try:
                same = dims_of(parse(str(entry["unit"]))) == dims_of(parse(derived))
            except UnitParseError:
                continue  # a unit this module cannot read is taken as declared
            if not same:
                what = "declared" if entry.get("declared") else "taken from its coordinate"
                raise UnitMismatchError(
                    f"quantities[{name!r}]: unit {entry['unit']!r} ({what}) contradicts the mechanics, which give "
                    f"{derived!r} (every term of T and V in J, the work of B u in J); fix the unit in the model's "
                    "quantities= declaration, or the parameter units it is derived from")


def mechanics(doc: Mapping[str, Any]) -> Units:
    """The units that the mechanics of a model.json document fix (see the module docstring), nothing declared."""
    known: dict[str, Dims] = {}
    declared = {name: str(p["unit"]) for name, p in doc["parameters"].items()}
    for name, p in doc["parameters"].items():
        try:
            known[name] = dims_of(parse(str(p["unit"])))
        except UnitParseError:
            continue  # left unknown: the equations may still fix it
    q, qd = _names(doc, "q"), _names(doc, "qd")
    x, xd, u = _names(doc, "x_c"), _names(doc, "xd_c"), _names(doc, "u")
    derived = {v: (p, -1) for p, v in zip(q, qd, strict=True)}
    derived |= {v: (v[:-4], -1) for v in xd if v.endswith("_dot") and v[:-4] in x}
    an = _Analysis(known, derived)
    energy = _Form(J)

    def expr(key: str) -> Any:
        return load_expr(doc[key]) if doc.get(key) is not None else None

    try:
        for key in ("T", "V"):
            e = expr(key)
            if e is not None and sp.sympify(e) != 0:
                an.equal(an.form(sp.expand(e)), energy)
        B, A, Q = expr("B"), expr("A"), expr("Q")
        for i, qi in enumerate(q):
            for j, uj in enumerate(u):
                if B is not None and B[i, j] != 0:
                    an.equal(an.form(B[i, j]) + an.symbol(uj) + an.symbol(qi), energy)
            if Q is not None and Q[i, 0] != 0:
                an.equal(an.form(sp.expand(Q[i, 0])) + an.symbol(qi), energy)
        if A is not None:
            velocities = [sp.Symbol(v, real=True) for v in qd]
            for r in range(A.rows):
                an.form(sp.expand(sum((A[r, c] * v for c, v in enumerate(velocities)), sp.Integer(0))))
        qx = expr("q_of_x")
        if qx is not None:
            for i, qi in enumerate(q):
                an.equal(an.symbol(qi), an.form(sp.expand(qx[i, 0])))
        xk = expr("x_kinematics")
        if xk is not None:
            for i, xi in enumerate(x):
                an.equal(an.symbol(xi) + _Form((Fraction(0), Fraction(0), Fraction(-1))), an.form(sp.expand(xk[i, 0])))
    except _Unsupported:
        return Units(dict.fromkeys(x + xd, UNKNOWN), dict.fromkeys(u, UNKNOWN),
                     dict.fromkeys(doc.get("outputs") or {}, UNKNOWN), dict.fromkeys(q + qd, UNKNOWN), declared)
    outs = {k: load_expr(v) for k, v in (doc.get("outputs") or {}).items()}
    out_forms: dict[str, _Form | None] = {}
    for k, e in outs.items():
        try:
            out_forms[k] = an.form(sp.expand(e))
        except _Unsupported:
            out_forms[k] = None
    unknown_names = sorted({n for eq in an.equations for n, _ in eq.coeff} | set(x) | set(u) | set(q)
                           | {v for v in xd if v not in derived})
    sol = _solve(sorted(an.equations, key=repr), unknown_names)

    def value(f: _Form | None) -> Dims | None:
        if f is None:
            return None
        acc = list(f.const)
        for k, c in f.coeff:
            d = sol.get(k)
            if d is None:
                return None
            acc = [a + c * b for a, b in zip(acc, d, strict=True)]
        return (acc[0], acc[1], acc[2])

    def show(d: Dims | None, *, angle: bool) -> str:
        return UNKNOWN if d is None else _display(d, angle=angle)

    state = {n: show(value(an.symbol(n)), angle=True) for n in x + xd}
    inputs = {n: show(value(an.symbol(n)), angle=False) for n in u}
    outputs = {k: (state[e.name] if isinstance(e, sp.Symbol) and e.name in state
                   else show(value(out_forms[k]), angle=True)) for k, e in outs.items()}
    coords = {n: show(value(an.symbol(n)), angle=True) for n in q + qd}
    return Units(state=state, inputs=inputs, outputs=outputs, coordinates=coords, parameters=declared)
