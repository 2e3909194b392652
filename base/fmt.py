"""What the commands print: numbers to 4 significant digits with their unit, and progress bars on long steps.

Printed output is for people: a summary line per result (``quantity(2.4222382290810813, "mm")`` is ``2.422 mm``).
Machine-readable output goes to files (metrics.json, report.json, …) or to stdout behind ``--json``; the numbers
in those files keep every digit.

A progress bar (tqdm, on stderr) accompanies every step that takes more than about two seconds. It is shown when
stderr is a terminal; :data:`PROGRESS_ENV` forces it on (``1``, as ``underact pipeline`` does for the stages it
runs when its own stderr is a terminal) or off (``0``).
"""

from __future__ import annotations

import math
import os
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import TypeVar

T = TypeVar("T")

#: Environment variable: ``1`` shows progress bars even when stderr is not a terminal, ``0`` hides them.
PROGRESS_ENV = "UNDERACT_PROGRESS"
#: Significant digits of a printed number.
DIGITS = 4


def number(value: float | int | None) -> str:
    """``value`` to :data:`DIGITS` significant digits (``nan``, ``inf`` and ``None`` as themselves)."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        return str(value)
    return f"{value:.{DIGITS}g}"


def quantity(value: float | int | None, unit: str = "") -> str:
    """``value`` to 4 significant digits followed by its unit: ``2.422 mm``, ``0.3 s``, ``12``."""
    text = number(value)
    return f"{text} {unit}" if unit and value is not None else text


def seconds(value: float) -> str:
    """A duration: ``quantity(value, "s")``."""
    return quantity(value, "s")


def progress_enabled() -> bool:
    """Whether progress bars are shown (:data:`PROGRESS_ENV`, else whether stderr is a terminal)."""
    forced = os.environ.get(PROGRESS_ENV)
    if forced in ("0", "1"):
        return forced == "1"
    return sys.stderr.isatty()


def progress(items: Iterable[T], *, desc: str, total: int | None = None, unit: str = "step") -> Iterator[T]:
    """``items``, with a tqdm progress bar on stderr named ``desc`` while they are consumed."""
    if not progress_enabled():
        yield from items
        return
    from tqdm import tqdm

    with tqdm(items, desc=desc, total=total, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True) as bar:
        yield from bar


@contextmanager
def bar(*, desc: str, total: int, unit: str = "step") -> Iterator[Callable[[int], None]]:
    """A progress bar advanced by hand: the context yields ``advance(n)``, a no-op when bars are hidden."""
    if not progress_enabled():
        yield lambda n: None
        return
    from tqdm import tqdm

    with tqdm(desc=desc, total=total, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True) as b:
        yield b.update


def exit_status(code: int) -> str:
    """A child process's return code as words: ``exited with 2``, or ``killed by SIGXFSZ: file size limit exceeded``.

    ``subprocess`` reports a child killed by signal N as the return code -N (a shell as 128 + N is not decoded:
    that is an ordinary exit status).
    """
    if code >= 0:
        return f"exited with {code}"
    try:
        sig = signal.Signals(-code)
    except ValueError:
        return f"killed by signal {-code}"
    meaning = signal.strsignal(sig) or "no description"
    return f"killed by {sig.name}: {meaning[:1].lower()}{meaning[1:]}"
