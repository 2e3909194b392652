"""Parameter-only subexpressions hoisted into the parameter cache (codegen.program.hoist, codegen.plant)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from underact.codegen import plant
from underact.codegen.artefacts import load_model
from underact.codegen.errors import ArtefactError
from underact.codegen.plant import CNames
from underact.codegen.program import Builder, Invariants, Program, count_ops, hoist
from underact.codegen.spec import spec_of

ROOT = Path(__file__).resolve().parent.parent


m, J, g, x, y = sp.symbols("m J g x y", real=True)


def _values(prog: Program, inv: Invariants, env: dict[sp.Symbol, float]) -> list[float]:
    vals: dict[sp.Basic, float] = dict(env)
    for k, e in inv.constants:
        vals[k] = float(e.xreplace(vals))
    for s, e in prog.temps:
        vals[s] = float(e.xreplace(vals))
    return [float(e.xreplace(vals)) for _, e in prog.outputs]


def test_hoist_moves_parameter_only_work_out_and_keeps_the_values() -> None:
    b = Builder()
    t = b.let(1 / (m + J), "piv")
    prog = b.program([("o[0]", t * x + 2 * m * g * y), ("o[1]", sp.sin(g) * x - m * g + y * x)])
    inv = Invariants({m, J, g}, stem="k")
    out = hoist(prog, inv)
    assert out.temps == ()  # the pivot is a constant now
    assert {e for _, e in inv.constants} == {1 / (m + J), 2 * g * m, sp.sin(g), -g * m}
    for _, e in out.outputs:  # no division, no sin, no parameter product left per call
        assert not e.has(sp.sin) and not any(a.is_Pow and a.exp.is_negative for a in sp.preorder_traversal(e))
    env = {m: 0.7, J: 0.3, g: 9.81, x: 0.25, y: -1.5}
    want = [float(e.xreplace({t: 1 / (m + J)}).xreplace(env)) for _, e in prog.outputs]
    assert np.allclose(_values(out, inv, env), want, rtol=1e-15)


def test_hoist_shares_constants_between_programs() -> None:
    inv = Invariants({m, J}, stem="k")
    b1, b2 = Builder(), Builder()
    p1 = hoist(b1.program([("a", x / (m + J))]), inv)
    p2 = hoist(b2.program([("b", y / (m + J) + m * J * y)]), inv)
    assert len(inv.constants) == 2  # 1/(m + J) once, m J once
    assert p1.outputs[0][1].free_symbols & p2.outputs[0][1].free_symbols


def test_emitted_reduced_rhs_has_no_parameter_only_division() -> None:
    model = load_model(ROOT / "generated" / "ball_beam" / "model.json")
    c = CNames("ball_beam")
    fns, inv = plant.plant_program(model, spec_of(model), c)
    text = (ROOT / "generated" / "ball_beam" / "c" / "ball_beam_plant.c").read_text(encoding="utf-8")
    body = text[text.index("void ball_beam_reduced_rhs("):]
    body = body[:body.index("\n}\n")]
    assert count_ops(body, literal_macro="BALL_BEAM_R").div == 1  # the α_F-dependent pivot of M_c only
    assert fns[0].name == "ball_beam_params_cache_values" and len(inv.constants) > 0
    assert f"cache[{max(len(inv.constants), 1)}]" in (ROOT / "generated" / "ball_beam" / "c" /
                                                      "ball_beam_plant.h").read_text(encoding="utf-8")


def test_a_parameter_named_like_the_cache_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    model = load_model(ROOT / "generated" / "ball_beam" / "model.json")
    spec = spec_of(model)
    bad = tuple(sp.Symbol("cache_0", positive=True) if s.name == "g" else s for s in model.parameter_symbols)
    monkeypatch.setattr(type(model), "parameter_symbols", property(lambda self: bad))
    with pytest.raises(ArtefactError, match="cache_0"):
        plant.plant_program(model, spec, CNames("ball_beam"))
