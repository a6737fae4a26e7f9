"""Content hashes of files, folders and JSON-able values (sha256, hex)."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from armrl.io.atomic import TMP_MARK

_CHUNK = 1 << 20


def file_sha256(path: str | os.PathLike) -> str:
    """sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def path_sha256(path: str | os.PathLike) -> str:
    """sha256 of a file, or of a folder as the sorted list of (relative path, file hash).

    Temporary leftovers of interrupted writes are ignored.
    """
    path = Path(path)
    if path.is_file():
        return file_sha256(path)
    digest = hashlib.sha256()
    for entry in sorted(p for p in path.rglob("*") if p.is_file()):
        rel = entry.relative_to(path).as_posix()
        if TMP_MARK in rel:
            continue
        digest.update(f"{rel}\0{file_sha256(entry)}\n".encode())
    return digest.hexdigest()


def file_ref(path: str | os.PathLike) -> dict[str, str]:
    """How an output names a file it was made from: the file's name and content hash,
    not its path, so the output's bytes do not depend on where the run's folder is
    (docs/design.md, "Rerun identity")."""
    return {"file": Path(path).name, "sha256": path_sha256(path)}


def canonical_json(value: Any) -> str:
    """JSON with sorted keys and no whitespace: equal values give equal strings."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def value_sha256(value: Any) -> str:
    """sha256 of a JSON-able value in canonical form."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()
