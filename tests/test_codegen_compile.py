"""The generated C compiles warning-free: gcc and clang, -O0 and -O2, double, float (with -Wdouble-promotion
-Wconversion), the mixed build of a firmware image (double plant, float controller) and, in double, ISO C90;
CMake builds it too."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from underact.codegen import testing
from underact.codegen.build import FLOAT_STRICT, STRICT, BuildConfig, compile_c, have_compiler, make
from underact.codegen.emit import runtime_sources

CONFIGS = [BuildConfig(cc, fl, opt) for cc in ("gcc", "clang") for fl in (False, True) for opt in ("-O0", "-O2")]


@pytest.fixture(scope="module")
def src(tmp_path_factory: pytest.TempPathFactory) -> testing.Sources:
    return testing.sources("ball_beam", tmp_path_factory.mktemp("compile"))


@pytest.mark.parametrize("config", CONFIGS, ids=[c.tag for c in CONFIGS])
def test_makefile_builds_warning_free(config: BuildConfig, src: testing.Sources, tmp_path: Path) -> None:
    if not have_compiler(config.cc):
        pytest.skip(f"{config.cc} is not installed; `make build` installs clang with apt-get (needs root)")
    make(src.folder, tmp_path, config)
    status = subprocess.run([str(tmp_path / "ball_beam_sim"), "reduced", "46", "continuous", "-", "1"],
                            capture_output=True, text=True, check=True).stdout
    assert '"status": "ok"' in status


def _sources(src: testing.Sources) -> list[Path]:
    """The driver's sources: plant, controller, closed-loop runner, driver and the C runtime."""
    return [*(src.folder / f"ball_beam_{f}.c" for f in ("plant", "ctrl", "batch", "sim")), *runtime_sources(src.folder)]


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_float_controller_with_double_plant(cc: str, src: testing.Sources, tmp_path: Path) -> None:
    if not have_compiler(cc):
        pytest.skip(f"{cc} is not installed; `make build` installs clang with apt-get (needs root)")
    exe = compile_c(_sources(src),
                    tmp_path / "mixed", cc=cc, flags=(*STRICT, *FLOAT_STRICT, "-O2"),
                    extra=("-DBALL_BEAM_CTRL_FLOAT",))
    out = subprocess.run([str(exe), "full", "46", "continuous", "-", "1"], capture_output=True, text=True, check=True)
    assert '"status": "ok"' in out.stdout


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_double_build_is_c89_clean(cc: str, src: testing.Sources, tmp_path: Path) -> None:
    """The double build is also ISO C90 (no mixed declarations, no C99 library calls); the float build needs C99's
    sinf/cosf."""
    if not have_compiler(cc):
        pytest.skip(f"{cc} is not installed; `make build` installs clang with apt-get (needs root)")
    exe = compile_c(_sources(src),
                    tmp_path / "c89", cc=cc, flags=("-std=c89", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2"))
    out = subprocess.run([str(exe), "reduced", "46", "Ts0.02", "-", "1"], capture_output=True, text=True, check=True)
    assert '"status": "ok"' in out.stdout


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed")
def test_cmake_builds_library_and_driver(src: testing.Sources, tmp_path: Path) -> None:
    subprocess.run(["cmake", "-S", str(src.folder), "-B", str(tmp_path), "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(tmp_path)], check=True, capture_output=True)
    assert (tmp_path / "ball_beam_sim").is_file()
