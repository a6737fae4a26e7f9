"""Minari datasets in and out (docs/datasets.md).

A Minari dataset is a folder ``<root>/<namespace>/<name>-v<N>/data/`` holding
``metadata.json`` and either one folder per episode (``<id>/part-0.arrow`` or
``.parquet``, ``<id>/metadata.json``: ``total_steps + 1`` rows, the last row's
action, reward and flags padding) or ``main_data.hdf5`` (a group ``episode_<id>``
per episode).  Reading needs pyarrow only (h5py for HDF5); writing goes through
the optional ``minari`` package (``pip install 'armrl[minari]'``).

Mapping, per episode of T steps: ``observations[t]`` -> ``s_*``,
``observations[t + 1]`` -> ``s2_*``, ``actions[t]`` -> ``a_*``, ``rewards``,
``terminations``, ``truncations`` -> ``r``, ``terminated``, ``truncated``; the
episode id -> ``episode``, t -> ``step``.  The domain is the ``armrl`` metadata key
(written by :func:`write_minari`) or else ``gym:<env_spec id>`` with the spec's
kwargs.  A NaN reward is an unknown one (armrl's demonstrations); any other
non-finite value is refused.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from armrl.errors import ArmrlError, InputDataError, ParameterError
from armrl.io.atomic import atomic_dir, regular_file
from armrl.io.names import PLAIN_DOMAIN_RULE, is_plain_domain
from armrl.io.transitions import Transitions
from armrl.lazy import Deferred
from armrl.params import check_memory

# imported on first use (docs/design.md §14, "Start-up")
pa = Deferred("pyarrow")
pq = Deferred("pyarrow.parquet")
pads = Deferred("pyarrow.dataset")

ARMRL_KEY = "armrl"  # the metadata key holding armrl's domain, params and names
FORMATS = ("arrow", "parquet", "hdf5")
COLUMNS = ("observations", "actions", "rewards", "terminations", "truncations")
"""Every episode's columns (Box spaces: no Dict observations)."""
DATASET_ID = re.compile(r"([A-Za-z0-9][A-Za-z0-9_-]+/){0,2}[A-Za-z0-9][A-Za-z0-9_-]*-v\d+")
DATASET_ID_RULE = ("NAMESPACE/NAME-vN (letters, digits, '_', '-'; each namespace part at least "
                   "2 characters, as Minari requires)")


def datasets_root(root: str | os.PathLike | None = None) -> Path:
    """``root``, else ``$MINARI_DATASETS_PATH``, else Minari's default ``~/.minari/datasets``."""
    if root is not None:
        return Path(root)
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


def check_dataset_id(dataset_id: str) -> str:
    """``dataset_id`` if it is a plain Minari id (no ``..``, no absolute path)."""
    if not isinstance(dataset_id, str) or not DATASET_ID.fullmatch(dataset_id):
        raise ParameterError(f"dataset id {dataset_id!r}: expected {DATASET_ID_RULE}")
    return dataset_id


def find_dataset(name: str | os.PathLike) -> Path | None:
    """The ``data`` folder of a Minari dataset: ``name`` itself, its ``data/``, the
    dataset id ``name`` under :func:`datasets_root`, or the one dataset of the datasets
    root ``name`` (what the manifest's ``export`` stage writes); None if none of them is
    one.  A datasets root holding several datasets is refused (name one of them)."""
    for folder in (Path(name), Path(name) / "data"):
        if (folder / "metadata.json").is_file() and folder.name == "data":
            return folder
    if isinstance(name, str) and DATASET_ID.fullmatch(name):
        folder = datasets_root() / name / "data"
        if (folder / "metadata.json").is_file():
            return folder
    found = datasets_under(Path(name)) if Path(name).is_dir() else []
    if len(found) > 1:
        ids = ", ".join(str(f.parent.relative_to(name)) for f in found[:3])
        raise InputDataError(f"{name}: a datasets folder holding {len(found)} datasets "
                             f"({ids}{', ...' if len(found) > 3 else ''}): name one")
    return found[0] if found else None


