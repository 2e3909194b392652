"""The ``underact`` command line: its command table, the project folder, refusals in one line, the output helper."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests import procs
from tests.test_adding_a_model import readme_model
from underact import commands, pipeline
from underact.base import fmt, project

ROOT = Path(__file__).resolve().parent.parent


def _underact(*args: str, cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    base = {k: v for k, v in os.environ.items() if not k.startswith("UNDERACT_")}
    return subprocess.run([sys.executable, "-m", "underact", *args], cwd=cwd, env=base | (env or {}),
                          capture_output=True, text=True, check=False, timeout=300)


def _one_error_line(r: subprocess.CompletedProcess[str], prefix: str, code: int = 2) -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == code and len(lines) == 1 and lines[0].startswith(prefix), (r.returncode, r.stderr)
    return lines[0]


def test_every_command_is_a_module_with_main() -> None:
    import importlib

    for name, (module, text) in commands.COMMANDS.items():
        assert callable(importlib.import_module(module).main), name
        assert text and "\n" not in text


def test_help_lists_every_command(tmp_path: Path) -> None:
    r = _underact("--help", cwd=tmp_path)
    assert r.returncode == 0
    for name in commands.COMMANDS:
        assert f"\n  {name} " in r.stdout, name
    assert _underact(cwd=tmp_path).returncode == 2  # no command: the usage, and exit 2


def test_unknown_command_and_bad_project_are_one_line(tmp_path: Path) -> None:
    line = _one_error_line(_underact("derivee", "acrobot", cwd=tmp_path), "error: underact: unknown command")
    assert "derive" in line and "--help" in line
    line = _one_error_line(_underact("--project", str(tmp_path / "nowhere"), "derive", cwd=tmp_path),
                           "error: underact: project folder")
    assert "mkdir" in line
    _one_error_line(_underact("derive", "--project", cwd=tmp_path), "error: underact: --project needs a folder")


def test_a_project_folder_holds_models_and_outputs(tmp_path: Path) -> None:
    name, source = readme_model()
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / f"{name}.py").write_text(source, encoding="utf-8")
    listed = _underact("models", "--json", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    files = json.loads(listed.stdout)
    assert Path(files[name]) == tmp_path / "models" / f"{name}.py"
    assert set(files) > {name}, "the shipped examples are listed beside the project's model"

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = _underact("--project", str(tmp_path), "derive", name, cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "generated" / name / "model.json").is_file()
    r = _underact("synth", name, cwd=tmp_path)  # --project defaults to the working directory
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "generated" / name / "design.json").is_file()
    assert list(elsewhere.iterdir()) == []

    # build without generated C: one line naming the command that writes it
    line = _one_error_line(_underact("build", name, cwd=tmp_path), "error: build:")
    assert f"underact codegen {name}" in line
    r = _underact("codegen", name, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _underact("build", "--cc", "gcc", "--precision", "f32", name, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "build" / name / "c-gcc-f32-O2").is_dir()
    assert not (tmp_path / "build" / name / "c-clang-f64-O2").exists()


def test_the_project_resolver(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(project.ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert project.root() == tmp_path.resolve()
    assert project.model_folders() == []
    (tmp_path / "models").mkdir()
    extra = tmp_path / "more"
    monkeypatch.setenv(project.MODEL_PATH_ENV, os.pathsep.join([str(extra), str(tmp_path / "models")]))
    assert project.model_folders() == [tmp_path / "models", extra]
    monkeypatch.setenv(project.ENV, str(extra))
    assert project.generated() == extra / "generated" and project.build() == extra / "build"


def test_numbers_are_printed_to_four_significant_digits() -> None:
    assert fmt.quantity(2.4222382290810813, "mm") == "2.422 mm"
    assert fmt.quantity(0.000123456, "s") == "0.0001235 s"
    assert fmt.quantity(12345678.9, "N") == "1.235e+07 N"
    assert fmt.quantity(3, "runs") == "3 runs"
    assert fmt.quantity(None, "m") == "n/a"
    assert fmt.number(float("nan")) == "nan"
    assert fmt.seconds(40.0) == "40 s"


def test_progress_bars_follow_the_switch(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv(fmt.PROGRESS_ENV, "0")
    assert list(fmt.progress(range(3), desc="x")) == [0, 1, 2]
    assert capsys.readouterr().err == ""
    monkeypatch.setenv(fmt.PROGRESS_ENV, "1")
    assert list(fmt.progress(range(3), desc="counting")) == [0, 1, 2]
    with fmt.bar(desc="frames", total=2) as advance:
        advance(1)
        advance(1)
    err = capsys.readouterr().err
    assert "counting" in err and "frames" in err


def test_the_pipeline_passes_progress_on_and_keeps_the_error_line() -> None:
    done, rest = pipeline._segments(b"a\rb\nerror: x")
    assert done == [b"a\r", b"b\n"] and rest == b"error: x"


def test_sigterm_ends_the_pipeline_and_its_stage(tmp_path: Path) -> None:
    name, source = readme_model()
    marker = tmp_path / "started"
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / f"{name}.py").write_text(procs.slow_model(source, marker), encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if not k.startswith("UNDERACT_")}
    code, err = procs.terminate_when_started(["-m", "underact", "pipeline", "--no-firmware", name], marker, tmp_path,
                                             env)
    assert code == 143, err
    assert err.strip().splitlines()[-1].startswith("error: pipeline: terminated"), err
    alive = procs.alive_with(str(tmp_path / "generated"))
    assert not alive, f"stage processes left running: {alive}"


#: The top-level names the stages had before they were one package (issue 20): a project folder may hold any.
OLD_NAMES = ("derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "fmu", "base")


def test_a_users_files_named_like_the_stages_change_nothing(tmp_path: Path) -> None:
    """``python -m underact`` puts the project folder first on sys.path: no stage may import a generic name from it."""
    name, source = readme_model()
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / f"{name}.py").write_text(source, encoding="utf-8")
    hijack = "raise SystemExit('hijacked: a stage imported {} from the project folder')\n"
    for i, old in enumerate(OLD_NAMES):  # some as modules, some as packages
        path = tmp_path / (f"{old}/__init__.py" if i % 2 else f"{old}.py")
        path.parent.mkdir(exist_ok=True)
        path.write_text(hijack.format(old), encoding="utf-8")
    for stage in ("derive", "synth", "codegen"):
        r = _underact(stage, name, cwd=tmp_path)
        assert r.returncode == 0 and "hijacked" not in r.stdout + r.stderr, (stage, r.stdout[-2000:], r.stderr[-2000:])
    assert (tmp_path / "generated" / name / "c" / "Makefile").is_file()
