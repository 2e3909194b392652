"""``underact fmu [--generated DIR] [--out DIR] [--role ROLE]… MODEL…``: FMI 2.0 FMUs from the generated C.

For each model, from ``<generated>/<model>/`` (model.json, design.json, c/): ``<model>_plant.fmu`` (reduced plant,
Model Exchange and Co-Simulation), ``<model>_plant_full.fmu`` (constrained models: the full plant with Baumgarte
stabilisation, both interfaces) and ``<model>_closed_loop.fmu`` (state-feedback kinds: plant and generated
controller, Co-Simulation), written to ``<out>/<model>/fmu/``. Without ``--role`` every role the model has is
built; a role it cannot have is refused. Every model is read, checked and compiled before anything is written; a
refusal is one line (``error: fmu: <cause>; <fix>``, exit 2). Exit codes: :mod:`underact.base.cli`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from underact.base import cli, project
from underact.fmu import export
from underact.fmu.spec import ROLES


def main(argv: list[str] | None = None) -> int:
    """Build the FMUs of each model."""
    ap = cli.parser("fmu", prog="underact fmu", description=__doc__)
    ap.add_argument("models", nargs="+", help="model names (folders under the artefact root)")
    ap.add_argument("--generated", type=Path, default=project.generated(),
                    help="artefact root with <model>/model.json, design.json, c/ (default <project>/generated)")
    ap.add_argument("--out", type=Path, default=project.build(),
                    help="output root: <out>/<model>/fmu/ (default <project>/build)")
    ap.add_argument("--role", action="append", choices=ROLES, default=None,
                    help="build only this FMU (repeatable; default: every role the model has)")
    args = ap.parse_args(argv)

    def body() -> int:
        plans = [export.plan(name, args.generated, roles=tuple(args.role) if args.role else None)
                 for name in args.models]  # every model checked before the first compilation
        built = [(path, export.archive(spec, c_dir)) for plan in plans for spec, c_dir, path in plan]
        export.write_all(built, args.out)
        for path, data in built:
            print(f"fmu: wrote {args.out / path} ({len(data)} bytes)")
        return 0

    return cli.run("fmu", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
