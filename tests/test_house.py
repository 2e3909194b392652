"""The house drawn from the imports: rooms (the top-level folders of the package), floors, arrows, circles.

Every import of the installed package (``underact.<folder>...``, relative imports inside a model package, imports
inside functions too, and a module named in a string to be imported when used, as the command table does) is
read from the sources with :mod:`ast` and resolved through pyproject.toml's package-dir, as Python resolves it.
A room is a top-level folder; the public model API (``underact/__init__.py``, what model files import) is a room
of its own, apart from the command line (the rest of ``underact/``). The figures of issue 20: no arrow runs back
up (the rooms form no loop), the base is the ground (it imports no other room) and the command line stands on the
top floor, at most one circle of files importing each other and it only for types, every module and every
template under 400 lines. ``python -m pytest tests/test_house.py -s`` prints the sheet.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parent.parent
CONF = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
#: package name -> folder (underact -> underact, underact.derive -> derive, ...)
PACKAGE_DIR: dict[str, str] = CONF["package-dir"]
API, CLI = "underact (public API)", "underact (command line)"
LIMIT = 400


def _module_file(module: str) -> Path | None:
    """The source file of a dotted module of the package, or None when it is not one of ours."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        head = ".".join(parts[:n])
        if head in PACKAGE_DIR:
            base = ROOT / PACKAGE_DIR[head] / Path(*parts[n:]) if parts[n:] else ROOT / PACKAGE_DIR[head]
            for candidate in (base.with_suffix(".py"), base / "__init__.py"):
                if candidate.is_file():
                    return candidate
            return None
    return None


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT)
    folder = {v: k for k, v in PACKAGE_DIR.items()}[rel.parts[0]]
    rest = [p for p in rel.with_suffix("").parts[1:] if p != "__init__"]
    return ".".join([folder, *rest])


def room(path: Path) -> str:
    """The room of a source file: its top-level folder, the public API and the command line apart."""
    rel = path.relative_to(ROOT)
    if rel.parts[0] == "underact":
        return API if rel.parts[1:] == ("__init__.py",) else CLI
    return rel.parts[0]


def sources() -> list[Path]:
    """Every Python source of the package."""
    return sorted(p for folder in set(PACKAGE_DIR.values()) for p in (ROOT / folder).rglob("*.py")
                  if "__pycache__" not in p.parts)


def _type_only_lines(tree: ast.Module) -> set[int]:
    """Line numbers of the imports under ``if TYPE_CHECKING:``."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    lines.add(sub.lineno)
    return lines


def imports(path: Path) -> Iterator[tuple[Path, bool]]:
    """(imported source file of ours, type-only?) for every import of ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    typed = _type_only_lines(tree)
    me = _module_of(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _module_file(alias.name)
                if target is not None:
                    yield target, node.lineno in typed
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:  # a name may be a submodule (from underact.codegen import kinds)
                target = _module_file(f"{module}.{alias.name}") or _module_file(module)
                if target is not None:
                    yield target, node.lineno in typed
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith("underact."):
            # a module named to be imported when used (importlib: the command table, a lazy backend): an arrow too;
            # a package named in a string is a folder looked up (find_spec of underact.models), not code run
            target = _module_file(node.value.split(":")[0])
            if target is not None and target.name != "__init__.py":
                yield target, False


def graph() -> dict[Path, dict[Path, bool]]:
    """file -> {imported file: type-only (True only if every import of it is)}."""
    g: dict[Path, dict[Path, bool]] = {}
    for path in sources():
        edges: dict[Path, bool] = {}
        for target, typed in imports(path):
            if target != path:
                edges[target] = edges.get(target, True) and typed
        g[path] = edges
    return g


def _sccs(nodes: list[str], edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in nodes:
        if v not in index:
            visit(v)
    return out


def house() -> dict[str, object]:
    """The sheet: rooms with their floors, arrows between rooms, arrows back up, file circles."""
    g = graph()
    rooms = sorted({room(p) for p in g})
    arrows: dict[str, set[str]] = {r: set() for r in rooms}
    for a, targets in g.items():
        for b in targets:
            if room(a) != room(b):
                arrows[room(a)].add(room(b))
    loops = _sccs(rooms, arrows)
    floors: dict[str, int] = {}

    def floor(r: str, seen: tuple[str, ...] = ()) -> int:
        if r not in floors:
            floors[r] = 1 + max((floor(b, (*seen, r)) for b in arrows[r] if b not in seen), default=0)
        return floors[r]

    for r in rooms:
        floor(r)
    back_up = sorted(f"{a} -> {b}" for a in rooms for b in arrows[a] if floors[b] >= floors[a])
    names = {str(p.relative_to(ROOT)): p for p in g}
    file_edges = {str(a.relative_to(ROOT)): {str(b.relative_to(ROOT)) for b in t} for a, t in g.items()}
    circles = _sccs(sorted(names), file_edges)
    type_only = [c for c in circles if any(g[names[a]].get(names[b], False) for a in c for b in c)]
    return {"rooms": floors, "arrows": sum(len(v) for v in arrows.values()), "room_loops": loops,
            "back_up": back_up, "circles": circles, "type_only_circles": type_only}


def test_the_house_has_no_arrow_back_up_and_at_most_one_circle() -> None:
    h = house()
    floors: dict[str, int] = h["rooms"]  # type: ignore[assignment]
    print("\nfloor  room")
    for r, f in sorted(floors.items(), key=lambda kv: (-kv[1], kv[0])):
        print(f"{f:5d}  {r}")
    print(f"arrows {h['arrows']}, back up {len(h['back_up'])}, circles {len(h['circles'])}")  # type: ignore[arg-type]
    assert not h["room_loops"] and not h["back_up"], f"rooms import each other in a loop: {h['room_loops']}"
    circles: list[list[str]] = h["circles"]  # type: ignore[assignment]
    assert len(circles) <= 1, f"files import each other in a loop: {circles}"
    assert all(c in h["type_only_circles"] for c in circles), f"a circle that is not only for types: {circles}"
    assert floors["base"] == 1, "the base imports another room"
    assert floors[CLI] == max(floors.values()), f"the command line is not on the top floor: {floors}"


def test_nothing_below_imports_the_command_line() -> None:
    cli_files = {p for p in sources() if room(p) == CLI}
    hits = [f"{p.relative_to(ROOT)} -> {t.relative_to(ROOT)}" for p in sources() if room(p) != CLI
            for t, _ in imports(p) if t in cli_files]
    assert not hits, hits


def test_every_module_and_template_is_under_400_lines() -> None:
    long = [f"{p.relative_to(ROOT)}: {n}" for p in sources() + sorted(ROOT.glob("*/templates/*.in"))
            + sorted(ROOT.glob("kinds/*/templates/*.in"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) >= LIMIT]
    assert not long, "modules or templates of 400 lines or more:\n" + "\n".join(long)


def test_the_checker_sees_a_loop_and_a_circle() -> None:
    """The check can fail: two rooms importing each other, and two files, are found."""
    assert _sccs(["a", "b", "c"], {"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
    assert _sccs(["a", "b"], {"a": {"b"}}) == []
    assert _module_file("underact.derive.spec") == ROOT / "derive" / "spec.py"
    assert _module_file("underact.codegen.kinds") == ROOT / "codegen" / "kinds" / "__init__.py"
    assert _module_file("numpy") is None
