"""design.json and design.md of the swing: canonical JSON (sorted keys, 12 significant digits), no timestamps."""

from __future__ import annotations

import hashlib
import json
import math
from importlib.metadata import version
from pathlib import Path
from typing import Any

DIGITS = 12
FORMAT_VERSION = 1


def rnd(x: float) -> float:
    """A computed number at DIGITS significant digits (exact inputs are written as they are)."""
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"non-finite number {v} in the swing design")
    r = float(f"{v:.{DIGITS}g}")
    return 0.0 if r == 0.0 else r


def sources_sha256() -> str:
    """One hash over this subpackage's sources, sorted by name."""
    h = hashlib.sha256()
    for p in sorted(Path(__file__).parent.glob("*.py")):
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def generator() -> dict[str, str]:
    """Module, source hash and the versions of the packages that compute the numbers."""
    return {"module": "synth.oscillator", "sources_sha256": sources_sha256(),
            **{pkg: version(pkg) for pkg in ("mpmath", "numpy", "scipy", "sympy")}}


def dumps(doc: dict[str, Any]) -> str:
    """Canonical JSON text."""
    return json.dumps(doc, sort_keys=True, indent=1, ensure_ascii=False) + "\n"
