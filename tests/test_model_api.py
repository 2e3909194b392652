"""The model API's helpers (issue 20, figures: the model files' repeated Controller block): Bryson's rule."""

from __future__ import annotations

import math

import pytest

import underact
from underact.derive import registry
from underact.derive.spec import Controller, bryson


def test_bryson_weights_are_inverse_squared_excursions() -> None:
    c = bryson("lqr", states=(0.5, 2.0, 0.1), inputs=(10.0, 0.5), sample_times=(0.01,), source="why")
    assert isinstance(c, Controller) and c.kind == "lqr" and c.source == "why" and c.sample_times == (0.01,)
    assert c.Q == pytest.approx((4.0, 0.25, 100.0), rel=1e-15)
    assert c.R == pytest.approx((0.01, 4.0), rel=1e-15)
    assert c.reference is None and dict(c.options) == {} and dict(c.excluded) == {}


def test_bryson_is_public() -> None:
    assert underact.bryson is bryson and "bryson" in underact.__all__


@pytest.mark.parametrize(("name", "limit"), [("acrobot", "TAU_MAX"), ("cart_pole", "F_MAX"),
                                           ("pivoted_ball_beam", "TAU_MAX")])
def test_the_models_using_it_keep_their_weights(name: str, limit: str) -> None:
    """The same floats as each model file wrote by hand before (the committed design.json depends on them)."""
    mod = registry.module(name)
    allowed = mod.ALLOWED
    values = list(allowed.values()) if isinstance(allowed, dict) else list(allowed)
    c = registry.load(name).controller
    assert c is not None
    assert c.Q == tuple((1.0 / a) ** 2 for a in values)
    assert c.R == (1.0 / getattr(mod, limit) ** 2,)
    assert all(math.isfinite(q) and q > 0 for q in c.Q)  # type: ignore[arg-type]


def test_the_public_api_lists_each_name_once_and_resolves_it() -> None:
    """``underact``'s three lists (the lazy table, ``__all__``, the names for type checkers) name the same objects."""
    import ast
    import importlib
    from pathlib import Path

    exports = underact._EXPORTS
    assert sorted(underact.__all__) == sorted(exports) and len(set(underact.__all__)) == len(underact.__all__)
    tree = ast.parse(Path(underact.__file__).read_text(encoding="utf-8"))
    typed = {(node.module, a.asname or a.name) for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
             for a in node.names if node.module and node.module.startswith("underact.")}
    typed_names = {n for _, n in typed}
    assert typed_names == set(exports), typed_names ^ set(exports)
    for name, where in exports.items():
        module = importlib.import_module(where)
        expected = module if where.rpartition(".")[2] == name else getattr(module, name)
        assert getattr(underact, name) is expected, name
        assert (where, name) in typed or (where.rpartition(".")[0], name) in typed, (where, name)
    with pytest.raises(AttributeError, match="no attribute 'Nonesuch'"):
        underact.Nonesuch  # noqa: B018
