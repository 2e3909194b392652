"""``underact models``: every model the project can use, and where it is defined.

The shipped examples (``derive/models`` of the installed package) and the project's own (``<project>/models/``
and the folders of UNDERACT_MODEL_PATH, :mod:`underact.base.project`). One name a line, the file beside it; ``--json``
prints ``{name: file}`` instead; ``--names`` only the names, on one line.
"""

from __future__ import annotations

import json
import sys

from underact.base import cli


def main(argv: list[str] | None = None) -> int:
    """Print the models."""
    from underact.derive import registry

    ap = cli.parser("models", prog="underact models", description=__doc__)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--json", action="store_true", help="print {name: model file} as JSON")
    g.add_argument("--names", action="store_true", help="print the names only, space-separated")
    args = ap.parse_args(argv)

    def body() -> int:
        files = {name: str(registry.model_file(name)) for name in registry.available()}
        if args.json:
            print(json.dumps(files, indent=2, sort_keys=True))
        elif args.names:
            print(" ".join(files))
        else:
            width = max(map(len, files), default=0)
            for name, path in files.items():
                where = "shipped example" if name in registry.builtin() else path
                print(f"{name:<{width}}  {where}")
        return 0

    return cli.run("models", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
