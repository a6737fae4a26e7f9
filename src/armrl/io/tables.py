"""Plain result tables (learning curves, iteration logs) as Parquet, written atomically."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError
from armrl.io.atomic import atomic_path
from armrl.lazy import Deferred

# imported on first use (docs/design.md §14, "Start-up")
pa = Deferred("pyarrow")
pq = Deferred("pyarrow.parquet")


def write_table(path: str | os.PathLike, columns: dict[str, np.ndarray],
                meta: dict | None = None) -> None:
    """Write equal-length columns to Parquet atomically; ``meta`` goes in as JSON
    under the schema metadata key ``armrl.meta``."""
    table = pa.table({k: pa.array(np.asarray(v)) for k, v in columns.items()})
    table = table.replace_schema_metadata({"armrl.meta": json.dumps(meta or {}, sort_keys=True)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_parquet(path: Path) -> pa.Table:
    """One Parquet file, its buffers validated (offsets and lengths inside them: corrupt
    bytes that open lazily fail later, anywhere; found by fuzzing).  FileNotFoundError
    passes through; anything else unreadable is one InputDataError naming the file."""
    try:  # one file: ParquetFile, not read_table (whose dataset layer costs 60 ms to import)
        with pq.ParquetFile(path) as f:
            table = f.read()
        table.validate(full=True)
    except FileNotFoundError:
        raise
    except (pa.ArrowException, OSError, ValueError) as exc:  # ValueError: a corrupt name
        raise InputDataError(f"{path}: not a readable Parquet file "
                             f"({str(exc).splitlines()[0]})") from None
    return table


def read_table(path: str | os.PathLike, required: tuple[str, ...] = ()) -> tuple[dict, dict]:
    """Columns (name -> array) and the ``armrl.meta`` dict of a table written by write_table."""
    path = Path(path)
    try:
        table = read_parquet(path)
    except FileNotFoundError:
        raise InputDataError(f"{path}: table not found") from None
    for col in required:
        if col not in table.column_names:
            raise InputDataError(f"{path}: missing column '{col}'")
    raw = (table.schema.metadata or {}).get(b"armrl.meta", b"{}")
    try:
        meta = json.loads(raw)
    except ValueError:
        meta = {}
    return {c: table.column(c).to_numpy(zero_copy_only=False) for c in table.column_names}, meta
