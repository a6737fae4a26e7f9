"""Transitions in Parquet (docs/design.md §3.1): the one data format every stage reads and writes.

One row per transition::

    episode (int64) | step (int32) | s_<name>... | a_<name>... | s2_<name>... (float64)
    | r (float64, null where unknown) | terminated (bool) | truncated (bool) | extra...

Schema metadata: ``armrl.schema_version``, ``armrl.domain``, ``armrl.params``
(JSON), ``armrl.state_names`` and ``armrl.action_names`` (JSON lists).
Extra per-row columns (``subject``, ``trial``, ...) are carried through.
In memory an unknown reward is NaN.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError
from armrl.io.atomic import atomic_path
from armrl.io.names import PLAIN_DOMAIN_RULE, is_plain_domain
from armrl.io.tables import read_parquet
from armrl.lazy import Deferred

# imported on first use (docs/design.md §14, "Start-up")
pa = Deferred("pyarrow")
pq = Deferred("pyarrow.parquet")

SCHEMA_VERSION = 1
REWARD_SOURCE = "armrl.reward_source"
"""Optional metadata: ``"environment"`` where ``r`` holds the rewards the environment
returned while armrl sampled the file, for a task whose reward armrl cannot recompute
from (s, a, s') (``--reward true`` then takes them; docs/design.md §3.1)."""
_META_KEYS = ("armrl.schema_version", "armrl.domain", "armrl.params",
              "armrl.state_names", "armrl.action_names")
_CORE = ("episode", "step", "r", "terminated", "truncated")


@dataclass
class Transitions:
    """A batch of transitions ``(s, a, r, s2)`` with episode bookkeeping.

    Attributes
    ----------
    episode : (n,) int64 episode id of each row.
    step : (n,) int32 step index within its episode.
    s, s2 : (n, d_s) float64 state before and after.
    a : (n, d_a) float64 action.
    r : (n,) float64 reward; NaN where unknown (demonstrations).
    terminated, truncated : (n,) bool episode-end flags of the step.
    state_names, action_names : feature names (columns ``s_<name>``, ``a_<name>``).
    domain : registered environment name; params : its parameters.
    extra : further per-row columns, name -> (n,) array.
    reward_source : ``"environment"`` where ``r`` is what the environment returned while
        armrl sampled, for a task whose reward cannot be recomputed (:data:`REWARD_SOURCE`);
        else empty.
    """

    episode: np.ndarray
    step: np.ndarray
    s: np.ndarray
    a: np.ndarray
    s2: np.ndarray
    r: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    domain: str = ""
    params: dict = field(default_factory=dict)
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    reward_source: str = ""

    def __post_init__(self) -> None:
        n = len(self.episode)
        self.episode = np.asarray(self.episode, dtype=np.int64).reshape(n)
        self.step = np.asarray(self.step, dtype=np.int32).reshape(n)
        self.s = np.asarray(self.s, dtype=np.float64).reshape(n, len(self.state_names))
        self.a = np.asarray(self.a, dtype=np.float64).reshape(n, len(self.action_names))
        self.s2 = np.asarray(self.s2, dtype=np.float64).reshape(n, len(self.state_names))
        self.r = np.asarray(self.r, dtype=np.float64).reshape(n)
        self.terminated = np.asarray(self.terminated, dtype=bool).reshape(n)
        self.truncated = np.asarray(self.truncated, dtype=bool).reshape(n)
        self.state_names = tuple(self.state_names)
        self.action_names = tuple(self.action_names)

    def __len__(self) -> int:
        return len(self.episode)

    @property
    def n_episodes(self) -> int:
        """Number of distinct episodes."""
        return len(np.unique(self.episode))


def write_transitions(path: str | os.PathLike, tr: Transitions) -> None:
    """Write transitions to a Parquet file atomically (docs/design.md §3.1 schema)."""
    columns: dict[str, pa.Array] = {
        "episode": pa.array(tr.episode, pa.int64()),
        "step": pa.array(tr.step, pa.int32()),
    }
    for prefix, values, names in (("s_", tr.s, tr.state_names), ("a_", tr.a, tr.action_names),
                                  ("s2_", tr.s2, tr.state_names)):
        for j, name in enumerate(names):
            columns[prefix + name] = pa.array(values[:, j], pa.float64())
    columns["r"] = pa.array(tr.r, pa.float64(), mask=np.isnan(tr.r))
    columns["terminated"] = pa.array(tr.terminated, pa.bool_())
    columns["truncated"] = pa.array(tr.truncated, pa.bool_())
    for name, values in tr.extra.items():
        columns[name] = pa.array(values)
    meta = {
        "armrl.schema_version": str(SCHEMA_VERSION),
        "armrl.domain": tr.domain,
        "armrl.params": json.dumps(tr.params, sort_keys=True),
        "armrl.state_names": json.dumps(list(tr.state_names)),
        "armrl.action_names": json.dumps(list(tr.action_names)),
    }
    if tr.reward_source:  # (absent where the reward can be recomputed: the bytes as before)
        meta[REWARD_SOURCE] = tr.reward_source
    table = pa.table(columns).replace_schema_metadata(meta)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_transitions(path: str | os.PathLike) -> Transitions:
    """Read and validate a transitions Parquet file.

    Raises
    ------
    InputDataError
        Naming the file, and the column (and row) at fault: not a Parquet
        file, missing armrl metadata, a missing or mistyped column, a
        non-finite state or action, a negative episode or step.
    """
    path = Path(path)
    table = _read_table(path)
    meta = _read_meta(path, table.schema)
    state_names, action_names = meta["armrl.state_names"], meta["armrl.action_names"]
    floats = ([f"s_{n}" for n in state_names] + [f"a_{n}" for n in action_names]
              + [f"s2_{n}" for n in state_names])
    expected = {"episode": pa.int64(), "step": pa.int32(), "r": pa.float64(),
                "terminated": pa.bool_(), "truncated": pa.bool_()}
    expected.update({c: pa.float64() for c in floats})
    for col, typ in expected.items():
        if col not in table.column_names:
            raise InputDataError(f"{path}: missing column '{col}'")
        if table.schema.field(col).type != typ:
            raise InputDataError(
                f"{path}: column '{col}' has type {table.schema.field(col).type}, expected {typ}")
    arrays = {col: _column(path, table, col, allow_null=(col == "r")) for col in expected}
    for col in floats:
        _check_finite(path, col, arrays[col])
    for col in ("episode", "step"):
        bad = np.flatnonzero(arrays[col] < 0)
        if bad.size:
            raise InputDataError(f"{path}: row {bad[0]}, column '{col}': negative value")
    extra = {c: table.column(c).to_numpy(zero_copy_only=False)
             for c in table.column_names if c not in expected}

    def stack(prefix: str, names: list[str]) -> np.ndarray:
        return np.column_stack([arrays[prefix + n] for n in names]) if names else \
            np.empty((table.num_rows, 0))

    return Transitions(
        episode=arrays["episode"], step=arrays["step"],
        s=stack("s_", state_names), a=stack("a_", action_names), s2=stack("s2_", state_names),
        r=arrays["r"], terminated=arrays["terminated"], truncated=arrays["truncated"],
        state_names=tuple(state_names), action_names=tuple(action_names),
        domain=meta["armrl.domain"], params=meta["armrl.params"], extra=extra,
        reward_source=meta[REWARD_SOURCE],
    )


def _read_table(path: Path) -> pa.Table:
    if not path.is_file():
        raise InputDataError(f"{path}: transitions file not found")
    try:
        return read_parquet(path)
    except FileNotFoundError:
        raise InputDataError(f"{path}: transitions file not found") from None


def _read_meta(path: Path, schema: pa.Schema) -> dict:
    try:
        raw = {k.decode(): v.decode() for k, v in (schema.metadata or {}).items()}
    except UnicodeDecodeError as exc:
        raise InputDataError(f"{path}: malformed schema metadata ({exc})") from None
    missing = [k for k in _META_KEYS if k not in raw]
    if missing:
        raise InputDataError(
            f"{path}: not an armrl transitions file (schema metadata lacks '{missing[0]}')")
    try:
        version = int(raw["armrl.schema_version"])
        meta = {k: json.loads(raw[k]) for k in _META_KEYS[2:]}
    except ValueError as exc:
        raise InputDataError(f"{path}: malformed armrl schema metadata ({exc})") from exc
    if version > SCHEMA_VERSION:
        raise InputDataError(
            f"{path}: transitions schema version {version} is newer than this armrl "
            f"understands ({SCHEMA_VERSION}); upgrade armrl")
    meta["armrl.domain"] = raw["armrl.domain"]
    if not is_plain_domain(meta["armrl.domain"]):
        raise InputDataError(f"{path}: metadata 'armrl.domain' {meta['armrl.domain']!r}: "
                             f"expected {PLAIN_DOMAIN_RULE}")
    for key in ("armrl.state_names", "armrl.action_names"):
        names = meta[key]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise InputDataError(f"{path}: metadata '{key}' must be a JSON list of names")
    if not isinstance(meta["armrl.params"], dict):
        raise InputDataError(f"{path}: metadata 'armrl.params' must be a JSON object")
    meta[REWARD_SOURCE] = raw.get(REWARD_SOURCE, "")
    if meta[REWARD_SOURCE] not in ("", "environment"):
        raise InputDataError(f"{path}: metadata '{REWARD_SOURCE}' "
                             f"{meta[REWARD_SOURCE]!r}: expected 'environment' or none")
    return meta


def _column(path: Path, table: pa.Table, col: str, allow_null: bool) -> np.ndarray:
    column = table.column(col)
    if column.null_count and not allow_null:
        first = int(np.flatnonzero(column.is_null().to_numpy(zero_copy_only=False))[0])
        raise InputDataError(f"{path}: row {first}, column '{col}': null value")
    if allow_null:
        return column.to_numpy(zero_copy_only=False).astype(np.float64)
    return column.to_numpy(zero_copy_only=False)


def _check_finite(path: Path, col: str, values: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputDataError(
            f"{path}: row {bad[0]}, column '{col}': non-finite value {values[bad[0]]}")


def concat_transitions(parts: list[Transitions], names: list[str] | None = None) -> Transitions:
    """Several batches of the same domain as one, episodes renumbered to stay distinct.

    ``names`` (one per part, for messages) default to ``batch 0, batch 1, ...``.
    """
    names = names or [f"batch {i}" for i in range(len(parts))]
    first = parts[0]
    for name, tr in zip(names[1:], parts[1:], strict=True):
        if (tr.state_names, tr.action_names) != (first.state_names, first.action_names):
            raise InputDataError(f"{name}: states {tr.state_names} / actions {tr.action_names} "
                                 f"differ from {names[0]}'s")
        if tr.domain and first.domain and tr.domain != first.domain:
            raise InputDataError(f"{name}: domain {tr.domain!r} differs from {names[0]}'s "
                                 f"{first.domain!r}")
    offset, episodes = 0, []
    for tr in parts:
        ids = np.unique(tr.episode, return_inverse=True)[1] if len(tr) else tr.episode
        episodes.append(ids + offset)
        offset += int(ids.max()) + 1 if len(tr) else 0
    cols = {k: np.concatenate([getattr(tr, k) for tr in parts])
            for k in ("step", "s", "a", "s2", "r", "terminated", "truncated")}
    # the first part's order: a set's order follows PYTHONHASHSEED, so the bytes would too
    shared = [k for k in first.extra if all(k in tr.extra for tr in parts[1:])]
    return Transitions(episode=np.concatenate(episodes), **cols, state_names=first.state_names,
                       action_names=first.action_names, domain=first.domain,
                       params=first.params,
                       extra={k: np.concatenate([tr.extra[k] for tr in parts]) for k in shared},
                       reward_source=first.reward_source if all(
                           tr.reward_source == first.reward_source for tr in parts) else "")
