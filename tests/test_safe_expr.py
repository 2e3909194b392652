"""model.json's srepr text is parsed as data (derive.safe_expr): exact round trips, and nothing else is ever built."""

from __future__ import annotations

import ast
import json
import random
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import sympy as sp

from underact.derive import safe_expr
from underact.derive.safe_expr import CONSTANTS, MAX_DEPTH, MAX_TEXT, WHITELIST, ArtefactParseError, parse
from underact.derive.serialise import ex, load_expr

ROOT = Path(__file__).resolve().parent.parent
MODELS = sorted(ROOT.glob("generated/*/model.json"))
_SREPR = re.compile(rf"(?:{'|'.join(sorted(WHITELIST))})\(|(?:{'|'.join(CONSTANTS)})\Z")

#: The namespace ``load_expr`` used to eval in: the oracle for the repository's own artefacts, and nothing else.
_EVAL_NS: dict[str, Any] = {}
exec("from sympy import *", _EVAL_NS)


def _eval(text: str) -> Any:
    return eval(text, dict(_EVAL_NS))  # the replaced behaviour, applied only to text this repository wrote


def _strings(o: Any) -> Iterator[str]:
    if isinstance(o, dict):
        for v in o.values():
            yield from _strings(v)
    elif isinstance(o, list):
        for v in o:
            yield from _strings(v)
    elif isinstance(o, str) and _SREPR.match(o):
        yield o


def _same(got: Any, want: Any) -> bool:
    return type(got) is type(want) and got == want and sp.srepr(got) == sp.srepr(want)


# (a) round trips -------------------------------------------------------------------------------------------------

def test_models_exist() -> None:
    assert len(MODELS) >= 6


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.parent.name)
def test_every_committed_expression_round_trips_exactly_as_eval_did(path: Path) -> None:
    texts = list(_strings(json.loads(path.read_text())))
    assert len(texts) > 50
    for text in texts:
        got = load_expr(text)
        assert _same(got, _eval(text)), text[:200]
        # the text itself comes back, except where the engine held an unevaluated form that any reading re-evaluates
        assert sp.srepr(got) == text or sp.srepr(_eval(text)) != text


_SYMS = [sp.Symbol("x", real=True), sp.Symbol("y", positive=True), sp.Symbol("theta_1"), sp.Symbol("k", integer=True),
         sp.Symbol("m_b", nonnegative=True, finite=True), sp.Symbol("c", commutative=True, negative=True)]
_UNARY = [sp.sin, sp.cos, sp.tan, sp.asin, sp.acos, sp.atan, sp.exp, sp.log, sp.sqrt, sp.Abs, sp.sign, sp.sinh,
          sp.cosh, sp.tanh]


def _leaf(rng: random.Random) -> Any:
    return rng.choice([
        lambda: rng.choice(_SYMS), lambda: sp.Integer(rng.randint(-60, 60)),
        lambda: sp.Rational(rng.randint(-9, 9), rng.randint(1, 9)), lambda: sp.Float(rng.uniform(-1e3, 1e3)),
        lambda: sp.Float(repr(rng.uniform(-1, 1) * 10.0 ** rng.randint(-30, 30)), rng.choice([15, 30])),
        lambda: sp.pi, lambda: sp.E, lambda: sp.Integer(rng.randint(-10**30, 10**30)),
    ])()


def _tree(rng: random.Random, depth: int) -> Any:
    """A random expression; every function argument holds a symbol, so SymPy never searches numeric identities."""
    if depth == 0 or rng.random() < 0.25:
        return _leaf(rng)
    sub = lambda: _tree(rng, depth - 1) + rng.choice(_SYMS)  # noqa: E731
    kind = rng.randrange(5)
    if kind == 0:
        return sp.Add(*(_tree(rng, depth - 1) for _ in range(rng.randint(2, 4))))
    if kind == 1:
        return sp.Mul(*(_tree(rng, depth - 1) for _ in range(rng.randint(2, 4))))
    if kind == 2:
        return sp.Pow(sub(), rng.choice([sp.Integer(rng.randint(-4, 4)), sp.Rational(1, 2), sp.Rational(-3, 2)]))
    if kind == 3:
        return sp.atan2(sub(), sub())
    return rng.choice(_UNARY)(sub())


