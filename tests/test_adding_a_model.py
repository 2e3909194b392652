"""README's "Adding a model" is true: its model file, as printed there, goes through the whole pipeline.

The python block under the heading is written to a folder outside the repository, named in UNDERACT_MODEL_PATH,
and `python -m underact.pipeline` runs derive → synth → codegen → build (gcc and clang, double and float) → sim on
it into temporary folders. Nothing in the repository is touched. Then the refusals the README promises, each in
one line.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def readme_model() -> tuple[str, str]:
    """(model name, source) of the first python block of README's "Adding a model"."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Adding a model", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None, "README's Adding a model has no python block"
    name = re.search(r'name="([a-z0-9_]+)"', code.group(1))
    assert name is not None
    return name.group(1), code.group(1)


def _run(args: list[str], models: Path, **kw: object) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "UNDERACT_MODEL_PATH": str(models)}
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, check=False,
                          timeout=300)


def test_readme_model_goes_through_the_pipeline(tmp_path: Path) -> None:
    name, source = readme_model()
    models = tmp_path / "models"
    models.mkdir()
    (models / f"{name}.py").write_text(source, encoding="utf-8")
    gen, build = tmp_path / "generated", tmp_path / "build"
    r = _run(["-m", "underact.pipeline", "--no-firmware", "--no-figures", "--generated", str(gen), "--build",
              str(build), name], models)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    times = json.loads((build / name / "pipeline.json").read_text(encoding="utf-8"))
    assert set(times) >= {"derive", "synth", "codegen", "build", "sim", "total"}
    metrics = json.loads((build / name / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["runs"] and all(run["status"] == "ok" for run in metrics["runs"].values())
    design = json.loads((gen / name / "design.json").read_text(encoding="utf-8"))
    assert design["defaults"], "the defaults the model relied on are recorded"
    assert not (ROOT / "generated" / name).exists()


@pytest.mark.parametrize(("edit", "message"), [
    (lambda s: s.replace('name="inverted_pendulum"', 'name="other"'), "the name must be the file's"),
    (lambda s: s.replace("inputs={tau: 0}", "inputs={tau: 1}"), "not an equilibrium"),
    (lambda s: s.replace("B=sp.Matrix([[1]])", "B=sp.Matrix([[1, 0]])"), "B has shape"),
    (lambda s: s.replace("m.symbol * l.symbol**2", "m.symbol * sp.Symbol('L')**2"), "does not declare"),
    (lambda s: s.replace("def model()", "def modelx()"), "no function model()"),
    (lambda s: s.replace("return MechanicalModel(", "return (MechanicalModel("), "syntax error"),
    (lambda s: s.replace('outputs={"theta": th},', 'outputs={"theta": th}, controller=Controller(kind="pid"),')
     .replace("import sympy as sp\n", "import sympy as sp\n\nfrom underact import Controller\n"),
     "controller kind 'pid' is unknown"),
])
def test_bad_model_files_are_refused_in_one_line(edit: object, message: str, tmp_path: Path) -> None:
    name, source = readme_model()
    models = tmp_path / "models"
    models.mkdir()
    (models / f"{name}.py").write_text(edit(source), encoding="utf-8")  # type: ignore[operator]
    r = _run(["-m", "underact.derive", "--out", str(tmp_path / "gen"), name], models)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: derive:"), r.stderr
    assert message in lines[0], lines[0]
    assert not (tmp_path / "gen" / name).exists()


def test_an_uncontrollable_design_names_the_mode(tmp_path: Path) -> None:
    name, source = readme_model()
    models = tmp_path / "models"
    models.mkdir()
    # the motor acts on nothing: B = 0 (still the right shape), so the linearisation cannot be stabilised
    (models / f"{name}.py").write_text(source.replace("B=sp.Matrix([[1]])", "B=sp.Matrix([[0]])"), encoding="utf-8")
    assert _run(["-m", "underact.derive", "--out", str(tmp_path), name], models).returncode == 0
    r = _run(["-m", "underact.synth", "--out", str(tmp_path), name], models)
    assert r.returncode == 2 and r.stderr.startswith("error: synth:"), r.stderr
    assert "uncontrollable" in r.stderr.lower() or "rank" in r.stderr.lower(), r.stderr
