"""``underact synth MODEL…``: write generated/<model>/design.json and design.md from model.json, or check them.

Default folder: the project's ``generated/`` (:mod:`underact.base.project`).

A model.json that cannot be read or a design that cannot be made is refused before anything is written, in one
line (``error: synth: <cause>; <fix>``, exit 2); ``--debug`` shows the traceback. Exit codes: :mod:`underact.base.cli`.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from underact.base import cli, fmt, golden, project
from underact.base.artefact import ArtefactFormatError
from underact.derive.errors import ModelError
from underact.derive.safe_expr import ArtefactParseError
from underact.synth import kinds, serialise
from underact.synth.errors import DimensionError, ModelFileError, SynthError
from underact.synth.load import PlantModel, load

FILES = ("design.json", "design.md")


def read_model(path: Path, name: str) -> PlantModel:
    """:func:`synth.load.load`, with a damaged model.json (bad JSON, bad expression, bad structure) named as such."""
    try:
        return load(path, name)
    except (SynthError, ModelError, DimensionError, ArtefactFormatError):  # the last names the file already
        raise
    except ArtefactParseError as e:
        raise ModelFileError(f"{path}: {cli.one_line(str(e))}") from e
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ModelFileError(f"{path} is not valid JSON ({e}); it is damaged (a write cut short?): regenerate it with "
                             "`underact derive`") from e
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as e:
        raise ModelFileError(f"{path} is not a model.json of this version ({type(e).__name__}: {e}); regenerate it "
                             "with `underact derive`") from e


def write_design(name: str, source: Path, out: Path) -> float:
    """Design ``name`` from ``source/<name>/model.json`` into ``out/<name>/``; return the seconds it took.

    A file that already holds the same artefact under the regeneration contract (:mod:`underact.base.golden`: numbers
    within a relative 1e-9, the rest exact) is left as it is, so its hash, and the C generated from it, stay.
    """
    t0 = time.perf_counter()
    plant = read_model(source / name / "model.json", name)
    doc, md = kinds.document(plant)
    folder = out / name
    folder.mkdir(parents=True, exist_ok=True)
    golden.write_all_changed({folder / "design.json": serialise.dumps(doc), folder / "design.md": md})
    return time.perf_counter() - t0


def check(names: list[str], committed: Path) -> int:
    """Regenerate into a temporary folder and compare with ``committed`` under the contract; 0 when it holds."""
    return golden.check_regenerated(names, committed, lambda name, tmp: write_design(name, committed, tmp), FILES,
                                    command="underact synth")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = cli.parser("synth", prog="underact synth", description=__doc__)
    ap.add_argument("models", nargs="+", help="models to design (each needs <folder>/<model>/model.json)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--out", type=Path, default=None, help="read <out>/<model>/model.json, write design.json and "
                                                          "design.md there (default: the project's generated/)")
    g.add_argument("--check", type=Path, help="compare a fresh design with the files in this folder")
    args = ap.parse_args(argv)

    def body() -> int:
        if args.check is not None:
            return check(args.models, args.check)
        out = args.out or project.generated()
        for name in args.models:
            seconds = write_design(name, out, out)
            print(f"synth {name}: {fmt.seconds(seconds)} -> {out / name}/design.json, design.md")
        return 0

    return cli.run("synth", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
