"""Reading an artefact's bytes: its SHA-256, and its JSON document read strictly (model.json and design.json alike)."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from underact.base import artefact
from underact.codegen.errors import ArtefactError


def sha256_bytes(data: bytes) -> str:
    """Hex SHA-256."""
    return hashlib.sha256(data).hexdigest()


def read_json(path: Path, raw: bytes, stage: str) -> Any:
    """The JSON document of an artefact, read strictly (:mod:`underact.base.artefact`).

    Text that does not parse (a write cut short, garbage), a duplicate key, NaN or an infinity, nesting too deep or
    a file too large is refused.
    """
    try:
        return artefact.loads(raw, where=str(path), stage=stage)
    except artefact.ArtefactFormatError as e:
        raise ArtefactError(str(e)) from e
