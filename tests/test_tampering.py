"""The tampering sweep of issue 19: no changed model.json or design.json ends in an internal error (exit 1).

The README's model is derived and designed once; then every value of its model.json and design.json (each object
entry and array entry, down to the leaves) is replaced, one at a time, by each value of :data:`WRONG` (a value of
another type, null, a negative, an infinity-sized number, a deep or empty container), and the JSON text by each
of :data:`TEXTS` (duplicate keys, NaN, Infinity, 1e400, deep nesting). Each tampered pair goes through what the
stages read (synth's loader, codegen's loaders and its C generation, ``spec_of``), in this process; an exception
is classified as :mod:`underact.base.cli` classifies it. The figure: 0 internal errors; the count of each outcome is
printed (``pytest -s``). The mutation corpus is generated here, not committed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.test_adding_a_model import readme_model

ROOT = Path(__file__).resolve().parent.parent
NAME, SOURCE = readme_model()

#: Replacement values: wrong types, null, out-of-range numbers, empty and nested containers.
WRONG: tuple[Any, ...] = (None, True, "x", -1, 1.5, 1e308, [], {}, [[[]]], {"k": None})
#: Text edits of a whole file (applied to the JSON text): what json.dumps cannot write.
TEXTS = (("duplicate key", lambda t: t.replace('{', '{"format_version": 1, ', 1)),
         ("NaN", lambda t: t.replace("0.001", "NaN", 1) if "0.001" in t else t.replace(": 1,", ": NaN,", 1)),
         ("Infinity", lambda t: t.replace(": 1,", ": -Infinity,", 1)),
         ("1e400", lambda t: t.replace(": 1,", ": 1e400,", 1)),
         ("deep", lambda t: t.rstrip()[:-1] + ', "z": ' + "[" * 5000 + "]" * 5000 + "}"),
         ("empty", lambda t: ""), ("a list", lambda t: "[]"), ("truncated", lambda t: t[: len(t) // 2]))


def _paths(v: Any, keys: tuple[str | int, ...] = ()) -> Iterator[tuple[str | int, ...]]:
    if keys:
        yield keys
    items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()
    for k, x in items:
        yield from _paths(x, (*keys, k))


def _set(doc: Any, keys: tuple[str | int, ...], value: Any) -> Any:
    doc = json.loads(json.dumps(doc))
    target = doc
    for k in keys[:-1]:
        target = target[k]
    target[keys[-1]] = value
    return doc


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("tamper")
    (models := tmp / "models").mkdir()
    (models / f"{NAME}.py").write_text(SOURCE.replace(
        'outputs={"theta": th},', 'outputs={"theta": th}, scenarios=(Scenario(name="kick", initial={th: 0.1}, '
        'duration=1.0, parameter_overrides={m.symbol: 0.6}, measurement_noise={th: 0.01}),),').replace(
        "import sympy as sp\n", "import sympy as sp\n\nfrom underact import Scenario\n"), encoding="utf-8")
    gen = tmp / "generated"
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}
    for args in (["-m", "underact.derive", "--out", str(gen), NAME], ["-m", "underact.synth", "--out", str(gen), NAME]):
        r = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, check=False,
                           timeout=300)
        assert r.returncode == 0, r.stderr
    return gen / NAME


def _stages(folder: Path) -> None:
    """What synth and codegen read of ``folder`` (model.json, design.json), C generation included."""
    from underact.codegen import emit
    from underact.codegen.spec import spec_of
    from underact.synth.__main__ import read_model

    read_model(folder / "model.json", NAME)
    inp = emit.read_inputs(folder / "model.json", folder / "design.json", root=folder.parent)
    spec_of(inp.model)
    emit.generate(inp)


def _outcome(folder: Path) -> tuple[int, str]:
    from underact.base import cli

    try:
        _stages(folder)
    except Exception as e:  # noqa: BLE001 - every exception is classified, as the CLI does
        return cli.classify(e)
    return 0, "accepted"


@pytest.mark.slow
def test_no_tampered_artefact_ends_in_an_internal_error(base: Path, tmp_path: Path) -> None:
    folder = tmp_path / NAME
    shutil.copytree(base, folder)
    originals = {f: (base / f).read_text(encoding="utf-8") for f in ("model.json", "design.json")}
    assert _outcome(folder) == (0, "accepted")  # the untampered pair passes
    counts: Counter[str] = Counter()
    internal: list[str] = []
    cases = 0
    for file, text in originals.items():
        doc = json.loads(text)
        # leaves and sections of the parts every stage reads (the srepr matrices are covered by the parser's tests)
        paths = [p for p in _paths(doc) if p[0] not in ("audit", "generator", "input_sha256", "checks", "linear",
                                                         "rounding", "defaults", "T", "V", "M", "coriolis", "h",
                                                         "F_g", "S", "S_dot", "AS", "C_c", "F_gc", "Q_c", "energy")]
        for keys in paths:
            for value in WRONG:
                (folder / file).write_text(json.dumps(_set(doc, keys, value), indent=2), encoding="utf-8")
                code, line = _outcome(folder)
                cases += 1
                counts[f"exit {code}"] += 1
                if code == 1:
                    internal.append(f"{file} {list(keys)} = {value!r}: {line}")
        for label, edit in TEXTS:
            (folder / file).write_text(edit(text), encoding="utf-8")
            code, line = _outcome(folder)
            cases += 1
            counts[f"exit {code}"] += 1
            if code == 1:
                internal.append(f"{file} {label}: {line}")
        (folder / file).write_text(text, encoding="utf-8")
    print(f"\ntampering sweep: {cases} tampered artefacts, {dict(counts)}, {len(internal)} internal errors")
    assert cases > 500
    assert not internal, f"{len(internal)} internal errors:\n" + "\n".join(internal[:40])
