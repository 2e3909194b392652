"""Running an image under ``qemu-system-arm -M mps2-an386`` with semihosting (printf, files, argv, exit)."""

from __future__ import annotations

import subprocess
from pathlib import Path

from underact.codegen.errors import CodegenError
from underact.firmware.toolchain import QEMU

MACHINE = "mps2-an386"


class TargetRunError(CodegenError):
    """An image exited with a failure status, faulted (status 1) or ran past its time limit."""


def run(elf: Path, args: list[str], *, cwd: Path, icount: bool = False, timeout: float = 300.0,
        ok_status: tuple[int, ...] = (0,)) -> str:
    """Run ``elf`` with ``args`` as its argv[1:] (semihosting SYS_GET_CMDLINE); its stdout.

    Files the image opens are host paths relative to ``cwd``. ``icount`` runs with ``-icount shift=0``: virtual
    time advances a fixed amount per executed instruction, which the replay harness's SysTick reads turn into
    instruction counts. An argument must not contain a space or a comma (the command line is split at spaces,
    and QEMU's option parser would split at the comma). An exit status outside ``ok_status`` raises
    :class:`TargetRunError` (1 is always a failure: a fault ends the run that way).
    """
    bad = [a for a in args if " " in a or "," in a]
    if bad:
        raise CodegenError(f"target arguments may not contain spaces or commas: {bad}")
    sh = ",".join(["enable=on", "target=native", *(f"arg={a}" for a in [elf.name, *args])])
    cmd = [QEMU, "-M", MACHINE, "-nographic", "-monitor", "none", "-serial", "none", "-semihosting-config", sh,
           "-kernel", str(elf.resolve())]
    if icount:
        cmd += ["-icount", "shift=0,align=off,sleep=off"]
    try:
        return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=True).stdout
    except subprocess.TimeoutExpired as e:
        raise TargetRunError(f"{elf.name} ran longer than {timeout:.0f} s under QEMU: {' '.join(cmd)}") from e
    except subprocess.CalledProcessError as e:
        if e.returncode in ok_status and e.returncode != 1:
            return str(e.stdout)
        raise TargetRunError(f"{elf.name} exited with status {e.returncode} under QEMU ({' '.join(cmd)}):\n"
                             f"{e.stdout}{e.stderr}") from e
