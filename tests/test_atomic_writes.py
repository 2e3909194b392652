"""Figures and other named-file writers go through derive.golden.atomic_path: never half a file, no temporaries."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from underact.base import golden  # noqa: E402


def test_a_figure_is_written_whole_and_leaves_no_temporary(tmp_path: Path) -> None:
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = tmp_path / "f.png"
    golden.save_figure(fig, path, dpi=50)
    plt.close(fig)
    assert path.read_bytes().startswith(b"\x89PNG")
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]


def test_a_failed_write_keeps_the_previous_file(tmp_path: Path) -> None:
    path = tmp_path / "f.png"
    path.write_bytes(b"previous")

    class Boom(RuntimeError):
        pass

    with pytest.raises(Boom), golden.atomic_path(path) as tmp:
        tmp.write_bytes(b"half")
        raise Boom
    assert path.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]


def test_the_temporary_has_the_suffix_writers_choose_the_format_by(tmp_path: Path) -> None:
    with golden.atomic_path(tmp_path / "anim.gif") as tmp:
        assert tmp.suffix == ".gif" and tmp.parent == tmp_path
        tmp.write_bytes(b"GIF89a")
    assert (tmp_path / "anim.gif").read_bytes() == b"GIF89a"


def test_bytes_are_written_as_they_are_under_the_umask(tmp_path: Path) -> None:
    data = bytes(range(256)) + b"\r\n\0"
    golden.write_all_atomic({tmp_path / "a.fmu": data, tmp_path / "b.txt": "ä\r\n"})
    assert (tmp_path / "a.fmu").read_bytes() == data
    assert (tmp_path / "b.txt").read_bytes() == "ä\r\n".encode()
    mask = os.umask(0o022)
    os.umask(mask)
    assert (tmp_path / "a.fmu").stat().st_mode & 0o777 == 0o666 & ~mask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.fmu", "b.txt"]
