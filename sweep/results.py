"""The results table in Parquet, with the hashes of what produced it, and back."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

#: Keys of the Parquet file's metadata (values are strings).
META_PREFIX = "underact."


def table(rows: Sequence[Mapping[str, Any]]) -> pa.Table:
    """Rows (dicts) to a table: every column present in any row, in sorted order, ``run`` first."""
    names = sorted({k for r in rows for k in r} - {"run"})
    cols = ["run", *names]
    return pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows])


def write(path: Path, t: pa.Table, metadata: Mapping[str, Any]) -> None:
    """Write atomically, the metadata (JSON-encoded values) under ``underact.<key>``."""
    meta = {f"{META_PREFIX}{k}": (v if isinstance(v, str) else json.dumps(v, sort_keys=True))
            for k, v in metadata.items()}
    t = t.replace_schema_metadata(meta)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        pq.write_table(t, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read(path: Path) -> tuple[pa.Table, dict[str, str]]:
    """The table and its ``underact.*`` metadata (prefix removed)."""
    t = pq.read_table(path)
    raw = t.schema.metadata or {}
    meta = {k.decode()[len(META_PREFIX):]: v.decode() for k, v in raw.items() if k.decode().startswith(META_PREFIX)}
    return t, meta