def datasets_under(root: Path) -> list[Path]:
    """The ``data`` folders of the datasets in the datasets root ``root`` (ids with up to
    two namespaces, :data:`DATASET_ID`), sorted."""
    return sorted(f.parent for depth in range(1, 4)
                  for f in root.glob("/".join(["*"] * depth + ["data", "metadata.json"])))


def read_minari(data: Path, where: str) -> Transitions:
    """The transitions of the Minari dataset whose ``data`` folder is ``data``."""
    meta = _json(data / "metadata.json", where)
    obs_space = _box(meta, "observation_space", where)
    act_space = _box(meta, "action_space", where)
    fmt = meta.get("data_format", "hdf5")
    episodes, tables = _read_hdf5(data, where) if fmt == "hdf5" else _read_arrow(data, fmt, where)
    columns = _columns(episodes, tables, obs_space, act_space, where)
    domain, params, names = _domain(meta, where, len(obs_space["low"]), len(act_space["low"]))
    ids = (_meta_json(meta, ARMRL_KEY, where) or {}).get("episodes")
    if ids is not None:
        if not (isinstance(ids, list) and len(ids) == len(episodes)
                and all(isinstance(i, int) and not isinstance(i, bool) and i >= 0
                        for i in ids) and len(set(ids)) == len(ids)):
            raise InputDataError(f"{where}: metadata '{ARMRL_KEY}': 'episodes' must list "
                                 f"{len(episodes)} distinct episode ids >= 0 (a repeated id "
                                 "would merge episodes)")
        columns["episode"] = np.asarray(ids, dtype=np.int64)[columns["episode"]]
    return Transitions(**columns, state_names=names[0], action_names=names[1], domain=domain,
                       params=params)


def _json(path: Path, where: str) -> dict:
    """A metadata file's JSON object; one line naming the file for anything else."""
    try:
        value = json.loads(regular_file(path, where, inside=path.parent.parent).read_text())
    except (OSError, ValueError) as exc:
        raise InputDataError(f"{where}: {path.name}: not readable JSON ({exc})") from None
    if not isinstance(value, dict):
        raise InputDataError(f"{where}: {path.name}: expected a JSON object, got a JSON "
                             f"{type(value).__name__}")
    return value


def _meta_json(meta: dict, key: str, where: str) -> dict | None:
    """The JSON object metadata ``key`` holds (a string, as Minari stores it), or None."""
    if not meta.get(key):
        return None
    try:
        value = json.loads(meta[key]) if isinstance(meta[key], str) else meta[key]
    except ValueError:
        value = None
    if not isinstance(value, dict):
        raise InputDataError(f"{where}: metadata '{key}' is not a JSON object")
    return value


def _box(meta: dict, key: str, where: str) -> dict:
    """The Box space of ``key``; a one-line refusal for any other (Dict, Tuple,
    Discrete) and for images."""
    space = _meta_json(meta, key, where)
    if space is None:
        raise InputDataError(f"{where}: metadata '{key}' is missing")
    what = key.split("_")[0]
    if space.get("type") != "Box":
        raise InputDataError(f"{where}: {space.get('type')} {what}s are not supported (armrl "
                             f"reads flat Box {what}s)")
    if space.get("dtype") == "uint8" and len(space.get("shape", ())) >= 2:
        raise InputDataError(f"{where}: image {what}s (uint8 {tuple(space['shape'])}) are not "
                             "supported")
    try:
        space["low"] = np.asarray(space["low"], dtype=np.float64).ravel()
    except (KeyError, TypeError, ValueError):
        raise InputDataError(f"{where}: metadata '{key}': no numeric 'low' bounds") from None
    return space


