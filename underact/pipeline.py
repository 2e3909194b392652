"""``underact pipeline MODEL…``: derive → synth → codegen → build → sim → firmware for each model.

Each stage is the stage's own command (``underact derive``, ``underact synth``, …), run in a child process on the
project's ``generated/`` and ``build/<model>/`` (:mod:`underact.base.project`); the seconds of each stage are printed
and written to ``build/<model>/pipeline.json``. The build compiles the generated C with gcc and clang, double and
float, ``-std=c99 -Wall -Wextra -Wpedantic -Werror`` (:mod:`underact.build`). The firmware stage runs when the
Cortex-M cross toolchain and QEMU are installed (``underact firmware`` installs them, as root, with apt-get);
otherwise it says that it skipped and why. A stage's progress bars and output are passed on as they come. A stage
that fails stops the pipeline, with the stage's own one-line error as the pipeline's one line
(``error: pipeline: <model>: <stage>: <cause>; <fix>``) and the stage's exit code (:mod:`underact.base.cli`).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from underact import build as c_build
from underact.base import cli, fmt, golden, project


class StageFailed(Exception):
    """A stage's command exited non-zero: its own one-line error and its exit code."""

    def __init__(self, stage: str, line: str, code: int) -> None:
        super().__init__(line)
        self.stage = stage
        self.line = line
        self.code = code


def _segments(data: bytes) -> tuple[list[bytes], bytes]:
    """Complete segments of ``data`` (each ends in a newline, or a carriage return as progress bars write); the rest."""
    out = []
    start = 0
    for i, byte in enumerate(data):
        if byte in (0x0A, 0x0D):
            out.append(data[start:i + 1])
            start = i + 1
    return out, data[start:]


def _run(stage: str, cmd: list[str]) -> None:
    """Run a stage's command; its stderr is passed on as it comes, except its error lines.

    The last error line of a stage that fails is what :class:`StageFailed` carries; a stage that succeeds has its error
    lines, if any, passed on at the end.
    """
    env = {**os.environ, project.ENV: str(project.root())}
    if fmt.progress_enabled():
        env[fmt.PROGRESS_ENV] = "1"  # the child writes to a pipe, and its bars are shown here
    held: list[str] = []

    def forward(segment: bytes) -> None:
        text = segment.decode(errors="replace")
        if text.startswith("error: "):
            held.append(text.rstrip("\r\n"))
        else:
            sys.stderr.write(text)
            sys.stderr.flush()

    with subprocess.Popen(cmd, cwd=project.root(), env=env, stderr=subprocess.PIPE) as proc:
        try:
            fd = proc.stderr.fileno() if proc.stderr is not None else -1
            rest = b""
            while chunk := os.read(fd, 65536):
                done, rest = _segments(rest + chunk)
                for segment in done:
                    forward(segment)
            if rest:
                forward(rest)
            code = proc.wait()
        except BaseException:  # Ctrl-C, SIGTERM (cli.Terminated): the stage is ended too, and ends its own children
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
    if code == 0:
        sys.stderr.write("".join(f"{ln}\n" for ln in held))
        return
    prefix = f"error: {stage}: "
    line = held[-1][len(prefix):] if held and held[-1].startswith(prefix) else \
        (held[-1][len("error: "):] if held else f"`{' '.join(cmd[2:])}` {fmt.exit_status(code)}")
    raise StageFailed(stage, line, code if code > 0 else 128 - code)  # a negative code: killed by that signal


