"""Derive (and synth) do not depend on Python's hash seed (issue 20, item 8).

Nothing re-executes itself under ``PYTHONHASHSEED=0`` any more: a fresh interpreter under another seed must write
model.json and equations.md byte for byte as committed. Two models (one with constraints and control variables, one
without) under two seeds, through both entry points (``python -m underact.derive`` and ``python -m underact derive``),
and one design. Codegen's seed test is tests/test_codegen_generated.py.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("cart_pole", "pivoted_ball_beam")  # the two fastest derivations; the second has constraints and x_c
PACKAGE = ("underact", "base", "derive", "synth", "codegen", "sim", "sweep", "firmware", "bench", "fmu", "models")


def _run(args: list[str], seed: str) -> None:
    env = {**os.environ, "PYTHONHASHSEED": seed}
    res = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=False, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]


@pytest.mark.parametrize(("seed", "entry"), [("1", ["underact.derive"]), ("12345", ["underact", "derive"])])
def test_derive_writes_the_committed_bytes_under_another_seed(seed: str, entry: list[str], tmp_path: Path) -> None:
    _run([*entry, "--out", str(tmp_path), *MODELS], seed)
    for name in MODELS:
        for f in ("model.json", "equations.md"):
            fresh, committed = tmp_path / name / f, ROOT / "generated" / name / f
            assert fresh.read_bytes() == committed.read_bytes(), f"{name}/{f} differs under PYTHONHASHSEED={seed}"


def test_synth_writes_the_committed_design_under_another_seed(tmp_path: Path) -> None:
    name = MODELS[0]
    (tmp_path / name).mkdir()
    shutil.copy2(ROOT / "generated" / name / "model.json", tmp_path / name / "model.json")
    _run(["underact.synth", "--out", str(tmp_path), name], "777")
    for f in ("design.json", "design.md"):
        assert (tmp_path / name / f).read_bytes() == (ROOT / "generated" / name / f).read_bytes(), f


def test_nothing_pins_the_hash_seed() -> None:
    """No module re-executes itself under a fixed seed (the three re-execs of issue 20 item 8 stay gone)."""
    found = [str(p.relative_to(ROOT)) for folder in PACKAGE for p in sorted((ROOT / folder).rglob("*.py"))
             if "PYTHONHASHSEED" in p.read_text(encoding="utf-8")]
    assert not found, f"these set or read PYTHONHASHSEED: {found}"
