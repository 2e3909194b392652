"""``underact derive [MODEL…]``: regenerate generated/<model>/model.json and equations.md, or check them.

Default folder: the project's ``generated/`` (:mod:`underact.base.project`); default models: all of them.

A bad model is refused before anything is written, in one line (``error: derive: <cause>; <fix>``, exit 2);
``--debug`` shows the traceback. Exit codes: :mod:`underact.base.cli`.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from underact.base import cli, fmt, project

if TYPE_CHECKING:
    from underact.derive.model import MechanicalModel


def _model(name: str) -> MechanicalModel:
    """The model of ``name``; an exception raised by the model file's own code is a bad model file (exit 2)."""
    from underact.derive import registry
    from underact.derive.errors import ModelError

    try:
        return registry.load(name)
    except ModelError:
        raise
    except Exception as e:  # the model file is user code: whatever it raises is an error of the input
        where = registry.model_file(name)
        raise ModelError(f"model file {where}: building the model raised {type(e).__name__}: "
                         f"{cli.one_line(str(e))}; fix the model file (run with --debug for the traceback)") from e


def write_model(name: str, out: Path) -> float:
    """Derive one model into ``out/<name>/``; return the seconds it took. Nothing is written unless all succeed."""
    from underact.base import golden, text
    from underact.derive import audit, registry, report, serialise, spec_check, spec_text
    from underact.derive.engine import derive
    from underact.derive.errors import ModelError

    t0 = time.perf_counter()
    model = _model(name)
    spec_text.check_text(model)  # before the derivation: a 50 MB title is refused at once
    derived = derive(model)
    spec_check.check(derived)
    rows = audit.run(derived)
    inputs = registry.model_files(name)
    doc = serialise.to_json(derived, rows, inputs=inputs)
    text.check_model_json(doc, file="model.json", error=ModelError)  # what every later stage re-checks
    md = report.render(derived, rows, input_sha256=doc["input_sha256"]["model_file"],
                       model_file=registry.shown_path(name))
    folder = out / name
    folder.mkdir(parents=True, exist_ok=True)
    golden.write_all_changed({folder / "model.json": serialise.dumps(doc), folder / "equations.md": md})
    return time.perf_counter() - t0


def check(names: list[str], committed: Path) -> int:
    """Regenerate into a temporary folder and compare with ``committed`` under the contract; 0 when it holds."""
    from underact.base import golden

    return golden.check_regenerated(names, committed, write_model, ("model.json", "equations.md"),
                                    command="underact derive")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (its output does not depend on Python's hash seed: tests/test_hash_seed.py)."""
    from underact.derive import registry

    ap = cli.parser("derive", prog="underact derive", description=__doc__)
    ap.add_argument("models", nargs="*", help=f"models to derive (default: all of {', '.join(registry.available())})")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--out", type=Path, default=None,
                   help="write <out>/<model>/ (default: the project's generated/)")
    g.add_argument("--check", type=Path, help="compare a fresh derivation with this folder")
    args = ap.parse_args(argv)

    def body() -> int:
        names = args.models or registry.available()
        if args.check is not None:
            return check(names, args.check)
        out = args.out or project.generated()
        for name in names:
            seconds = write_model(name, out)
            print(f"derive {name}: {fmt.seconds(seconds)} -> {out / name}/model.json, equations.md")
        return 0

    return cli.run("derive", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