def firmware_missing() -> str | None:
    """Why the firmware stage cannot run here, or None."""
    missing = [t for t in ("arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(t) is None]
    return (f"{', '.join(missing)} not installed (`underact firmware` installs them with apt-get, as root)"
            if missing else None)


def pipeline(name: str, *, firmware: bool = True, generated: Path | None = None, build: Path | None = None,
             figures: bool = True, debug: bool = False) -> dict[str, float | str]:
    """Every stage for one model; seconds per stage (or the reason a stage was skipped).

    ``generated`` and ``build`` default to the project's (:mod:`underact.base.project`). A stage that fails raises
    :class:`StageFailed` with its one-line error; ``debug`` passes ``--debug`` to each.
    """
    generated = (generated or project.generated()).resolve()
    build = (build or project.build()).resolve()
    cli_cmd = [sys.executable, "-m", "underact"]
    g, b = str(generated), str(build / name)
    dbg = ["--debug"] if debug else []
    stages: list[tuple[str, object]] = [
        ("derive", [*cli_cmd, "derive", *dbg, "--out", g, name]),
        ("synth", [*cli_cmd, "synth", *dbg, "--out", g, name]),
        ("codegen", [*cli_cmd, "codegen", *dbg, "--root", g, name]),
        ("build", lambda: c_build.build_model(name, generated=generated, build=build, builds=c_build.configs())),
        ("sim", [*cli_cmd, "sim", *dbg, "--generated", g, "--out", b, name] + ([] if figures else ["--no-figures"])),
    ]
    if firmware:
        stages.append(("firmware", [*cli_cmd, "firmware", *dbg, "--generated", g, "--out", str(build / "firmware"),
                                    name]))
    times: dict[str, float | str] = {}
    for stage, action in stages:
        if stage == "firmware":
            why = firmware_missing()
            if why is not None:
                times[stage] = f"skipped: {why}"
                print(f"{name}: firmware skipped: {why}", flush=True)
                continue
        t0 = time.perf_counter()
        if callable(action):
            try:
                action()
            except Exception as e:  # the build stage runs here: its error is reported as the stage's
                code, line = cli.classify(e)
                raise StageFailed(stage, line, code) from e
        else:
            _run(stage, action)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - t0
        times[stage] = round(elapsed, 2)
        print(f"{name}: {stage} {fmt.seconds(elapsed)}", flush=True)
    total = sum(v for v in times.values() if isinstance(v, float))
    times["total"] = round(total, 2)
    return times


def main(argv: list[str] | None = None) -> int:
    """Run the pipeline for each model; a table of the stages' seconds."""
    from underact.derive import registry

    ap = cli.parser("pipeline", prog="underact pipeline", description=__doc__)
    ap.add_argument("models", nargs="*", help=f"models (default: all of {', '.join(registry.available())})")
    ap.add_argument("--no-firmware", action="store_true", help="stop after sim")
    ap.add_argument("--no-figures", action="store_true", help="sim writes metrics and CSV only")
    ap.add_argument("--generated", type=Path, default=None, help="artefact root (default: the project's generated/)")
    ap.add_argument("--build", type=Path, default=None, help="build root (default: the project's build/)")
    args = ap.parse_args(argv)
    names = args.models or registry.available()
    unknown = [n for n in names if n not in registry.available()]
    if unknown:
        print(f"error: pipeline: no model {', '.join(unknown)} under derive/models/, {project.models_dir()}/ or "
              f"UNDERACT_MODEL_PATH (available: {', '.join(registry.available())}); write "
              f"{project.models_dir()}/<name>.py with a function model()", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    generated = (args.generated or project.generated()).resolve()
    build = (args.build or project.build()).resolve()

    def body() -> int:
        table = {}
        for name in names:
            try:
                table[name] = pipeline(name, firmware=not args.no_firmware, generated=generated, build=build,
                                       figures=not args.no_figures, debug=args.debug)
            except StageFailed as e:
                print(f"error: pipeline: {name}: {e.stage}: {e.line}", file=sys.stderr, flush=True)
                return e.code
            out = build / name
            out.mkdir(parents=True, exist_ok=True)
            golden.write_atomic(out / "pipeline.json", json.dumps(table[name], indent=2, sort_keys=True) + "\n")
        stages = ("derive", "synth", "codegen", "build", "sim", "firmware", "total")
        print("\n| model | " + " | ".join(f"{s} s" for s in stages) + " |")
        print("|---|" + "---|" * len(stages))
        for name, t in table.items():
            print(f"| {name} | " + " | ".join(fmt.number(v) if isinstance(v := t.get(s, "-"), float) else str(v)
                                               for s in stages) + " |")
        return 0

    return cli.run("pipeline", body, debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