def _names(text: str) -> set[str]:
    tree = ast.parse(text, mode="eval")
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def test_random_expressions_round_trip() -> None:
    rng = random.Random(20240521)
    kept = exact = 0
    for i in range(2000):
        e = _tree(rng, rng.randint(1, 4))
        if i % 10 == 0:
            e = sp.Matrix([[e, _tree(rng, 2)], [_tree(rng, 2), e]])
        elif i % 10 == 1:
            e = sp.Tuple(e, _tree(rng, 2))
        text = ex(e) if i % 20 else sp.srepr(e)  # sp.srepr keeps a MutableDenseMatrix mutable
        if _names(text) - WHITELIST - set(CONSTANTS):  # e.g. I, zoo, nan, re, im from evaluation: refused
            with pytest.raises(ArtefactParseError):
                parse(text)
            continue
        got = parse(text)
        assert _same(got, _eval(text)), text
        kept += 1
        exact += sp.srepr(got) == text
    assert kept > 1700 and exact > 0.98 * kept, (kept, exact)


def test_empty_matrices_and_constants() -> None:
    for e in [sp.ImmutableMatrix(0, 0, []), sp.ImmutableMatrix(3, 0, []), sp.Matrix(0, 2, []), sp.pi, sp.E,
              sp.Tuple(), sp.Float("1e400"), sp.Float("-2.5e-300", 40)]:
        assert _same(parse(sp.srepr(e)), e)


def test_assumption_names_are_sympys() -> None:
    from sympy.core import assumptions

    assert set(getattr(assumptions, "_assume_defined", safe_expr.ASSUMPTIONS)) >= safe_expr.ASSUMPTIONS


# (b) attacks are refused before anything runs ----------------------------------------------------------------------

def _refused(text: Any, *match: str) -> str:
    with pytest.raises(ArtefactParseError) as e:
        load_expr(text)
    msg = str(e.value)
    assert "underact derive" in msg and "\n" not in msg, msg
    for m in match:
        assert m in msg, msg
    return msg


def test_attack_strings_are_refused_without_running(tmp_path: Path) -> None:
    marker = tmp_path / "X"
    touch = f"__import__('os').system('touch {marker}')"
    attacks = {
        touch: "call of attribute access '.system'",
        f"({touch}, Symbol('p_Ox', real=True))[1]": "subscript",
        f"Symbol('x', real={touch})": "where True or False is expected",
        f"Add(Symbol('x'), {touch})": "call of attribute access '.system'",
        f"ImmutableDenseMatrix([[{touch}]])": "call of attribute access '.system'",
        "__import__('os')": "call of '__import__'",
        "Symbol('x').__class__": "attribute access '.__class__'",
        "Symbol('x').__class__.__base__.__subclasses__()": "call of attribute access '.__subclasses__'",
        "Symbol('__builtins__')": "Symbol name '__builtins__'",
        "Symbol('a__b')": "Symbol name",
        "Symbol('os.system')": "Symbol name",
        "(lambda: 1)()": "call of lambda",
        "getattr(Symbol, 'x')": "call of 'getattr'",
        "Function('f')(Symbol('x'))": "call of call of 'Function'",
        "sympify('x')": "call of 'sympify'",
        "S.Half": "attribute access '.Half'",
        "Dummy('x', dummy_index=1)": "call of 'Dummy'",
        "Add(Integer(1), Integer(2), evaluate=False)": "keyword argument evaluate= to Add",
        "Symbol('x', evaluate=False)": "keyword argument evaluate= to Symbol",
        "Symbol('x', **{'real': True})": "keyword argument ** to Symbol",
        "Add(*[Integer(1)])": "starred argument to Add",
        "Symbol('x', real=1)": "where True or False is expected",
        "Integer(True)": "where an integer literal is expected",
        "Integer('1')": "where an integer literal is expected",
        "Rational(2, 4, 1)": "Rational with 3 arguments",
        "Integer(1) + Integer(2)": "BinOp",
        "[Symbol('x')]": "list where a SymPy node is expected",
        "'Symbol'": "literal",
        "x": "name 'x'",
        "I": "name 'I'",
        "Float('1.0', precision=1000000)": "Float precision",
        "Float('1.0', precision=10**9)": "where an integer literal is expected",
        "Pow(Integer(9), Integer(999999999))": "exact numeric power",
    }
    for text, what in attacks.items():
        _refused(text, what, "line 1, col")
    assert not marker.exists()


