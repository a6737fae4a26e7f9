"""Joblib artifacts with a JSON sidecar (docs/design.md §3.3).

An artifact ``X.joblib`` holds plain data (numpy arrays, dicts, lists,
numbers, strings).  Beside it, ``X.joblib.json`` records its sha256, the
artifact kind, the schema version, the armrl version and the parameters that
made it.  Both are written atomically (artifact first, sidecar last), and
:func:`load_artifact` checks the hash before unpickling.

Security: a joblib file is a pickle.  Loading one runs code chosen by whoever
wrote it: never load an artifact from an untrusted source.  The sidecar's hash
proves the file is whole, not who wrote it (docs/security.md).
:func:`check_artifact` reads only the sidecar and hashes the file: it unpickles
nothing (``armrl show`` without ``--load``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armrl import __version__
from armrl.errors import ArtifactError
from armrl.io.atomic import atomic_write_bytes, atomic_write_text
from armrl.io.hashing import file_sha256
from armrl.io.provenance import KEY as PROVENANCE_KEY
from armrl.io.provenance import check_domain, recorded
from armrl.lazy import Deferred

joblib = Deferred("joblib")  # imported on first use (docs/design.md §14)

ARTIFACT_SCHEMA_VERSION = 1
SIDECAR_SUFFIX = ".json"


@dataclass(frozen=True)
class Artifact:
    """A loaded artifact: its payload and what its sidecar says about it."""

    data: Any
    kind: str
    params: dict
    sha256: str
    armrl_version: str
    path: Path
    provenance: dict | None = None


def sidecar_path(path: str | os.PathLike) -> Path:
    """The JSON sidecar beside an artifact file."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def save_artifact(path: str | os.PathLike, data: Any, kind: str, params: dict | None = None,
                  provenance: dict | None = None) -> str:
    """Write ``data`` to ``path`` with joblib, atomically, plus its sidecar; return its sha256.

    Parameters
    ----------
    path : path of the ``.joblib`` file to write.
    data : plain data (arrays, dicts, lists, scalars, strings).
    kind : what the artifact is (``"policy"``, ``"tree"``, ``"reward"``, ...),
        checked by :func:`load_artifact`.
    params : JSON-able parameters that made it, recorded in the sidecar.
    provenance : the domain it was made on (:mod:`armrl.io.provenance`), recorded in
        the sidecar under ``"provenance"``.
    """
    buffer = io.BytesIO()
    joblib.dump({"kind": kind, "data": canonical_dtypes(data)}, buffer, compress=3)
    payload = buffer.getvalue()
    sha = hashlib.sha256(payload).hexdigest()
    atomic_write_bytes(path, payload)
    sidecar = {
        "sha256": sha,
        "kind": kind,
        "schema_version": ARTIFACT_SCHEMA_VERSION,
        "armrl_version": __version__,
        "params": params or {},
    }
    if provenance is not None:
        sidecar[PROVENANCE_KEY] = provenance
    atomic_write_text(sidecar_path(path), json.dumps(sidecar, indent=2, sort_keys=True) + "\n")
    return sha


