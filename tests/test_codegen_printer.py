"""The printer, the program builder (CSE, unrolled LDLᵀ) and the CasADi backend, on small closed-form cases."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from underact.codegen import casadi_backend
from underact.codegen.errors import UnboundSymbolError, UnsupportedOperationError
from underact.codegen.functions import CFunction, Names
from underact.codegen.printer import RealCPrinter, real_literal
from underact.codegen.program import Builder, count_ops, cse_program

x, y, z = sp.symbols("x y z", real=True)
NAMES = {x: "x[0]", y: "x[1]", z: "p->z"}


def pr(e: sp.Expr) -> str:
    return RealCPrinter(names=NAMES, macro_prefix="M_").doprint(e)


def test_floats_round_trip_with_17_digits() -> None:
    for v in (0.1, 1 / 3, 9.81, 1e-300, 123456789.123456789, 2.0**-40):
        text = real_literal(v)
        assert float(text) == v, text
    assert pr(sp.Float(0.1)) == "M_R(0.10000000000000001)"
    assert pr(sp.Integer(2) * x) == "M_R(2.0)*x[0]"


def test_rationals_multiply_and_constants_fold() -> None:
    assert pr(x / 2) == "M_R(0.5)*x[0]"
    assert pr(-x / 4) == "-M_R(0.25)*x[0]"
    assert pr(sp.pi / 2) == "M_R(1.5707963267948966)"
    assert pr(sp.Rational(1, 12)) == f"M_R({real_literal(1 / 12)})"


def test_powers_become_products_and_divisions() -> None:
    assert pr(x**2) == "x[0]*x[0]"
    assert pr(x**3) == "x[0]*x[0]*x[0]"
    assert pr(1 / x) == "M_R(1.0)/x[0]"
    assert pr(x**-2) == "M_R(1.0)/(x[0]*x[0])"
    assert pr((x + y) ** 2) == "(x[0] + x[1])*(x[0] + x[1])"
    assert pr(sp.sqrt(x)) == "M_SQRT(x[0])"
    assert pr(x**7) == "M_POW(x[0], M_R(7.0))"


def test_math_goes_through_macros() -> None:
    assert pr(sp.sin(x) + sp.cos(z)) == "M_SIN(x[0]) + M_COS(p->z)"
    assert pr(sp.Abs(x)) == "M_FABS(x[0])"


def test_long_sums_print_as_balanced_trees() -> None:
    a = sp.symbols("a0:9", real=True)
    names = {s: f"v[{i}]" for i, s in enumerate(a)}
    printer = RealCPrinter(names=names, macro_prefix="M_")
    assert printer.doprint(a[0] + a[1] - a[2]) == "v[0] + v[1] - v[2]"  # three terms: as SymPy prints them
    e = a[0] + a[1] + a[2] - a[3] - a[4] + 2 * a[5] - a[6] + a[7] + a[8]
    text = printer.doprint(e).replace("M_R(2.0)", "2.0")
    # positive terms minus negative terms, each half a balanced tree: one subtraction, no negations
    assert text == "((v[0] + v[1] + v[2]) + (2.0*v[5] + v[7] + v[8])) - (v[3] + v[4] + v[6])"
    assert printer.doprint(-a[0] - a[1] - a[2] - a[3]) == "-((v[0] + v[1]) + (v[2] + v[3]))"
    vals = np.random.default_rng(3).normal(size=9)
    got = eval(text, {"v": vals})  # the printed text is also a Python expression
    assert got == pytest.approx(float(e.subs(dict(zip(a, vals, strict=True)))), rel=1e-15)


def test_unbound_symbols_and_unknown_functions_are_refused_by_name() -> None:
    w = sp.Symbol("w_unbound")
    with pytest.raises(UnboundSymbolError, match="w_unbound"):
        pr(x + w)
    with pytest.raises(UnsupportedOperationError, match="gamma"):
        pr(sp.gamma(x))


def test_cse_names_temporaries_deterministically() -> None:
    e = [sp.sin(x) * sp.cos(y) + sp.sin(x) ** 2, sp.cos(y) * (sp.sin(x) + 1)]
    p1 = cse_program([("a[0]", e[0]), ("a[1]", e[1])])
    p2 = cse_program([("a[0]", e[0]), ("a[1]", e[1])])
    assert p1 == p2
    assert [s.name for s in p1.temp_symbols] == [f"t{i}" for i in range(len(p1.temps))]


def _evaluate(prog: object, env: dict[sp.Symbol, float]) -> dict[str, float]:
    vals = dict(env)
    for s, e in prog.temps:  # type: ignore[attr-defined]
        vals[s] = float(e.subs(vals))
    return {k: float(e.subs(vals)) for k, e in prog.outputs}  # type: ignore[attr-defined]


def test_ldlt_solve_on_a_closed_form_2x2() -> None:
    # [[4, 2], [2, 3]] x = [2, 1]  ⇒  x = [1/2, 0]
    b = Builder()
    X = b.solve_ldlt(sp.Matrix([[4, 2], [2, 3]]), sp.Matrix([2, 1]), "s")
    out = _evaluate(b.program([("x[0]", X[0]), ("x[1]", X[1])]), {})
    assert out == {"x[0]": 0.5, "x[1]": 0.0}


def test_ldlt_solve_matches_numpy_on_random_spd_systems() -> None:
    rng = np.random.default_rng(7)
    n = 4
    Ms = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"m{min(i, j)}{max(i, j)}"))
    bs = sp.Matrix(n, 2, lambda i, j: sp.Symbol(f"b{i}{j}"))
    bld = Builder()
    X = bld.solve_ldlt(Ms, bs, "s")
    prog = bld.program([(f"x{i}{j}", X[i, j]) for i in range(n) for j in range(2)])
    assert not any(e.has(sp.Pow) and any(a.exp == -1 and not a.base.is_Symbol for a in e.atoms(sp.Pow))
                   for _, e in prog.temps)
    for _ in range(5):
        A = rng.normal(size=(n, n))
        M = A @ A.T + n * np.eye(n)
        B = rng.normal(size=(n, 2))
        env = {sp.Symbol(f"m{i}{j}"): M[i, j] for i in range(n) for j in range(i, n)}
        env |= {sp.Symbol(f"b{i}{j}"): B[i, j] for i in range(n) for j in range(2)}
        out = _evaluate(prog, env)
        got = np.array([[out[f"x{i}{j}"] for j in range(2)] for i in range(n)])
        np.testing.assert_allclose(got, np.linalg.solve(M, B), rtol=1e-12)


def test_structural_zeros_drop_out_and_dead_temporaries_are_removed() -> None:
    b = Builder()
    X = b.solve_ldlt(sp.Matrix([[x, 0], [0, y]]), sp.Matrix([1, 1]), "s")
    prog = b.program([("o[0]", X[0])])
    assert [str(e) for _, e in prog.temps] == ["1/x"]
    assert prog.outputs[0][1] == prog.temps[0][0]


def test_op_count_reads_c_text() -> None:
    ops = count_ops("  const double t0 = -a*b + c/d - M_SIN(e);\n  if (x) y[0] = t0*t0; /* a*b */",
                    literal_macro="M_R")
    assert (ops.add, ops.mul, ops.div, ops.call) == (2, 2, 1, 1)


def test_casadi_backend_computes_the_same_program() -> None:
    import casadi as ca

    e = [sp.sin(x) * y + x**2 / z, sp.cos(y) * (sp.sin(x) + 1) / (1 + x**2)]
    names = Names().array("x", [x, y]).fields("p", [z])
    prog = cse_program([("o[0]", e[0]), ("o[1]", e[1])], reserved=names.symbols)
    fn = CFunction(name="f", args=("const par_t *p", "const double x[2]", "double o[2]"), doc="", program=prog,
                   names=names.table())
    f = casadi_backend.casadi_function(fn, {"par_t": ["z"]}, {"par_t": 1})
    got = np.array(f(ca.DM([1.5]), ca.DM([0.3, -0.7]))).ravel()
    want = [float(v.subs({x: 0.3, y: -0.7, z: 1.5})) for v in e]
    np.testing.assert_allclose(got, want, rtol=1e-15)


def test_cse_on_and_off_agree_on_the_reduced_dynamics() -> None:
    from pathlib import Path

    from underact.codegen.artefacts import load_model

    m = load_model(Path(__file__).resolve().parent.parent / "generated" / "ball_beam" / "model.json")
    e = list(m.matrix("xc_ddot"))
    prog = cse_program([(f"o{i}", v) for i, v in enumerate(e)])
    rng = np.random.default_rng(3)
    syms = sorted(set().union(*(v.free_symbols for v in e)), key=lambda s: s.name)
    for _ in range(3):
        env = {s: float(v) for s, v in zip(syms, rng.uniform(0.2, 1.0, len(syms)), strict=True)}
        out = _evaluate(prog, env)
        for i, v in enumerate(e):
            ref = float(v.subs(env))
            assert out[f"o{i}"] == pytest.approx(ref, rel=1e-12, abs=1e-14)
