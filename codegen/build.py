"""Compiling generated C: through the generated Makefile, with a chosen compiler, precision and optimisation.

Used by the tests, the binding, the printer comparison and ``underact sim``. A compiler that is absent is reported
by :func:`have_compiler`, never silently replaced by another.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from underact.codegen.errors import CompileError

STRICT = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror")
FLOAT_STRICT = ("-Wdouble-promotion", "-Wconversion")


def have_compiler(cc: str) -> bool:
    """Whether ``cc`` is on PATH."""
    return shutil.which(cc) is not None


def compiler_version(cc: str) -> str:
    """First line of ``cc --version``."""
    out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True)
    return out.stdout.splitlines()[0].strip()


@dataclass(frozen=True)
class BuildConfig:
    """One build of a generated folder: compiler, float or double, optimisation flags."""

    cc: str = "gcc"
    float_build: bool = False
    opt: str = "-O2"

    @property
    def tag(self) -> str:
        """A folder name for this configuration."""
        return f"{self.cc}-{'f32' if self.float_build else 'f64'}{self.opt.replace(' ', '')}"


def make(src: Path, build_dir: Path, config: BuildConfig, *targets: str) -> None:
    """Run the generated Makefile of ``src`` into ``build_dir``; a failure raises with the compiler's output.

    A folder with a manifest is checked first (:func:`underact.codegen.manifest.load`: a source edited after
    codegen is refused in one line) and its manifest copied into ``build_dir`` beside the library, where
    :func:`underact.codegen.manifest.load_built` reads it.
    """
    if not have_compiler(config.cc):
        raise CompileError(f"compiler {config.cc!r} is not installed (apt-get install -y {config.cc})")
    from underact.codegen import manifest

    checked = manifest.load(src) if (src / manifest.NAME).is_file() else None  # refuses sources edited by hand
    cmd = ["make", "--no-print-directory", "-C", str(src), f"BUILD={build_dir.resolve()}", f"CC={config.cc}",
           f"OPT={config.opt}", f"FLOAT={1 if config.float_build else 0}", *targets]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise CompileError(f"{' '.join(cmd)} failed:\n{res.stdout}\n{res.stderr}")
    if checked is not None:  # the build's own copy, read by the binding and the batch simulator
        manifest.copy_into(src, build_dir)


def compile_c(sources: list[Path], output: Path, *, cc: str = "gcc", flags: tuple[str, ...] = STRICT,
              extra: tuple[str, ...] = (), shared: bool = False, include: tuple[Path, ...] = ()) -> Path:
    """Compile and link sources into an executable (or a shared library) with explicit flags."""
    if not have_compiler(cc):
        raise CompileError(f"compiler {cc!r} is not installed (apt-get install -y {cc})")
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, *flags, *extra, *(f"-I{p}" for p in include)]
    if shared:
        cmd += ["-shared", "-fPIC"]
    cmd += [*(str(s) for s in sources), "-o", str(output), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise CompileError(f"{' '.join(cmd)} failed:\n{res.stderr}")
    return output
