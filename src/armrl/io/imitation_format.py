"""``imitation``'s saved trajectories as transitions (docs/datasets.md).

``imitation.data.serialize.save`` writes a HuggingFace ``datasets`` folder:
``state.json`` (listing the data files under ``_data_files``) and Arrow stream files
``data-0000i-of-0000n.arrow`` with one row per trajectory: ``obs`` (T + 1
observations), ``acts`` (T actions), ``infos`` (T JSON strings), ``terminal`` (bool)
and, for trajectories with rewards, ``rews`` (T rewards).  Read with pyarrow only.

Mapping, per trajectory: ``obs[t]`` -> ``s_*``, ``obs[t + 1]`` -> ``s2_*``,
``acts[t]`` -> ``a_*``, ``rews[t]`` -> ``r`` (unknown without ``rews``); the last
step is ``terminated`` if ``terminal``, else ``truncated``.  No environment is named:
the import names it (``--domain``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError
from armrl.io.atomic import regular_file
from armrl.io.minari_format import observation_rows
from armrl.io.transitions import Transitions
from armrl.lazy import Deferred

pa = Deferred("pyarrow")  # imported on first use (docs/design.md §14)


def is_imitation_folder(path: Path) -> bool:
    """Whether ``path`` looks like a saved ``datasets`` folder."""
    return (path / "state.json").is_file() and any(path.glob("data-*.arrow"))


def read_imitation(path: Path, where: str) -> Transitions:
    """The transitions of the trajectories saved in ``path`` (no domain)."""
    try:
        files = [f["filename"] for f in json.loads(
            regular_file(path / "state.json", where, inside=path).read_text())["_data_files"]]
        table = pa.concat_tables([pa.ipc.open_stream(regular_file(path / Path(f).name,
                                                                  where, path)).read_all()
                                  for f in files])
        table.validate(full=True)  # offsets inside the buffers (corrupt bytes: fuzzing)
    except (OSError, ValueError, KeyError, TypeError, pa.ArrowException) as exc:
        raise InputDataError(f"{where}: not a readable imitation trajectory folder "
                             f"({type(exc).__name__}: {exc})") from None
    for col in ("obs", "acts", "terminal"):
        if col not in table.column_names:
            raise InputDataError(f"{where}: no column '{col}' (not imitation trajectories)")
    if table.num_rows == 0:
        raise InputDataError(f"{where}: no trajectories")
    for col in ("obs", "acts", "terminal", "rews"):
        if col in table.column_names and table.column(col).null_count:
            raise InputDataError(f"{where}: column '{col}': {table.column(col).null_count} "
                                 "missing trajectories")
    if not pa.types.is_boolean(table.column("terminal").type):
        raise InputDataError(f"{where}: column 'terminal' is {table.column('terminal').type},"
                             " not one bool per trajectory")
    obs, n_obs = _nested(table, "obs", where)
    acts, n_acts = _nested(table, "acts", where)
    if not np.array_equal(n_obs, n_acts + 1) or (n_acts < 1).any():
        bad = int(np.flatnonzero((n_obs != n_acts + 1) | (n_acts < 1))[0])
        raise InputDataError(f"{where}: trajectory {bad}: {n_obs[bad]} observations for "
                             f"{n_acts[bad]} actions (expected actions + 1, actions >= 1)")
    steps = len(acts)
    keep, nxt, traj, step = observation_rows(n_acts)
    r = np.full(steps, np.nan)
    if "rews" in table.column_names:
        rews = table.column("rews").combine_chunks()
        n_rews = rews.value_lengths().to_numpy(zero_copy_only=False) if (
            pa.types.is_list(rews.type) or pa.types.is_large_list(rews.type)) else None
        if n_rews is None or not np.array_equal(n_rews, n_acts):
            bad = 0 if n_rews is None else int(np.flatnonzero(n_rews != n_acts)[0])
            raise InputDataError(f"{where}: column 'rews', trajectory {bad}: not one reward "
                                 "per action")
        r = _flat(rews, where, "rews")
        if rews.flatten().null_count:
            raise InputDataError(f"{where}: column 'rews': missing rewards inside a "
                                 "trajectory")
    for name, bad in (("obs", ~np.isfinite(obs).all(axis=1)),
                      ("acts", ~np.isfinite(acts).all(axis=1)), ("rews", np.isinf(r))):
        if bad.any():
            raise InputDataError(f"{where}: column '{name}', value {int(np.flatnonzero(bad)[0])}"
                                 ": non-finite")
    terminal = table.column("terminal").to_numpy(zero_copy_only=False).astype(bool)
    ends = np.cumsum(n_acts) - 1
    terminated, truncated = np.zeros(steps, bool), np.zeros(steps, bool)
    terminated[ends], truncated[ends] = terminal, ~terminal
    return Transitions(episode=traj, step=step, s=obs[keep], a=acts, s2=obs[nxt], r=r,
                       terminated=terminated, truncated=truncated,
                       state_names=tuple(f"o{i}" for i in range(obs.shape[1])),
                       action_names=tuple(f"u{i}" for i in range(acts.shape[1])))


def _nested(table: pa.Table, col: str, where: str) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(total, width)`` of a list-of-vectors column, and the vectors per trajectory."""
    column = table.column(col).combine_chunks()
    if not (pa.types.is_list(column.type) or pa.types.is_large_list(column.type)):
        raise InputDataError(f"{where}: column '{col}' is {column.type}, not a list per "
                             "trajectory")
    per_traj = column.value_lengths().to_numpy(zero_copy_only=False)
    inner = column.flatten()
    if pa.types.is_list(inner.type) or pa.types.is_large_list(inner.type) or \
            pa.types.is_fixed_size_list(inner.type):
        widths = (inner.value_lengths().to_numpy(zero_copy_only=False)
                  if not pa.types.is_fixed_size_list(inner.type)
                  else np.full(len(inner), inner.type.list_size))
        if len(widths) and (widths != widths[0]).any():
            raise InputDataError(f"{where}: column '{col}': vectors of different lengths")
        values = _flat(inner, where, col)
        return values.reshape(len(inner), -1), per_traj
    if pa.types.is_integer(inner.type) or pa.types.is_floating(inner.type):
        return inner.to_numpy(zero_copy_only=False).astype(np.float64)[:, None], per_traj
    raise InputDataError(f"{where}: column '{col}' holds {inner.type} (Dict or image "
                         "observations are not supported)")


def _flat(column: pa.Array, where: str, col: str) -> np.ndarray:
    values = column.flatten()
    if not (pa.types.is_floating(values.type) or pa.types.is_integer(values.type)):
        raise InputDataError(f"{where}: column '{col}' holds {values.type}, not numbers "
                             "(Dict or image observations are not supported)")
    return values.to_numpy(zero_copy_only=False).astype(np.float64)
