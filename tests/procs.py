"""Test helper: start a stage on a model that blocks, SIGTERM it, and list the processes it left behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path

#: What the model's ``model()`` does first: mark that the stage started it, then block for a minute.
_HEAD = "def model() -> MechanicalModel:\n"


def slow_model(source: str, marker: Path) -> str:
    """``source`` (a model file) with ``model()`` writing ``marker`` and then sleeping 60 s."""
    assert _HEAD in source, f"the model no longer contains {_HEAD!r}"
    return source.replace(_HEAD, f"{_HEAD}    import pathlib, time\n    pathlib.Path({str(marker)!r}).write_text('x')\n"
                                 "    time.sleep(60)\n")


def terminate_when_started(args: list[str], marker: Path, cwd: Path, env: Mapping[str, str]) -> tuple[int, str]:
    """Run ``python args``, SIGTERM it once ``marker`` exists; its exit status and stderr (killed if it hangs)."""
    p = subprocess.Popen([sys.executable, *args], cwd=cwd, env=dict(env), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not marker.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marker.exists(), f"{' '.join(args)} did not start the model"
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    return p.returncode, err


def cmdline(proc: Path) -> str:
    """The command line of the process ``proc`` (a /proc entry); "" if it ended meanwhile."""
    try:
        return (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:  # the process ended meanwhile
        return ""


def alive_with(text: str) -> list[str]:
    """The command lines of the running processes that contain ``text``, after a short grace for them to end."""
    time.sleep(0.2)
    return [c for c in map(cmdline, Path("/proc").glob("[0-9]*")) if text in c]
