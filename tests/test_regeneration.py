"""Layer 4: every committed artefact regenerates byte for byte from the committed sources."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("model", ["ball_beam", "swing"])
def test_derive_regenerates_byte_identically(model: str) -> None:
    r = subprocess.run([sys.executable, "-m", "derive", "--check", "generated", model], cwd=ROOT,
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, (
        f"generated/{model}/ is stale or not reproducible; run `make derive` and commit generated/.\n{r.stdout}"
        f"{r.stderr}")
