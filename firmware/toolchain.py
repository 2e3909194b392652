"""The cross toolchain and the emulator: presence, installation, compile and link, sizes, static stack use.

Target (DESIGN.md, firmware): Cortex-M4F, ``-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard``, newlib
with ``--specs=rdimon.specs`` (printf, file I/O and exit over semihosting), the project's own startup and linker
script (``-nostartfiles``), run by ``qemu-system-arm -M mps2-an386``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from underact.codegen.build import FLOAT_STRICT, STRICT
from underact.codegen.errors import CodegenError, CompileError

CC = "arm-none-eabi-gcc"
SIZE = "arm-none-eabi-size"
QEMU = "qemu-system-arm"
#: Debian packages of the tools, in install order.
PACKAGES = ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm")
CPU_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
#: The warnings every controller source must pass on the target, float32 and double builds alike.
CTRL_WARN = (*STRICT, *FLOAT_STRICT)
OPT = ("-O2", "-ffunction-sections", "-fdata-sections")
LINK = ("--specs=rdimon.specs", "-nostartfiles", "-Wl,--gc-sections")


class ToolchainMissing(CodegenError):
    """The cross compiler, newlib or QEMU is absent (and could not be installed)."""


def firmware_file(name: str) -> Path:
    """A C or linker file shipped in ``firmware``."""
    return Path(str(resources.files("underact.firmware").joinpath(name)))


def missing_tools() -> list[str]:
    """The tools (compiler, size, QEMU, newlib's rdimon) that are not installed; empty when all are."""
    missing = [t for t in (CC, SIZE, QEMU) if shutil.which(t) is None]
    if CC not in missing:
        lib = subprocess.run([CC, *CPU_FLAGS, "-print-file-name=librdimon.a"], capture_output=True, text=True,
                             check=True).stdout.strip()
        if not os.path.isabs(lib):
            missing.append("librdimon.a (libnewlib-arm-none-eabi)")
    return missing


def ensure_installed(*, install: bool) -> None:
    """Raise :class:`ToolchainMissing` unless the tools are there; with ``install``, apt-get them first (root)."""
    missing = missing_tools()
    if not missing:
        return
    if install and shutil.which("apt-get") is not None and os.geteuid() == 0:
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        try:
            subprocess.run(["apt-get", "update", "-q"], check=True, capture_output=True, text=True, env=env)
            subprocess.run(["apt-get", "install", "-y", "-q", *PACKAGES], check=True, capture_output=True,
                           text=True, env=env)
        except subprocess.CalledProcessError as e:
            raise ToolchainMissing(f"missing {', '.join(missing)}, and `{' '.join(e.cmd)}` failed:\n"
                                   f"{e.stderr}") from e
        missing = missing_tools()
        if not missing:
            return
    raise ToolchainMissing(f"missing {', '.join(missing)}; install them with `apt-get install -y "
                           f"{' '.join(PACKAGES)}` (as root), or run `underact firmware`, which does")


def _run(cmd: list[str], what: str, *, cwd: Path) -> None:
    try:
        subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=cwd)
    except subprocess.CalledProcessError as e:
        raise CompileError(f"{what}: {' '.join(cmd)} failed:\n{e.stdout}{e.stderr}") from e


@dataclass(frozen=True)
class Unit:
    """One C source of an image and how to compile it."""

    source: Path
    warn: tuple[str, ...] = STRICT
    stack_usage: bool = False


def build_image(units: list[Unit], out: Path, *, defines: tuple[str, ...], include: tuple[Path, ...]) -> Path:
    """Compile ``units`` for the target into ``out.parent`` (objects, .su, .ci) and link ``out`` (an ELF)."""
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    objs = []
    for u in units:
        obj = out.parent / f"{u.source.stem}.o"
        extra = ["-fstack-usage", "-fcallgraph-info=su"] if u.stack_usage else []
        _run([CC, *CPU_FLAGS, *u.warn, *OPT, *defines, *(f"-I{p.resolve()}" for p in include), *extra,
              "-c", str(u.source.resolve()), "-o", str(obj)], f"compiling {u.source.name} for the Cortex-M4F",
             cwd=out.parent)
        objs.append(str(obj))
    _run([CC, *CPU_FLAGS, *LINK, "-T", str(firmware_file("link.ld")), *objs, "-lm",
          f"-Wl,-Map={out.with_suffix('.map')}", "-o", str(out)], f"linking {out.name}", cwd=out.parent)
    return out


def sizes(elf: Path) -> tuple[int, int]:
    """(flash, RAM) bytes of an image by ``arm-none-eabi-size``.

    Flash = text + data (the vector table, code, constants and .data's initial image), RAM = data + bss (static
    RAM; heap and stack come on top).
    """
    out = subprocess.run([SIZE, "-B", str(elf)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(v) for v in out.splitlines()[1].split()[:3])
    return text + data, data + bss


_NODE = re.compile(r'node:\s*\{\s*title:\s*"([^"]+)"\s*label:\s*"([^"]*)"')
_EDGE = re.compile(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"')
_STACK = re.compile(r"(\d+) bytes \((static|dynamic|bounded)")


@dataclass(frozen=True)
class StackUse:
    """Worst-case stack of one function from GCC's -fstack-usage / -fcallgraph-info=su output."""

    function: str
    bytes: int
    path: tuple[str, ...]
    external: tuple[str, ...]  # callees without stack data (newlib, libgcc): not included in ``bytes``


def static_stack(ci_files: list[Path], root: str) -> StackUse:
    """The deepest call chain from ``root`` over the .ci call graphs: sum of the frames (.su figures) on it.

    Callees compiled elsewhere (libm's sinf, libgcc's soft-double helpers) have no figures and are listed in
    ``external``; a recursive or dynamic frame raises.
    """
    frames: dict[str, int] = {}
    calls: dict[str, list[str]] = {}
    for ci in ci_files:
        text = ci.read_text(encoding="utf-8")
        for title, label in _NODE.findall(text):
            name = title.split(":")[-1]
            m = _STACK.search(label)
            if m:
                if m.group(2) == "dynamic":
                    raise CodegenError(f"{name} has a dynamic stack frame ({label}); no static bound exists")
                frames[name] = int(m.group(1))
        for src, dst in _EDGE.findall(text):
            calls.setdefault(src.split(":")[-1], []).append(dst.split(":")[-1])
    if root not in frames:
        raise CodegenError(f"no stack figure for {root} in {', '.join(p.name for p in ci_files)}")
    external: set[str] = set()

    def deepest(fn: str, seen: tuple[str, ...]) -> tuple[int, tuple[str, ...]]:
        if fn in seen:
            raise CodegenError(f"recursion {' -> '.join((*seen, fn))}: no static stack bound")
        if fn not in frames:
            external.add(fn)
            return 0, ()
        best: tuple[int, tuple[str, ...]] = (0, ())
        for callee in calls.get(fn, []):
            best = max(best, deepest(callee, (*seen, fn)))
        return frames[fn] + best[0], (fn, *best[1])

    total, path = deepest(root, ())
    return StackUse(root, total, path, tuple(sorted(external)))


def version(tool: str) -> str:
    """First line of ``tool --version``."""
    return subprocess.run([tool, "--version"], capture_output=True, text=True, check=True).stdout.splitlines()[0]