def _read_arrow(data: Path, fmt: str, where: str) -> tuple[np.ndarray, pa.Table]:
    """Rows (episode id, steps, rows stored) and one table of every episode's rows (in
    file order, each episode's rows together), from the per-episode folders."""
    if fmt not in ("arrow", "parquet"):
        raise InputDataError(f"{where}: data_format {fmt!r} is not one of {FORMATS}")
    folders = sorted((p for p in data.iterdir() if p.is_dir() and p.name.isdigit()),
                     key=lambda p: int(p.name))
    if not folders:
        raise InputDataError(f"{where}: no episodes")
    try:
        parts = [_read_episode(p, fmt) for p in folders]
        for p, part in zip(folders, parts, strict=True):
            for col in COLUMNS:
                if col not in part.column_names or part.column(col).null_count:
                    raise InputDataError(f"{where}: episode {p.name}: column '{col}' missing "
                                         "or with missing values")
        table = pa.concat_tables(parts, promote_options="default")
    except (pa.ArrowException, OSError, ValueError) as exc:  # ValueError: a corrupt name
        raise InputDataError(f"{where}: not readable as {fmt} ({exc})") from None
    counts = [part.num_rows for part in parts]
    ids = np.array([int(p.name) for p in folders], dtype=np.int64)
    steps = [_json(p / "metadata.json", f"{where}: episode {p.name}").get("total_steps", -1)
             for p in folders]
    for p, value in zip(folders, steps, strict=True):
        if not isinstance(value, int) or isinstance(value, bool):
            raise InputDataError(f"{where}: episode {p.name}: metadata.json: 'total_steps' "
                                 f"must be an integer, got {value!r}")
    return np.column_stack([ids, steps, counts]), table


def _read_episode(folder: Path, fmt: str) -> pa.Table:
    """One episode folder's rows (its files in name order; Minari writes one)."""
    files = [regular_file(f, str(folder), inside=folder.parent)
             for f in sorted(folder.glob(f"*.{fmt}"))]
    if fmt == "arrow":
        tables = [pa.ipc.open_file(pa.memory_map(str(f))).read_all() for f in files]
    else:
        tables = [pq.read_table(f) for f in files]
    for table in tables:  # offsets and lengths inside the buffers (corrupt bytes that open
        table.validate(full=True)  # lazily fail later, anywhere: found by fuzzing)
    return pa.concat_tables(tables) if len(tables) != 1 else tables[0]


