"""``python -m codegen [--check] [--out DIR] MODEL…``: generated/<model>/c/ from model.json and design.json."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from codegen import emit
from codegen.errors import CodegenError

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    """Generate (or, with --check, regenerate and diff) the C sources of each model."""
    ap = argparse.ArgumentParser(prog="python -m codegen", description=__doc__)
    ap.add_argument("models", nargs="+", help="model names (folders under the artefact root)")
    ap.add_argument("--root", type=Path, default=ROOT / "generated", help="artefact root (default generated/)")
    ap.add_argument("--design", type=Path, default=None, help="design.json to use instead of <root>/<model>/")
    ap.add_argument("--out", type=Path, default=None, help="write here instead of <root>/<model>/c/")
    ap.add_argument("--check", action="store_true", help="regenerate in memory and diff against the files on disk")
    args = ap.parse_args(argv)
    status = 0
    for name in args.models:
        folder = args.root / name
        try:
            inp = emit.read_inputs(folder / "model.json", args.design or folder / "design.json", root=ROOT)
            files = emit.generate(inp)
        except CodegenError as e:
            print(f"codegen {name}: {e}", file=sys.stderr)
            return 1
        out = args.out or folder / "c"
        if args.check:
            diffs = emit.compare(files, out)
            if diffs:
                sys.stdout.write("".join(diffs))
                print(f"codegen {name}: {out} differs from a fresh generation; run `make codegen` to update it",
                      file=sys.stderr)
                status = 1
            else:
                print(f"codegen {name}: {out} is up to date")
        else:
            emit.write(files, out)
            print(f"codegen {name}: wrote {len(files)} files to {out}")
    return status


if __name__ == "__main__":
    sys.exit(main())
