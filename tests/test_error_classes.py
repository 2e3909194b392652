"""One error per meaning (issue 20, item 3): no two exception classes of the package share a name.

Read from the sources (every class whose bases lead to a built-in exception), so a module that only a stage's
command imports is covered too; and every stage's error root is an :class:`UnderactError`.
"""

from __future__ import annotations

import ast
import builtins
from collections import defaultdict
from pathlib import Path

import pytest

from underact.base import errors

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = ("underact", "base", "derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "fmu", "models")
BUILTIN = {n for n, v in vars(builtins).items() if isinstance(v, type) and issubclass(v, BaseException)}


def _classes(root: Path, folders: tuple[str, ...]) -> list[tuple[str, list[str], str]]:
    """(name, base names, file) of every class defined in the folders' sources."""
    out = []
    for folder in folders:
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ClassDef):
                    bases = [b.id if isinstance(b, ast.Name) else b.attr if isinstance(b, ast.Attribute) else ""
                             for b in node.bases]
                    out.append((node.name, bases, str(path.relative_to(root))))
    return out


def exception_classes(root: Path = ROOT, folders: tuple[str, ...] = FOLDERS) -> dict[str, list[str]]:
    """Exception class name → the files defining a class of that name (bases followed to a fixed point)."""
    classes = _classes(root, folders)
    names = set(BUILTIN)
    grew = True
    while grew:
        grew = False
        for name, bases, _ in classes:
            if name not in names and any(b in names for b in bases):
                names.add(name)
                grew = True
    found: dict[str, list[str]] = defaultdict(list)
    for name, _, where in classes:
        if name in names and name not in BUILTIN:
            found[name].append(where)
    return found


def test_no_two_exception_classes_share_a_name() -> None:
    found = exception_classes()
    assert len(found) > 20, "the scan found too few exception classes to mean anything"
    twice = {name: files for name, files in found.items() if len(files) > 1}
    assert not twice, f"defined more than once (make one class, in underact.base.errors if two stages raise it): "\
                      f"{twice}"


def test_the_scan_finds_a_duplicate(tmp_path: Path) -> None:
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "errors.py").write_text("class RootError(ValueError):\n    pass\n\n\n"
                                                  "class LeafError(RootError):\n    pass\n", encoding="utf-8")
    assert exception_classes(tmp_path, ("a", "b"))["LeafError"] == ["a/errors.py", "b/errors.py"]


@pytest.mark.parametrize("name", ["DimensionError", "UnboundSymbolError", "NotAnEquilibriumError"])
def test_the_shared_errors_are_the_base_ones(name: str) -> None:
    from underact.codegen import errors as codegen_errors
    from underact.derive import errors as derive_errors
    from underact.synth import errors as synth_errors

    cls = getattr(errors, name)
    assert issubclass(cls, errors.UnderactError)
    for module in (derive_errors, synth_errors, codegen_errors):
        assert getattr(module, name, cls) is cls, f"{module.__name__}.{name} is another class"


def test_both_stages_messages_are_kept() -> None:
    e = errors.UnboundSymbolError("the kinetic energy T", ["L", "K"], by="model")
    assert str(e) == ("the kinetic energy T uses symbol(s) K, L that the model does not declare; declare each as a "
                      "Parameter (with a value and unit), a coordinate or an input")
    e = errors.UnboundSymbolError("printing C (x…)", ["w"], by="C function")
    assert str(e).startswith("printing C (x…) uses w, which the C function does not bind; pass it as an argument")
    n = errors.NotAnEquilibriumError.numeric([0.0, -9.81], ["x", "x_dot"], 1e-9)
    assert "max |f(x_eq, u_eq)| = 9.81 (in d(x_dot)/dt) exceeds 1e-09; d(x_dot)/dt = -9.81. Fix:" in str(n)
    assert n.residual == (0.0, -9.81)
    s = errors.NotAnEquilibriumError.symbolic([("theta_ddot (M_c·ẍ_c)", "g*m")])
    assert str(s).startswith("the operating point is not an equilibrium: the accelerations there are "
                             "theta_ddot (M_c·ẍ_c): g*m. Change the operating state")
