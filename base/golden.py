"""Golden-directory comparison shared by every stage's ``--check`` (STYLE 8), and the atomic writes of every stage.

The regeneration contract (README "Reproducibility"): a committed artefact is up to date when a fresh run gives
the same file, where for a JSON artefact (model.json, design.json) "the same" means the same document with every
floating-point number within :data:`RTOL` of the committed one, on the scale of the vector or matrix it belongs to
(:func:`json_differences`), and everything else (keys, strings, integers, booleans, nulls, array lengths) exactly
equal. Every other file (Markdown, C) must be byte-identical. This makes the checks independent of the BLAS
kernel, CPU and core count that compute the numbers: OpenBLAS picks its kernel by CPU, and the kernels differ in
the last bits of LAPACK's results (measured: up to 5e-10 relative, most numbers within a few 1e-11). The writers
follow the same contract (:func:`unchanged`): a stage whose fresh JSON equals the committed file within it leaves
the file as it is, so the hashes recorded from it, and every generated C file, stay the same on any machine.
"""

from __future__ import annotations

import contextlib
import difflib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

#: Relative tolerance of the contract for floating-point numbers in JSON artefacts: 1e-8, twenty times the largest
#: kernel noise measured (5e-10, in energy rates an adaptive integrator measures) and a hundredth of a change in
#: the sixth digit.
RTOL = 1e-8

#: Words that mark a key as a diagnostic of disagreement (a residual, an error, the difference of two computations):
#: its value is the size of rounding noise, not a result, and is compared on the scale of 1 (see json_differences).
DIAGNOSTIC_WORDS = ("diff", "residual", "error")

#: How many differences a failed check prints for one file.
SHOWN = 20


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _leaves(v: Any) -> Iterator[Any]:
    if isinstance(v, list):
        for e in v:
            yield from _leaves(e)
    else:
        yield v


def _numeric_array(v: Any) -> bool:
    """A non-empty list whose leaves (through nested lists) are all numbers: a vector, a matrix or pairs."""
    return isinstance(v, list) and bool(v) and all(_is_number(x) for x in _leaves(v))


def _scale(*arrays: Any) -> float:
    return max((abs(float(x)) for a in arrays for x in _leaves(a)), default=0.0)


def _compare(old: Any, new: Any, path: str, scale: float, out: list[str]) -> None:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(old.keys() | new.keys()):
            where = f"{path}.{k}" if path else str(k)
            if k not in new:
                out.append(f"{where}: removed")
            elif k not in old:
                out.append(f"{where}: added")
            else:
                diagnostic = any(w in str(k).lower() for w in DIAGNOSTIC_WORDS)
                _compare(old[k], new[k], where, 1.0 if diagnostic else 0.0, out)
        return
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            out.append(f"{path}: {len(old)} entries, now {len(new)}")
            return
        if _numeric_array(old) and _numeric_array(new):
            scale = max(scale, _scale(old, new))
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            _compare(a, b, f"{path}[{i}]", scale, out)
        return
    if isinstance(old, float) and isinstance(new, float):
        if math.isfinite(old) and math.isfinite(new):
            size = max(abs(old), abs(new), scale)
            if abs(old - new) > RTOL * size:
                rel = abs(old - new) / size
                out.append(f"{path}: {old!r} -> {new!r} (relative difference {rel:.3g} > {RTOL:g})")
            return
    if type(old) is not type(new) or old != new:
        out.append(f"{path}: {json.dumps(old)[:80]} -> {json.dumps(new)[:80]}")


def json_differences(old_text: str, new_text: str) -> list[str]:
    """The differences between two JSON documents under the contract (empty when they agree), one line each.

    Two floats agree when ``|a - b| <= RTOL * max(|a|, |b|, s)``, ``s`` the largest magnitude in the vector or matrix
    they belong to (0 for a number that is not in an array): LAPACK's error in an entry is relative to the array it
    computes, not to the entry. A number under a key naming a disagreement (:data:`DIAGNOSTIC_WORDS`: residuals,
    errors, the difference of two computations, such as a 1e-16 residual or the relative difference of two gains)
    is rounding noise whose own digits mean nothing, so ``s`` is at least 1 there: such a diagnostic may move within
    the tolerance, not grow beyond it. Everything that is not a float must be equal, and of the same JSON type.
    """
    try:
        old, new = json.loads(old_text), json.loads(new_text)
    except (json.JSONDecodeError, RecursionError) as e:
        return [f"not comparable as JSON ({type(e).__name__}: {e})"]
    out: list[str] = []
    _compare(old, new, "", 0.0, out)
    return out


def differences(path: Path, old_text: str, new_text: str) -> list[str]:
    """Why ``new_text`` is not the same artefact as ``old_text`` under the contract (empty when it is)."""
    if old_text == new_text:
        return []
    if path.suffix == ".json":
        return json_differences(old_text, new_text)
    return ["the text differs"]