def canonical_dtypes(value: Any, seen: dict[int, Any] | None = None) -> Any:
    """``value`` with every array of a number (or object) dtype viewed as numpy's own
    instance of that dtype.  A pickle memoises dtypes by identity, and an equal dtype
    object of another origin (arrays numba's warm cache returned, or unpickled ones)
    pickled into other bytes: the same data and seed then gave another artifact.  Arrays
    already on numpy's instance are kept as they are (and shared ones stay shared)."""
    seen = {} if seen is None else seen
    if isinstance(value, np.ndarray):
        numeric = value.dtype.kind in "?biufcO" and value.dtype.names is None
        own = np.dtype(value.dtype.str) if numeric else value.dtype  # (numpy's singleton)
        if own is value.dtype:
            return value
        return seen.setdefault(id(value), value.view(own))
    if isinstance(value, dict):
        return {k: canonical_dtypes(v, seen) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(canonical_dtypes(v, seen) for v in value)
    return value


def load_artifact(path: str | os.PathLike, kind: str | tuple[str, ...] | None = None,
                  domain: dict | None = None) -> Artifact:
    """Load an artifact after checking its sidecar's sha256 (and its kind, if given,
    and, given the ``domain`` it is for, its provenance: before unpickling it,
    :func:`armrl.io.provenance.check_domain`).

    Raises
    ------
    ArtifactError
        The file or its sidecar is missing or unreadable, the hash does not
        match (a corrupt or half-written file), the schema version is newer
        than this armrl understands, or the kind is not the expected one.
    """
    info = check_artifact(path, kind)
    if domain is not None:
        check_domain(str(info.path), f"the {info.kind}", domain, info.provenance)
    try:
        blob = joblib.load(info.path)
    except Exception as exc:  # a pickle can fail in many ways; all mean a bad file
        raise ArtifactError(f"{info.path}: cannot be read by joblib ({exc})") from exc
    if not isinstance(blob, dict) or "data" not in blob:
        raise ArtifactError(f"{info.path}: not an armrl artifact payload")
    return Artifact(data=blob["data"], kind=info.kind, params=info.params, sha256=info.sha256,
                    armrl_version=info.armrl_version, path=info.path,
                    provenance=info.provenance)


def check_artifact(path: str | os.PathLike,
                   kind: str | tuple[str, ...] | None = None) -> Artifact:
    """What the sidecar says of an artifact, its hash checked, without unpickling it
    (``data`` is None): the checks of :func:`load_artifact` but the load."""
    path = Path(path)
    if not path.is_file():
        raise ArtifactError(f"{path}: artifact not found")
    meta = _read_sidecar(path)
    sha = file_sha256(path)
    if sha != meta.get("sha256"):
        raise ArtifactError(
            f"{path}: sha256 does not match its sidecar {sidecar_path(path).name} "
            "(corrupt or half-written file); re-create it"
        )
    if meta.get("schema_version", 0) > ARTIFACT_SCHEMA_VERSION:
        raise ArtifactError(
            f"{path}: schema version {meta['schema_version']} is newer than this armrl "
            f"({__version__}) understands; upgrade armrl"
        )
    wanted = (kind,) if isinstance(kind, str) else kind
    if wanted is not None and meta.get("kind") not in wanted:
        raise ArtifactError(
            f"{path}: is a {meta.get('kind')!r} artifact, expected {' or '.join(map(repr, wanted))}"
        )
    params = meta.get("params", {})
    if not isinstance(params, dict):
        raise ArtifactError(f"{sidecar_path(path)}: sidecar 'params' must be a JSON object")
    return Artifact(
        data=None,
        kind=meta["kind"],
        params=params,
        sha256=sha,
        armrl_version=meta.get("armrl_version", "?"),
        path=path,
        provenance=recorded(meta, str(sidecar_path(path))),
    )


def _read_sidecar(path: Path) -> dict:
    side = sidecar_path(path)
    try:
        meta = json.loads(side.read_text())
    except FileNotFoundError:
        raise ArtifactError(
            f"{path}: sidecar {side.name} is missing (artifact incomplete); re-create it"
        ) from None
    except (OSError, ValueError) as exc:
        raise ArtifactError(f"{side}: unreadable sidecar ({exc})") from exc
    if not isinstance(meta, dict) or "sha256" not in meta or "kind" not in meta:
        raise ArtifactError(f"{side}: sidecar lacks the fields 'sha256' and 'kind'")
    return meta


def load_typed(path: str | os.PathLike, kind: str, types: dict[str, Any],
               domain: dict | None = None) -> Any:
    """Load a ``kind`` artifact whose data is ``{"type": NAME, ...}`` into
    ``types[NAME].from_data(data)`` (policies, rewards: a registry per kind), checked
    against the ``domain`` it is for if given."""
    data = load_artifact(path, kind=kind, domain=domain).data
    name = data.get("type") if isinstance(data, dict) else None
    if name not in types:
        raise ArtifactError(f"{path}: unknown {kind} type {name!r} "
                            f"(known: {', '.join(types) or 'none'})")
    try:
        return types[name].from_data(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ArtifactError(f"{path}: malformed {name} {kind} ({exc})") from exc
