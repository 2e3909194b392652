"""``underact firmware [MODEL…]``: build the firmware images, run them under QEMU against the host, report.

Default: every model with generated C (``generated/<model>/c``, :func:`underact.firmware.targets.discover`). Per model:
record the first scenario on the host, replay it through every law's images (float32 and double), derive the
error bounds (:mod:`underact.firmware.bounds`), and run the closed loop on the target. A model whose kind has no
recording recipe yet, or whose artefacts cannot give a target, is reported as skipped, with the reason; one
that fails (a compile error, a run under QEMU that faults) as failed, with the others' results beside it.
Installs the cross toolchain and QEMU with apt-get when they are absent (unless ``--no-install``); writes the
images and ``report.json`` to the project's ``build/firmware/`` (:mod:`underact.base.project`) and prints the report.
Exits non-zero when an image or a closed loop disagrees with the host beyond the tolerances of
:mod:`underact.firmware.report`, a model fails, or a model named on the command line is skipped.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from underact.base import cli, fmt, project
from underact.codegen.errors import CodegenError
from underact.codegen.spec import spec_of
from underact.firmware import closed_loop, harness, kinds, recording, report, targets, toolchain

LAW_SETS = ("all", "primary")


def run_model(fw: targets.ModelFirmware, out: Path, *, laws: str = "all",
              precisions: tuple[str, ...] = targets.PRECISIONS,
              with_closed_loop: bool = True) -> tuple[dict[str, Any], dict[str, Any]]:
    """One model: its images' report entries and its own entry (design, recordings, bounds, closed loop)."""
    rc = kinds.recipe(fw.kind)
    work = out / "work" / fw.name
    chosen = [t for t in fw.targets if laws == "all" or t.law_name == rc.primary_law]
    images: dict[str, Any] = {}
    per_law: dict[str, Any] = {}
    entry = targets.describe(fw) | {"scenario": spec_of(fw.model).scenarios[0].name, "per_law": per_law}
    driver = recording.host_driver(fw, work)
    for t in fmt.progress(chosen, desc=f"firmware {fw.name}", unit="law"):
        rec = recording.record(fw, t, work / t.name, driver=driver)
        elfs = harness.build_replay_images(t, out, work / t.name, precisions)
        rp = harness.replay(t, elfs, rec, work / t.name)
        for r in rp.results:
            images[r.image] = report.image_entry(elfs[r.image], r, rp)
        per_law[t.law_name] = {"records": rp.records, "host_status": rec.status,
                                        "truncated_at_s": rp.truncated_at_s, "bound": rp.bound.as_dict(),
                                        "images": sorted(r.image for r in rp.results)}
    if with_closed_loop and rc.closed_loop:
        entry["closed_loop"] = report.closed_loop_entry(closed_loop.run(fw, out, work, driver=driver))
        # The laws the design adds (lq_servo's 46+FF) run on the target too.
        base = {n for n, _ in targets.laws_of(fw.kind)}
        more = [t.law_name for t in chosen if t.law_name not in base]
        if more:
            entry["closed_loop_laws"] = {law: report.closed_loop_entry(closed_loop.run(fw, out, work, driver=driver,
                                                                                       law=law)) for law in more}
    return images, entry


def run_all(out: Path, *, generated: Path | None = None, models: list[str] | None = None,
            laws: str = "all", precisions: tuple[str, ...] = targets.PRECISIONS, with_closed_loop: bool = True,
            jobs: int = 1) -> dict[str, Any]:
    """Every requested model (default: all with generated C), ``jobs`` models at a time; the report document.

    ``generated``: the artefact root (default: the project's ``generated/``).
    """
    generated = generated or project.generated()
    names = models if models else targets.discover(generated)
    loaded: dict[str, targets.ModelFirmware] = {}
    skipped: dict[str, str] = {}
    for name in names:
        try:
            kinds.recipe(targets.kind_of(name, generated))  # a kind without a recipe: skipped, and why
            loaded[name] = targets.load(name, generated)
        except targets.NoFirmware as e:
            skipped[name] = str(e)

    def one(fw: targets.ModelFirmware) -> tuple[dict[str, Any], dict[str, Any]]:
        try:
            return run_model(fw, out, laws=laws, precisions=precisions, with_closed_loop=with_closed_loop)
        except CodegenError as e:  # one model's failure is reported with the others' results
            return {}, targets.describe(fw) | {"failed": str(e)}

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        results = dict(zip(loaded, pool.map(one, loaded.values()), strict=True))
    images: dict[str, Any] = {}
    entries: dict[str, Any] = {name: {"skipped": why} for name, why in skipped.items()}
    for name, (imgs, entry) in results.items():
        images |= imgs
        entries[name] = entry
    return {"images": images, "models": entries, "skipped": skipped, "methods": report.METHODS,
            "target": {"cpu_flags": list(toolchain.CPU_FLAGS), "machine": "qemu-system-arm -M mps2-an386",
                       "compiler": toolchain.version(toolchain.CC), "qemu": toolchain.version(toolchain.QEMU)}}


def main(argv: list[str] | None = None) -> int:
    """Build, run, report.

    Bad artefacts, a missing tool or a path that cannot be written: one line, exit 2; an image or closed loop that
    disagrees with the host, a failed model, a named model skipped: exit 1 (:mod:`underact.base.cli`).
    """
    ap = cli.parser("firmware", prog="underact firmware", description=__doc__,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="*", help="models (default: every model with generated C)")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--out", type=Path, default=None, help="default: the project's build/firmware/")
    ap.add_argument("--laws", choices=LAW_SETS, default="all", help="every law of the kind, or its primary one")
    ap.add_argument("--precision", choices=targets.PRECISIONS, action="append", default=None,
                    help="image precision (repeatable; default both)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="models at a time (default: CPUs)")
    ap.add_argument("--no-install", action="store_true", help="fail instead of apt-get installing missing tools")
    ap.add_argument("--no-closed-loop", action="store_true", help="replay only")
    args = ap.parse_args(argv)
    args.out = args.out or project.build() / "firmware"

    def body() -> int:
        t0 = time.perf_counter()
        toolchain.ensure_installed(install=not args.no_install)
        doc = run_all(args.out, generated=args.generated, models=args.models, laws=args.laws,
                      precisions=tuple(args.precision or targets.PRECISIONS),
                      with_closed_loop=not args.no_closed_loop, jobs=args.jobs)
        report.write(doc, args.out / "report.json")
        print(report.table(doc))
        bad = report.check(doc)
        bad += [f"{m}: skipped: {why}" for m, why in doc["skipped"].items() if m in args.models]
        for b in bad:
            print(f"firmware: {b}", file=sys.stderr)
        print(f"firmware: {len(doc['images'])} images, {len(doc['skipped'])} models skipped, report in "
              f"{args.out / 'report.json'} ({fmt.seconds(time.perf_counter() - t0)})")
        return 1 if bad else 0

    return cli.run("firmware", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
