"""The toolchain as a user installs it: the wheel, a non-editable install, ``underact pipeline`` on their own folder.

The wheel is built from a copy of the package sources (``pip wheel``, with build isolation from the configured
wheels, as a user's ``pip install .`` does), so that no build folder lands in the repository. It is installed
with ``pip install --no-deps`` into a fresh virtual environment that has no pip of its own and sees no system
packages. Its dependencies (SymPy, CasADi, …, pinned in pyproject.toml) are this test environment's: one ``.pth``
line names this environment's site-packages folder. That saves the minute a full ``pip install`` of them takes
and is honest about underact: a path line in a ``.pth`` file adds the folder to ``sys.path`` but does not run the
``.pth`` files inside it, so the editable install there (a finder registered by its own ``.pth``) stays inert,
and the fresh environment's own site-packages, where the wheel went, comes first. The test checks that the wheel
installs one top-level import package, ``underact`` (the card's folders as ``underact.derive``, …, the shipped
models as ``underact.models``), and that each stage is imported from there.

Then a user's project folder outside the repository, with only ``models/<name>.py`` (the README's model), goes
through ``underact pipeline --no-firmware`` from that folder: the outputs must be under its ``generated/`` and
``build/``, and nothing may be added to or changed in the fresh site-packages. The folder also holds a ``sim.py``, a
``synth.py`` and a ``derive/`` package of the user's that would stop the tool if any stage imported them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from tests.test_adding_a_model import readme_model

ROOT = Path(__file__).resolve().parent.parent
#: The source folders of the wheel (pyproject.toml's package-dir) and the modules the test imports from it.
FOLDERS = ("underact", "base", "derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "fmu", "models",
           "kinds")
PACKAGES = ("underact", "underact.base", "underact.derive", "underact.synth", "underact.codegen", "underact.sim",
            "underact.sweep", "underact.firmware", "underact.bench", "underact.fmu", "underact.models",
            "underact.kinds")

pytestmark = pytest.mark.slow


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder``: (size, mtime in ns)."""
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _env() -> dict[str, str]:
    """The user's environment: none of the variables that would point underact at this repository."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("UNDERACT_", "PYTHON"))}
    env.pop("VIRTUAL_ENV", None)
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A virtual environment with the wheel installed, not editable; its folder."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for pkg in FOLDERS:
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    dist = tmp / "dist"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(dist), str(src)],
                       capture_output=True, text=True, check=False, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    wheels = sorted(dist.glob("underact-*.whl"))
    assert len(wheels) == 1, wheels

    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "underact_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n", encoding="utf-8")
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                        "--quiet", str(wheels[0])], capture_output=True, text=True, check=False, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return venv


def _site(venv: Path) -> Path:
    out = subprocess.run([str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_paths()"
                          "['purelib'])"], capture_output=True, text=True, check=True, env=_env())
    return Path(out.stdout.strip())


def test_the_stages_are_imported_from_the_installed_wheel(installed: Path, tmp_path: Path) -> None:
    code = f"import importlib; print('\\n'.join(importlib.import_module(p).__file__ for p in {PACKAGES!r}))"
    r = subprocess.run([str(installed / "bin" / "python"), "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, check=False, env=_env())
    assert r.returncode == 0, r.stderr
    site = _site(installed)
    for pkg, path in zip(PACKAGES, r.stdout.split(), strict=True):
        assert Path(path).is_relative_to(site), f"{pkg} imported from {path}, not the installed wheel in {site}"
    assert (site / "underact" / "codegen" / "templates").is_dir(), "the wheel lacks the codegen templates"
    assert list((site / "underact" / "kinds" / "lqr" / "templates").glob("*.in")), "no kinds' templates in the wheel"
    assert list((site / "underact" / "firmware").glob("*.c")), "the wheel lacks the firmware sources"
    assert (site / "underact" / "models" / "cart_pole.py").is_file(), "the wheel lacks the shipped example models"
    top = sorted({Path(line.split(",")[0]).parts[0] for dist in site.glob("underact-*.dist-info")
                  for line in (dist / "RECORD").read_text(encoding="utf-8").splitlines()})
    assert [t for t in top if not t.endswith(".dist-info") and t != ".."] == ["underact"], \
        f"the wheel installs other top-level names than underact: {top}"


def test_every_subpackage_is_in_the_wheel() -> None:
    """pyproject.toml lists the packages (package-dir maps folders): a folder with __init__.py must be among them."""
    import tomllib

    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    dirs = {v: k for k, v in conf["package-dir"].items()}
    found = sorted(".".join([dirs[init.relative_to(ROOT).parts[0]], *init.relative_to(ROOT).parts[1:-1]])
                   for folder in dirs for init in (ROOT / folder).rglob("__init__.py")
                   if "__pycache__" not in init.parts)
    assert sorted(conf["packages"]) == found


def test_underact_pipeline_on_a_user_folder_outside_the_repository(installed: Path, tmp_path: Path) -> None:
    name, source = readme_model()
    project = tmp_path / "my project"  # a space: every path is quoted
    (project / "models").mkdir(parents=True)
    (project / "models" / f"{name}.py").write_text(source, encoding="utf-8")
    hijack = "raise SystemExit('a stage imported the user\\'s {} from the project folder')\n"
    for shadow in ("sim.py", "synth.py", "derive/__init__.py"):
        (project / shadow).parent.mkdir(exist_ok=True)
        (project / shadow).write_text(hijack.format(shadow), encoding="utf-8")
    site = _site(installed)
    before = _snapshot(site)
    exe = installed / "bin" / "underact"
    assert exe.is_file(), "the wheel installs no `underact` console script"

    listed = subprocess.run([str(exe), "models", "--names"], cwd=project, capture_output=True, text=True,
                            check=False, env=_env(), timeout=120)
    assert listed.returncode == 0, listed.stdout + listed.stderr
    assert {name, "cart_pole", "swing", "ball_beam"} <= set(listed.stdout.split()), listed.stdout

    r = subprocess.run([str(exe), "pipeline", "--no-firmware", name], cwd=project, capture_output=True, text=True,
                       check=False, env=_env(), timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    gen, build = project / "generated" / name, project / "build" / name
    for f in ("model.json", "equations.md", "design.json", "design.md", "c/Makefile", f"c/{name}_plant.c"):
        assert (gen / f).is_file(), f"{gen / f} was not written"
    for f in ("pipeline.json", "metrics.json", "outputs.png", "c-gcc-f64-O2", "c-clang-f32-O2"):
        assert (build / f).exists(), f"{build / f} was not written"
    assert "`underact codegen`" in (gen / "c" / f"{name}_plant.h").read_text(encoding="utf-8")
    assert sorted(p.name for p in project.iterdir()) == ["build", "derive", "generated", "models", "sim.py", "synth.py"]
    assert _snapshot(site) == before, "the pipeline wrote into the installed package"
    assert not (site / "generated").exists() and not (site / "build").exists()

    # --project from elsewhere: the same folder, and an unknown model is one line naming the project's models/
    other = subprocess.run([str(exe), "--project", str(project), "derive", "no_such_model"], cwd=tmp_path,
                           capture_output=True, text=True, check=False, env=_env(), timeout=120)
    lines = other.stderr.strip().splitlines()
    assert other.returncode == 2 and len(lines) == 1, other.stderr
    assert lines[0].startswith("error: derive: no model 'no_such_model'") and str(project / "models") in lines[0]