def unchanged(path: Path, text: str) -> bool:
    """True when ``path`` exists and holds the same artefact as ``text`` under the contract: then it is not written."""
    try:
        old = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    return not differences(path, old, text)


def write_all_changed(files: Mapping[Path, str]) -> list[Path]:
    """:func:`write_all_atomic` of the files that are not :func:`unchanged`; the paths written."""
    changed = {path: text for path, text in files.items() if not unchanged(path, text)}
    write_all_atomic(changed)
    return sorted(changed)


def diff_against(committed: Path, regenerated: Path, relpaths: list[str], *, command: str) -> int:
    """Print what differs, under the contract, for each file of ``relpaths``; 1 when any does, else 0.

    A JSON file is reported by its differing entries (key path, committed and fresh value), any other file by a
    unified diff.
    """
    bad = 0
    for rel in relpaths:
        new = (regenerated / rel).read_text(encoding="utf-8")
        old_path = committed / rel
        if not old_path.exists():
            bad += 1
            print(f"{old_path}: missing (a fresh run writes it)")
            continue
        old = old_path.read_text(encoding="utf-8")
        found = differences(old_path, old, new)
        if not found:
            continue
        bad += 1
        if old_path.suffix == ".json":
            more = f" (and {len(found) - SHOWN} more)" if len(found) > SHOWN else ""
            print(f"{old_path}: {len(found)} difference(s) beyond the contract{more}:")
            print("\n".join(f"  {line}" for line in found[:SHOWN]))
        else:
            diff = difflib.unified_diff(old.splitlines(), new.splitlines(), str(old_path), f"regenerated/{rel}",
                                        lineterm="", n=1)
            print("\n".join(list(diff)[:40]))
    if bad:
        print(f"\n{bad} generated file(s) differ from a fresh run (JSON numbers are compared within a relative "
              f"{RTOL:g}, everything else exactly). If the change is intended, update them with `{command}` and "
              "commit generated/.")
    return 1 if bad else 0


def check_regenerated(names: list[str], committed: Path, write: Callable[[str, Path], object], files: tuple[str, ...],
                      *, command: str) -> int:
    """``write(name, folder)`` for each of ``names`` into a temporary folder, then :func:`diff_against` ``committed``.

    The check of a stage (``underact derive --check``, ``underact synth --check``): 0 when each model's ``files``
    regenerate the same under the contract.
    """
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            write(name, Path(tmp))
        rel = [f"{name}/{f}" for name in names for f in files]
        return diff_against(committed, Path(tmp), rel, command=command)


def _mode() -> int:
    """The permission bits of a new file under the process's umask (``mkstemp`` alone gives 0600).

    Read from /proc where it can be (setting the umask to read it is not thread-safe), else set and restored.
    """
    try:
        for line in Path("/proc/self/status").read_text(encoding="ascii").splitlines():
            if line.startswith("Umask:"):
                return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _named(e: OSError, path: Path) -> OSError:
    """``e`` naming the file being written (the error of a temporary file names the temporary file, or none)."""
    return type(e)(e.errno, e.strerror, str(path)) if e.errno is not None else e


def _stage(path: Path, text: str | bytes, mode: int) -> Path:
    """``text`` (UTF-8 text, or bytes as they are) in a temporary file beside ``path``, fsynced; its path."""
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as e:
        raise _named(e, path) from e
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(text.encode("utf-8") if isinstance(text, str) else text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, OSError):
            raise _named(e, path) from e
        raise
    return Path(tmp)


def _fsync_dir(folder: Path) -> None:
    """Make the renames in ``folder`` durable (best effort: some file systems cannot open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, fsync and a rename: never half a file.

    The folder must exist. An interrupted write (a signal, a full disk, ``ulimit -f``) leaves the previous file.
    """
    write_all_atomic({path: text})


def write_all_atomic(files: Mapping[Path, str | bytes]) -> None:
    """Write several files (text or bytes) atomically: each is staged (written, fsynced) before the first is replaced.

    A failure while staging (a read-only folder, a full disk) leaves every target as it was and no temporary file.
    """
    mode = _mode()
    staged: list[tuple[Path, Path]] = []
    try:
        for path, text in files.items():
            staged.append((_stage(path, text, mode), path))
        for tmp, path in staged:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    for folder in sorted({path.parent for path in files}):
        _fsync_dir(folder)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``, for a writer that wants a name (a figure, an animation); renamed on success.

    The temporary file has ``path``'s suffix (writers choose the format by it); on success it is fsynced and
    renamed over ``path``, on any failure removed: a reader never sees half a figure. The folder must exist.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    staged = Path(tmp)
    try:
        yield staged
        with open(staged, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(staged, _mode())
        os.replace(staged, path)
    except BaseException:
        staged.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def save_figure(fig: object, path: Path, **kwargs: object) -> None:
    """``fig.savefig(path, **kwargs)`` through :func:`atomic_path`."""
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, **kwargs)  # type: ignore[attr-defined]