def _read_hdf5(data: Path, where: str) -> tuple[np.ndarray, dict]:
    try:
        import h5py
    except ImportError:
        raise InputDataError(f"{where}: an HDF5 dataset needs h5py (pip install "
                             "'armrl[minari]')") from None
    out: dict[str, list] = {k: [] for k in COLUMNS}
    try:
        handle = h5py.File(regular_file(data / "main_data.hdf5", where, inside=data), "r")
    except OSError as exc:
        raise InputDataError(f"{where}: main_data.hdf5: not a readable HDF5 file "
                             f"({str(exc).splitlines()[0]})") from None
    try:
        with handle as f:
            rows = _hdf5_episodes(f, h5py, out, where)
    except ArmrlError:
        raise
    except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:  # h5py's, on
        # a file whose structure opens but whose bytes are corrupt (found by fuzzing)
        raise InputDataError(f"{where}: main_data.hdf5: corrupt or unreadable "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
    if not rows:
        raise InputDataError(f"{where}: no episodes")
    return np.array(rows, dtype=np.int64), \
        {k: np.concatenate(v) for k, v in out.items()}


def _hdf5_episodes(f, h5py, out: dict[str, list], where: str) -> list[tuple[int, int, int]]:
    """Fill ``out`` with every episode's columns (padded as the Arrow layout stores them);
    the episodes' (id, total_steps, observations)."""
    groups = _episode_groups(f, h5py, f"{where}: main_data.hdf5")
    data_sets = {(name, key): _data_set(group, name, key, h5py, where)
                 for name, group in groups for key in out}
    check_memory(8.0 * sum(d.size for d in data_sets.values()),
                 f"{where}: main_data.hdf5's datasets")
    rows = []
    for name, group in groups:
        for key in out:
            values = np.asarray(data_sets[name, key])
            pad = 1 if key != "observations" else 0
            out[key].append(np.concatenate([values, np.zeros((pad, *values.shape[1:]),
                                                             values.dtype)]))
        rows.append((_int_attr(group, "id", int(name.split("_")[-1]), where),
                     _int_attr(group, "total_steps", len(out["rewards"][-1]) - 1, where),
                     len(out["observations"][-1])))
    return rows


def _episode_groups(f, h5py, where: str) -> list[tuple[str, Any]]:
    """The file's ``episode_<id>`` groups by id, each a hard link of the file itself: an
    external link would open another file, anywhere (docs/security.md)."""
    groups = []
    for name in f:
        _own_object(f, name, h5py, where)
        if not (isinstance(f[name], h5py.Group) and re.fullmatch(r"episode_\d+", name)):
            raise InputDataError(f"{where}: /{name}: expected only groups named "
                                 "episode_<id> at the top")
        groups.append((int(name.split("_")[1]), name, f[name]))
    return [(name, group) for _, name, group in sorted(groups, key=lambda g: g[0])]


def _own_object(parent, key: str, h5py, where: str) -> None:
    """Refuse a member that is a soft or external link, not an object of this file."""
    link = parent.get(key, getlink=True)
    if not isinstance(link, h5py.HardLink):
        kind = {"SoftLink": "a soft link", "ExternalLink": "an external link"}.get(
            type(link).__name__, type(link).__name__)
        raise InputDataError(f"{where}: {parent.name.rstrip('/')}/{key} is {kind} (armrl "
                             "reads only the file's own objects)")


def _data_set(group, name: str, key: str, h5py, where: str):
    """``group[key]``: a numeric dataset stored in this file (not a group, a link, a
    virtual dataset or one whose data lives in external raw files)."""
    here = f"{where}: main_data.hdf5: {name}/{key}"
    if key not in group:
        raise InputDataError(f"{here}: missing")
    _own_object(group, key, h5py, f"{where}: main_data.hdf5")
    data = group[key]
    if not isinstance(data, h5py.Dataset):
        raise InputDataError(f"{here}: a group, not a dataset (Dict observations are not "
                             "supported)")
    if data.is_virtual or data.external:
        raise InputDataError(f"{here}: its data lives in other files (a virtual or external "
                             "dataset); armrl reads only the file's own data")
    if data.dtype.kind not in "biuf" or data.ndim not in (1, 2):
        raise InputDataError(f"{here}: {data.dtype} of shape {data.shape}, not numbers in "
                             "rows")
    return data


def _int_attr(group, key: str, default: int, where: str) -> int:
    """An integer attribute of an episode group (``default`` if absent)."""
    value = group.attrs.get(key, default)
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InputDataError(f"{where}: main_data.hdf5: {group.name.lstrip('/')} attribute "
                             f"'{key}' is {value!r}, not an integer")
    return int(value)


def _array(tables: pa.Table | dict, key: str, width: int | None, where: str) -> np.ndarray:
    if isinstance(tables, dict):
        values = tables[key]
    else:
        column = tables.column(key).combine_chunks()
        if width is not None:
            if not pa.types.is_fixed_size_list(column.type):
                raise InputDataError(f"{where}: column '{key}' is {column.type}, not a flat Box")
            if column.type.list_size != width:
                raise InputDataError(f"{where}: column '{key}': {column.type.list_size} values "
                                     f"per row, where the metadata's space declares {width}")
            column = column.flatten()
        values = column.to_numpy(zero_copy_only=False)
    values = np.asarray(values, dtype=np.float64 if width is not None or key == "rewards"
                        else bool)
    if width is not None and (values.size % width or (values.ndim == 2
                                                      and values.shape[1] != width)):
        raise InputDataError(f"{where}: column '{key}': {values.size} values are not rows of "
                             f"the declared space's {width}")
    return values.reshape(-1, width) if width is not None else values.reshape(-1)


def _columns(episodes: np.ndarray, tables: pa.Table | dict, obs_space: dict,
             act_space: dict, where: str) -> dict[str, np.ndarray]:
    """Transition columns from every episode's rows (observations T + 1 per episode)."""
    obs = _array(tables, "observations", len(obs_space["low"]), where)
    act = _array(tables, "actions", len(act_space["low"]), where)
    lengths = episodes[:, 1] + 1
    wrong = (episodes[:, 2] != lengths) | (episodes[:, 1] < 1)
    if wrong.any():
        bad = int(np.flatnonzero(wrong)[0])
        raise InputDataError(f"{where}: episode {episodes[bad, 0]}: {episodes[bad, 2]} "
                             f"observations for {episodes[bad, 1]} steps (expected steps + 1, "
                             "steps >= 1)")
    step_rows, next_rows, episode, step = observation_rows(episodes[:, 1])
    last = np.flatnonzero(~step_rows)
    columns = {"s": obs[step_rows], "s2": obs[next_rows], "a": act[step_rows],
               "r": _array(tables, "rewards", None, where)[step_rows],
               "terminated": _array(tables, "terminations", None, where)[step_rows],
               "truncated": _array(tables, "truncations", None, where)[step_rows]}
    for key in ("s", "a", "r"):
        values = columns[key].reshape(len(episode), -1)
        bad = ~np.isfinite(values) & ~(np.isnan(values) if key == "r" else False)
        if bad.any():
            row = int(np.flatnonzero(bad.any(axis=1))[0])
            name = {"s": "observations", "a": "actions", "r": "rewards"}[key]
            raise InputDataError(f"{where}: episode {episodes[episode[row], 0]}, step "
                                 f"{row - np.searchsorted(episode, episode[row])}, '{name}': "
                                 "non-finite value")
    if not np.isfinite(columns["s2"]).all():
        e = int(np.flatnonzero(~np.isfinite(obs[last]).all(axis=1))[0])
        raise InputDataError(f"{where}: episode {episodes[e, 0]}, the last observation: "
                             "non-finite value")
    columns["episode"], columns["step"] = episode, step
    return columns


def observation_rows(steps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray]:
    """For episodes of ``steps`` steps stored as ``steps + 1`` observations each, one
    after the other: the masks of the observations that are a step's ``s`` and its
    ``s2``, and each step's episode (0, 1, ...) and index within it."""
    steps = np.asarray(steps, dtype=np.int64)
    last = np.cumsum(steps + 1) - 1
    s_rows, s2_rows = np.ones(last[-1] + 1, dtype=bool), np.ones(last[-1] + 1, dtype=bool)
    s_rows[last] = False
    s2_rows[np.r_[0, last[:-1] + 1]] = False
    episode = np.repeat(np.arange(len(steps)), steps)
    return s_rows, s2_rows, episode, np.arange(len(episode)) - np.repeat(
        np.r_[0, np.cumsum(steps[:-1])], steps)


def _domain(meta: dict, where: str, d_s: int, d_a: int
            ) -> tuple[str, dict, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Domain, params and (state, action) names: the ``armrl`` key, else the env spec."""
    gym_names = (tuple(f"o{i}" for i in range(d_s)), tuple(f"u{i}" for i in range(d_a)))
    known, spec = _meta_json(meta, ARMRL_KEY, where), _meta_json(meta, "env_spec", where)
    if known is not None:
        domain, params = known.get("domain", ""), known.get("params", {})
        names = (tuple(known.get("state_names", ())), tuple(known.get("action_names", ())))
        if (len(names[0]), len(names[1])) != (d_s, d_a) or not isinstance(params, dict) \
                or not isinstance(domain, str) \
                or not all(isinstance(n, str) for n in names[0] + names[1]):
            raise InputDataError(f"{where}: metadata '{ARMRL_KEY}' does not fit the spaces")
    elif spec is not None:
        kwargs = spec.get("kwargs") or {}
        if not isinstance(kwargs, dict):
            raise InputDataError(f"{where}: metadata 'env_spec': 'kwargs' is not an object")
        domain, params, names = f"gym:{spec.get('id')}", dict(kwargs), gym_names
    else:
        domain, params, names = "", {}, gym_names
    if domain and not is_plain_domain(domain):
        raise InputDataError(f"{where}: environment {domain!r}: expected {PLAIN_DOMAIN_RULE}")
    return domain, params, names


# -- writing ---------------------------------------------------------------------------

def episode_rows(tr: Transitions, where: str) -> list[np.ndarray]:
    """The rows of each episode, in file order: each episode's rows together, one step
    after another, each row's ``s2`` the next row's ``s`` (Minari stores each
    observation once); a one-line refusal otherwise."""
    if not len(tr):
        raise InputDataError(f"{where}: no transitions to export")
    cuts = np.flatnonzero(np.diff(tr.episode)) + 1
    groups = np.split(np.arange(len(tr)), cuts)
    if len(groups) != len(np.unique(tr.episode)):
        seen = tr.episode[np.r_[0, cuts]]
        values, counts = np.unique(seen, return_counts=True)
        raise InputDataError(f"{where}: the rows of episode {values[counts > 1][0]} are not "
                             "together")
    same = np.all(tr.s2[:-1] == tr.s[1:], axis=1)
    same[cuts - 1] = True  # across episodes nothing is required
    if not same.all():
        row = int(np.flatnonzero(~same)[0])
        raise InputDataError(f"{where}: row {row}: s2 is not the next row's s (Minari stores "
                             "each observation once)")
    return groups


def write_minari(tr: Transitions, dataset_id: str, root: Path, data_format: str,
                 spaces: tuple[Any, Any], env_spec: Any, where: str) -> Path:
    """Write ``tr`` as the Minari dataset ``root/dataset_id`` (atomically: it appears
    whole or not at all); ``spaces`` are Gymnasium Boxes, ``env_spec`` a Gymnasium
    EnvSpec or None.  Returns the dataset folder."""
    minari = _minari()
    from minari.data_collector import EpisodeBuffer

    groups = episode_rows(tr, where)
    if tr.extra:
        raise InputDataError(f"{where}: column '{next(iter(tr.extra))}': extra columns cannot "
                             "be exported to Minari")
    target = root / check_dataset_id(dataset_id)
    blocker = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
    if blocker is not None:
        raise InputDataError(f"{blocker}: not a folder, so the dataset {dataset_id} cannot "
                             f"be written under {root}; give a datasets folder (--root)")
    if target.exists():
        raise InputDataError(f"{target}: exists; give another --dataset-id or remove it")
    ids = [int(tr.episode[rows[0]]) for rows in groups]
    known = {"domain": tr.domain, "params": tr.params, "state_names": list(tr.state_names),
             "action_names": list(tr.action_names),
             "episodes": None if ids == list(range(len(ids))) else ids}
    # minari writes the first episode (and every one for HDF5) and the metadata; the
    # other episodes are written here in its Arrow / Parquet layout, in one pass (minari
    # re-measures the whole folder after each episode: hours for 5000 episodes)
    through_minari = groups if data_format == "hdf5" else groups[:1]
    buffers = [EpisodeBuffer(id=i, observations=np.vstack([tr.s[rows], tr.s2[rows[-1:]]]),
                             actions=tr.a[rows], rewards=tr.r[rows],
                             terminations=tr.terminated[rows], truncations=tr.truncated[rows])
               for i, rows in enumerate(through_minari)]
    with atomic_dir(target) as tmp, _datasets_path(tmp.resolve() / ".minari"), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")  # minari's advice on authors and permalinks
        try:
            dataset = minari.create_dataset_from_buffers(
                dataset_id, buffers, env=env_spec, observation_space=spaces[0],
                action_space=spaces[1], data_format=data_format, algorithm_name="armrl",
                description=f"armrl transitions of {tr.domain or 'no domain'}")
        except ImportError as exc:  # hdf5 without h5py
            raise ParameterError(f"--format {data_format}: {exc}") from None
        if len(through_minari) < len(groups):
            _write_episodes(tr, groups, 1, dataset.storage.data_path, data_format)
        dataset.storage.update_metadata({
            ARMRL_KEY: json.dumps(known, sort_keys=True), "total_episodes": len(groups),
            "total_steps": len(tr), "dataset_size": _size_mb(dataset.storage.data_path)})
        made = tmp / ".minari" / dataset_id
        for item in made.iterdir():
            os.replace(item, tmp / item.name)
        namespace = tmp / ".minari" / dataset_id.rsplit("/", 1)[0] / "namespace_metadata.json"
        if "/" in dataset_id and namespace.is_file() and not (target.parent / namespace.name
                                                              ).exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(namespace, target.parent / namespace.name)
        shutil.rmtree(tmp / ".minari")
    return target


def _write_episodes(tr: Transitions, groups: list[np.ndarray], first: int, data: Path,
                    data_format: str) -> None:
    """Episodes ``first..`` of ``groups`` in Minari's per-episode layout (the
    module docstring): each T steps as T + 1 rows, the last padded with zeros."""
    rows = np.concatenate(groups[first:])
    ends = np.cumsum([len(g) for g in groups[first:]])  # where each episode's pad row goes
    obs = np.insert(tr.s[rows], ends, tr.s2[rows[ends - 1]], axis=0)

    def padded(x: np.ndarray) -> np.ndarray:
        return np.insert(x[rows], ends, np.zeros_like(x[:1]), axis=0)

    def vectors(x: np.ndarray) -> pa.Array:
        return pa.FixedSizeListArray.from_arrays(pa.array(x.ravel()), x.shape[1])

    episode = np.repeat(np.arange(first, len(groups), dtype=np.int32),
                        [len(g) + 1 for g in groups[first:]])
    table = pa.table({"episode_id": episode, "observations": vectors(obs),
                      "actions": vectors(padded(tr.a)), "rewards": padded(tr.r),
                      "terminations": padded(tr.terminated),
                      "truncations": padded(tr.truncated)})
    pads.write_dataset(table, data, format=data_format, partitioning=["episode_id"],
                       existing_data_behavior="overwrite_or_ignore", preserve_order=True,
                       max_partitions=len(groups) + 1, max_open_files=len(groups) + 1)
    for i in range(first, len(groups)):
        (data / str(i) / "metadata.json").write_text(
            json.dumps({"id": i, "total_steps": len(groups[i])}))


def _size_mb(folder: Path) -> float:
    """The size of what is under ``folder`` in MB, as minari's ``get_size`` gives it
    (files and folders)."""
    size = sum(os.path.getsize(os.path.join(top, f)) for top, dirs, files in os.walk(folder)
               for f in files + dirs)
    return float(np.round(size / 1e6, 1))


def _minari() -> Any:
    try:
        import minari
    except ImportError as exc:  # minari 0.5 also imports Pillow, which it does not declare
        raise ParameterError(f"armrl export needs the minari package ({exc}); pip install "
                             "'armrl[minari]'") from None
    return minari


@contextmanager
def _datasets_path(path: Path):
    """``MINARI_DATASETS_PATH`` set to ``path`` for the block (minari writes there)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH")
        else:
            os.environ["MINARI_DATASETS_PATH"] = old
