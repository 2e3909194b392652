"""What every stage's command line does with an error: one line on stderr, a documented exit code, ``--debug``.

Every command, ``underact <command>`` (:mod:`underact.commands`) or ``python -m <stage>`` (derive, synth, codegen,
sim, sweep, firmware, bench, fmu, underact.pipeline), runs its body through :func:`run` and builds its parser with
:func:`parser`. An error is printed as exactly one line,

    error: <stage>: <cause>; <fix>

and the exit code says whose it is:

====  ============================================================================================================
0     done.
1     the stage ran and its result is not good: a ``--check`` that found differences, a simulation driver or a
      firmware image that failed, a benchmark without a model; or an internal error (a bug in underact, not in
      the input: the line says so and asks for ``--debug``).
2     refused, before anything was written: a bad model file or artefact (a domain error of a stage, JSON that does
      not parse), a bad argument, or a path that cannot be read or written (missing, read-only, a file where a
      folder is needed, a full disk).
130   interrupted (Ctrl-C); 143: terminated (SIGTERM). Every file is written atomically, so a stage stopped
      part-way leaves the previous complete file (or none), never half of one.
====  ============================================================================================================

``--debug`` prints the traceback before the line (the exit code stays the same). An exception is a
domain error when it is an :class:`~underact.base.errors.UnderactError`, the root every stage's errors subclass.
"""

from __future__ import annotations

import argparse
import errno
import json
import signal
import sys
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import NoReturn

from underact.base.errors import UnderactError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

#: Longest line quoted from a multi-line message (a compiler's or a driver's output; ``--debug`` shows all of it).
MAX_LINE = 400


class Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (``error: <stage>: <message>; see --help``) and exit code 2."""

    stage = ""

    def error(self, message: str) -> NoReturn:
        """Print one line and exit 2 (argparse prints the usage and the message on two lines)."""
        self.exit(EXIT_BAD_INPUT, f"error: {self.stage}: {one_line(message)}; see `{self.prog} --help`\n")


def parser(stage: str, **kwargs: object) -> Parser:
    """An argument parser for ``stage`` with the ``--debug`` flag."""
    ap = Parser(**kwargs)  # type: ignore[arg-type]
    ap.stage = stage
    ap.add_argument("--debug", action="store_true", help="on an error, print the traceback before the one-line "
                                                         "message")
    return ap


def one_line(text: str) -> str:
    """``text`` as one line.

    A one-line message stays as it is; of a longer one (a compiler's output), the first line and the first later line
    that names an error are kept, each cut to :data:`MAX_LINE` characters.
    """
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    if not lines:
        return "(no message)"
    if len(lines) == 1:
        return lines[0]
    later = next((ln for ln in lines[1:] if "error" in ln.lower()), lines[1])
    return f"{_cut(lines[0])} | {_cut(later)} (+{len(lines) - 1} more lines with --debug)"


def _cut(line: str) -> str:
    return line if len(line) <= MAX_LINE else line[:MAX_LINE - 3] + "..."


def is_domain_error(e: BaseException) -> bool:
    """Whether ``e`` is an input a stage refused (an :class:`~underact.base.errors.UnderactError`)."""
    return isinstance(e, UnderactError)


def os_message(e: OSError) -> str:
    """Cause and fix of a failed read or write of a path."""
    path = e.filename if e.filename is not None else "a path"
    if e.filename2 is not None:
        path = f"{path} -> {e.filename2}"
    reason = e.strerror or type(e).__name__
    if isinstance(e, PermissionError):
        return (f"no permission for {path} ({reason}); make the folder writable (chmod u+w), or choose another "
                "output folder")
    if isinstance(e, FileExistsError):
        return f"{path} is a file where a folder is needed ({reason}); remove it or give another folder"
    if isinstance(e, NotADirectoryError):
        return f"{path}: part of this path is a file, not a folder ({reason}); give a folder"
    if isinstance(e, IsADirectoryError):
        return f"{path} is a folder where a file is needed ({reason}); give the file's path"
    if isinstance(e, FileNotFoundError):
        return f"{path} does not exist ({reason}); check the path, or run the stage that writes it first"
    if e.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
        return f"cannot write {path} ({reason}); free space or raise the file-size limit (ulimit -f), then rerun"
    if e.errno == errno.EROFS:
        return f"cannot write {path} ({reason}); choose an output folder on a writable file system"
    return f"{path}: {reason}; check the path and its permissions"


def classify(e: BaseException, failures: tuple[type[BaseException], ...] = ()) -> tuple[int, str]:
    """(exit code, ``<cause>; <fix>``) of an exception that ended a stage."""
    if is_domain_error(e):
        return EXIT_BAD_INPUT, one_line(str(e))
    if isinstance(e, json.JSONDecodeError):
        return EXIT_BAD_INPUT, (f"an input file is not valid JSON ({e}); regenerate it with the stage that writes "
                                "it")
    if isinstance(e, UnicodeDecodeError):
        return EXIT_BAD_INPUT, f"an input file is not UTF-8 text ({e}); regenerate it with the stage that writes it"
    if isinstance(e, OSError):
        return EXIT_BAD_INPUT, os_message(e)
    if failures and isinstance(e, failures):
        return EXIT_FAILED, one_line(str(e))
    if isinstance(e, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "interrupted; files written so far are complete, none is half-written"
    detail = one_line(str(e)) if str(e) else "(no message)"
    return EXIT_FAILED, (f"internal error: {type(e).__name__}: {detail}; this is a bug in underact, not in your "
                         "input: run with --debug for the traceback and report it")


class Terminated(SystemExit):
    """SIGTERM arrived (raised by the handler :func:`sigterm_as_exit` installs)."""


def _terminate(signum: int, frame: FrameType | None) -> None:
    raise Terminated(EXIT_TERMINATED)


@contextmanager
def sigterm_as_exit() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` (a SystemExit, 143) in the main thread.

    So temporary files are removed and the child process ``subprocess.run`` waits for is killed on the way out; the
    default action would leave both behind.
    """
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run(stage: str, body: Callable[[], int], *, debug: bool = False,
        failures: tuple[type[BaseException], ...] = ()) -> int:
    """``body()``'s exit code; an exception becomes one line on stderr and the exit code of :func:`classify`.

    ``failures``: exception types that mean the stage ran and its result failed (exit 1, the message as it is).
    """
    with sigterm_as_exit():
        try:
            return body()
        except Terminated:
            print(f"error: {stage}: terminated (SIGTERM); files written so far are complete, none is half-written",
                  file=sys.stderr, flush=True)
            return EXIT_TERMINATED
        except (Exception, KeyboardInterrupt) as e:  # every exception is reported in one line, none is swallowed
            return report(stage, e, debug=debug, failures=failures)


def report(stage: str, e: BaseException, *, debug: bool = False,
           failures: tuple[type[BaseException], ...] = ()) -> int:
    """Print the line for ``e`` (after its traceback with ``debug``); its exit code."""
    code, message = classify(e, failures)
    if debug:
        traceback.print_exception(type(e), e, e.__traceback__, file=sys.stderr)
    print(f"error: {stage}: {message}", file=sys.stderr, flush=True)
    return code
