"""``underact codegen [--check] [--out DIR] MODEL…``: generated/<model>/c/ from model.json and design.json.

Default artefact root: the project's ``generated/`` (:mod:`underact.base.project`).

Every model's artefacts are read and checked and its files generated before anything is written; a refusal is one
line (``error: codegen: <cause>; <fix>``, exit 2), ``--debug`` shows the traceback. ``--check`` exits 1 when a
folder differs from a fresh generation. Exit codes: :mod:`underact.base.cli`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from underact.base import cli, project
from underact.codegen import emit


def main(argv: list[str] | None = None) -> int:
    """Generate (or, with --check, regenerate and diff) the C sources of each model."""
    ap = cli.parser("codegen", prog="underact codegen", description=__doc__)
    ap.add_argument("models", nargs="+", help="model names (folders under the artefact root)")
    ap.add_argument("--root", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--design", type=Path, default=None, help="design.json to use instead of <root>/<model>/")
    ap.add_argument("--out", type=Path, default=None, help="write here instead of <root>/<model>/c/")
    ap.add_argument("--check", action="store_true", help="regenerate in memory and diff against the files on disk")
    args = ap.parse_args(argv)
    if args.out is not None and len(args.models) > 1:
        ap.error("--out takes one model")

    root = args.root or project.generated()

    def body() -> int:
        generated: list[tuple[str, dict[str, str], Path]] = []
        for name in args.models:  # all of them read, checked and generated before the first is written
            folder = root / name
            inp = emit.read_inputs(folder / "model.json", args.design or folder / "design.json",
                                   root=project.root())
            generated.append((name, emit.generate(inp), args.out or folder / "c"))
        status = 0
        for name, files, out in generated:
            if args.check:
                diffs = emit.compare(files, out)
                if diffs:
                    sys.stdout.write("".join(diffs))
                    print(f"codegen {name}: {out} differs from a fresh generation; run `underact codegen {name}` to "
                          "update it", file=sys.stderr)
                    status = 1
                else:
                    print(f"codegen {name}: {out} is up to date")
            else:
                emit.write(files, out)
                print(f"codegen {name}: wrote {len(files)} files to {out}")
        return status

    return cli.run("codegen", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