@pytest.mark.parametrize("text", ["oo", "-oo", "nan", "zoo", "Mul(Integer(-1), oo)", "Float('nan')",
                                  "Float('inf', precision=53)", "Float('-inf')", "Rational(1, 0)",
                                  "log(Integer(0))", "Pow(Integer(0), Integer(-1))", "atan2(Integer(0), Integer(0))"])
def test_non_finite_numbers_are_refused(text: str) -> None:
    msg = _refused(text)
    assert "non-finite" in msg or "finite decimal" in msg


def test_size_and_depth_limits() -> None:
    big = "Add(" + "Symbol('x'), " * (10_000_000 // 13) + ")"
    assert len(big) > MAX_TEXT
    _refused(big, "exceeds the limit")
    for depth in (MAX_DEPTH + 1, 150, 199, 200, 1000, 100_000):
        deep = "Add(" * depth + "Integer(1)" + ")" * depth
        _refused(deep, "deep", str(MAX_DEPTH))
    ok = "Add(" * (MAX_DEPTH - 1) + "Symbol('x')" + ")" * (MAX_DEPTH - 1)
    assert parse(ok) == sp.Symbol("x")


# (c) truncated or garbled text ---------------------------------------------------------------------------------

def test_truncated_text_is_an_artefact_error_not_a_syntax_error() -> None:
    text = next(t for t in _strings(json.loads((ROOT / "generated/cart_pole/model.json").read_text()))
                if t.startswith("ImmutableDenseMatrix") and len(t) > 1000)
    for cut in range(0, len(text), 7):
        _refused(text[:cut])
    for bad in ["", " ", "Symbol('x'", "Symbol('x'))", "Symbol('x',,)", "Symbol('x\x00')", "\x00", "Integer(1)\n)",
                "Integer(" + "9" * 5000 + ")", "Symbol(\"x\"", "Add(Integer(1) Integer(2))", "Symbol('x') Symbol('y')"]:
        _refused(bad)
    for bad_type in [None, 1, b"Symbol('x')", ["Symbol('x')"]]:
        _refused(bad_type, "expected srepr text")


def test_garbled_text_parses_or_is_refused_never_anything_else() -> None:
    text = next(t for t in _strings(json.loads((ROOT / "generated/acrobot/model.json").read_text()))
                if t.startswith("ImmutableDenseMatrix") and 500 < len(t) < 5000)
    rng = random.Random(7)
    refused = 0
    for _ in range(1500):
        chars = list(text)
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(len(chars))
            op = rng.randrange(3)
            if op == 0:
                del chars[i]
            elif op == 1:
                chars[i] = rng.choice("()[],'=._ax1-+*\\\"")
            else:
                chars.insert(i, rng.choice("()[],'=._ax1-+*\\\""))
        try:
            out = parse("".join(chars))
        except ArtefactParseError:
            refused += 1
        else:
            assert isinstance(out, (sp.Basic, sp.MatrixBase))
    assert refused > 750
