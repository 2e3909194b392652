"""``underact build [MODEL…]``: compile each model's generated C, every compiler × precision, strict warnings.

Compiles ``generated/<model>/c`` through its own Makefile (``-std=c99 -Wall -Wextra -Wpedantic -Werror``, plus
``-Wdouble-promotion -Wconversion`` for float) into ``build/<model>/c-<cc>-<f32|f64>-O2/``, by default with gcc and
clang, double and float. Default models: every model of the project with generated C. A compiler that is absent
or a warning is one line (``error: build: …``): exit 2 for a missing compiler or folder, 1 for a failed compile.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from underact.base import cli, fmt, project
from underact.codegen.build import BuildConfig, have_compiler, make
from underact.codegen.errors import CompileError

COMPILERS = ("gcc", "clang")
PRECISIONS = ("f64", "f32")


class MissingCompiler(CompileError):
    """A compiler that was asked for is not installed."""


def configs(compilers: tuple[str, ...] = COMPILERS, precisions: tuple[str, ...] = PRECISIONS) -> list[BuildConfig]:
    """One build configuration per compiler × precision, in that order."""
    return [BuildConfig(cc=cc, float_build=p == "f32") for cc in compilers for p in precisions]


def build_model(name: str, *, generated: Path, build: Path, builds: list[BuildConfig]) -> list[Path]:
    """Compile ``generated/<name>/c`` once per configuration; the build folders."""
    src = generated / name / "c"
    if not (src / "Makefile").is_file():
        raise FileNotFoundError(2, "no generated C (run `underact codegen " + name + "` first)", str(src / "Makefile"))
    missing = sorted({cfg.cc for cfg in builds if not have_compiler(cfg.cc)})
    if missing:
        raise MissingCompiler(f"compiler {', '.join(missing)} is not installed; install it (apt-get install -y "
                              f"{' '.join(missing)}) or choose the compilers with --cc")
    folders = []
    for cfg in fmt.progress(builds, desc=f"build {name}", unit="build"):
        folder = build / name / f"c-{cfg.tag}"
        make(src, folder, cfg)
        folders.append(folder)
    return folders


def main(argv: list[str] | None = None) -> int:
    """Compile the generated C of each model."""
    from underact.derive import registry

    ap = cli.parser("build", prog="underact build", description=__doc__)
    ap.add_argument("models", nargs="*", help="models (default: every model with generated/<model>/c)")
    ap.add_argument("--cc", action="append", choices=COMPILERS, default=None,
                    help="compiler (repeatable; default gcc and clang)")
    ap.add_argument("--precision", action="append", choices=PRECISIONS, default=None,
                    help="real type (repeatable; default f64 and f32)")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--build", type=Path, default=None, help="build root (default: the project's build/)")
    args = ap.parse_args(argv)
    generated = (args.generated or project.generated()).resolve()
    build = (args.build or project.build()).resolve()
    builds = configs(tuple(args.cc or COMPILERS), tuple(args.precision or PRECISIONS))

    def body() -> int:
        names = args.models or [m for m in registry.available() if (generated / m / "c").is_dir()]
        if not names:
            raise FileNotFoundError(2, "no model has generated C (run `underact codegen MODEL` first)",
                                    str(generated))
        for name in names:
            t0 = time.perf_counter()
            folders = build_model(name, generated=generated, build=build, builds=builds)
            print(f"build {name}: {len(folders)} builds ({', '.join(c.tag for c in builds)}) in {build / name}/ "
                  f"({fmt.seconds(time.perf_counter() - t0)})")
        return 0

    return cli.run("build", body, debug=args.debug, failures=(CompileError,))


if __name__ == "__main__":
    sys.exit(main())
