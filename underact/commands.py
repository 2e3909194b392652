"""``underact <command> [MODEL…]``: the toolchain's one command line, on a project folder.

``underact [--project DIR] <command> [options] [MODEL…]`` runs one stage on the project folder (default: the
working directory; underact.base.project): models from its ``models/`` folder (and UNDERACT_MODEL_PATH) beside the
shipped examples, artefacts under its ``generated/``, everything else under its ``build/``. ``underact <command>
--help`` lists a command's options; errors and exit codes are those of :mod:`underact.base.cli`.

A command is a module with ``main(argv: list[str] | None) -> int``, registered in :data:`COMMANDS` by one line; the
module is imported only when its command runs, so ``underact --help`` starts at once.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from pathlib import Path

from underact.base import cli, project

#: command → (module with ``main(argv)``, one line of help). A new stage is one more line here.
COMMANDS: dict[str, tuple[str, str]] = {
    "models": ("underact.listing", "list the models: shipped examples and the project's own"),
    "derive": ("underact.derive.__main__", "Lagrangian -> generated/<model>/model.json and equations.md"),
    "synth": ("underact.synth.__main__", "model.json -> generated/<model>/design.json and design.md"),
    "codegen": ("underact.codegen.__main__", "model.json + design.json -> generated/<model>/c/"),
    "build": ("underact.build", "compile generated/<model>/c: gcc and clang, double and float, strict warnings"),
    "sim": ("underact.sim.run", "run the closed loops: CSV, figures and metrics.json in build/<model>/"),
    "firmware": ("underact.firmware.__main__", "cross-compile the controllers for a Cortex-M4F, run them under QEMU"),
    "sweep": ("underact.sweep.__main__", "robustness sweeps of the models as Dask tasks: Parquet, summary, figures"),
    "fmu": ("underact.fmu.__main__", "FMI 2.0 FMUs (Model Exchange, Co-Simulation) of the plant and the closed loop"),
    "bench": ("underact.bench.__main__", "time derive, generated C and the closed loop against SymPy, CasADi, SciPy"),
    "pipeline": ("underact.pipeline", "derive -> synth -> codegen -> build -> sim -> firmware, seconds per stage"),
}


def _usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items())
    return ("usage: underact [--project DIR] <command> [options] [MODEL...]\n\n"
            "Runs a stage on the project folder DIR (default: the working directory): models from DIR/models/ and\n"
            "the shipped examples, artefacts in DIR/generated/, builds, simulations and figures in DIR/build/.\n\n"
            f"commands:\n{rows}\n\n`underact <command> --help` lists the options of a command.\n")


def _split_project(argv: list[str]) -> tuple[str | None, list[str]]:
    """(the ``--project`` value, the other arguments); ``--project`` may stand before or after the command."""
    rest: list[str] = []
    folder: str | None = None
    it = iter(argv)
    for arg in it:
        if arg == "--":
            rest += [arg, *it]
            break
        if arg == "--project":
            folder = next(it, None)
            if folder is None:
                raise ValueError("--project needs a folder")
        elif arg.startswith("--project="):
            folder = arg.split("=", 1)[1]
        else:
            rest.append(arg)
    return folder, rest


def command(name: str) -> Callable[[list[str] | None], int]:
    """The ``main`` of a registered command."""
    module, _ = COMMANDS[name]
    main: Callable[[list[str] | None], int] = importlib.import_module(module).main
    return main


def main(argv: list[str] | None = None) -> int:
    """Dispatch to a command's ``main``; one line and exit 2 for an unknown command or a bad project folder."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        folder, args = _split_project(args)
    except ValueError as e:
        print(f"error: underact: {e}; see `underact --help`", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    if not args or args[0] in ("-h", "--help", "help"):
        sys.stdout.write(_usage())
        return cli.EXIT_OK if args else cli.EXIT_BAD_INPUT
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"error: underact: unknown command {name!r} (commands: {', '.join(COMMANDS)}); see `underact --help`",
              file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    if folder is not None:
        path = Path(folder).expanduser()
        if not path.is_dir():
            print(f"error: underact: project folder {path} does not exist or is not a folder; create it "
                  "(mkdir -p) or give another with --project", file=sys.stderr)
            return cli.EXIT_BAD_INPUT
        project.use(path)
    else:
        project.use(project.root())  # the stages' child processes see the same project even if they change folder
    return command(name)(rest)


if __name__ == "__main__":
    sys.exit(main())
