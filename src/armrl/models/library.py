"""A model library (thesis §6.3.2, Alg. 6.3, 6.4): lists of transition and reward models.

On disk, a folder::

    LIB/index.json                 what is in it (the only file readers trust)
    LIB/<name>.transition.joblib   a transition model (artifact, hash-checked)
    LIB/<name>.samples.parquet     the transitions it was made from (FQI uses them)
    LIB/<name>.reward.joblib       a reward model
    LIB/<name>.demonstration.joblib  where the task's demonstrations ended (beyond the
                                   thesis: :mod:`armrl.models.demonstration`)
    LIB/<name>.policy.joblib       the task's best policy (the fixed-reward shortcut, §6.4)

A policy is opaque here: the library saves what its ``to_data()`` gives as a
``"policy"`` artifact and hands back the file (:meth:`Library.policy_path`);
:mod:`armrl.transfer` loads it as a policy.

Every update writes a whole new folder beside the old one and swaps it in
(:func:`armrl.io.atomic.atomic_dir`), holding the library's lock
(:func:`library_lock`): concurrent updates wait for each other, and a kill at any
moment leaves the old library or the new one, which the next command that
opens it finds (an interrupted swap is recovered at open, under the lock).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from armrl import __version__
from armrl.errors import ArtifactError, InputDataError, ParameterError
from armrl.io.artifacts import load_artifact, save_artifact
from armrl.io.atomic import atomic_dir, atomic_write_text, remove_leftovers, swap_interrupted
from armrl.io.lockfile import hold_lock, lock_beside
from armrl.io.names import SAFE_NAME_RULE, is_safe_name
from armrl.io.provenance import KEY as PROVENANCE_KEY
from armrl.io.provenance import check_domain, of_transitions, recorded
from armrl.io.transitions import Transitions, read_transitions, write_transitions
from armrl.models.demonstration import DemonstrationModel
from armrl.models.model import TaskModel

INDEX = "index.json"
INDEX_SCHEMA = 1
LISTS: dict[str, type] = {"transition": TaskModel, "reward": TaskModel,
                          "demonstration": DemonstrationModel}
"""The library's lists and the model each holds (an index written before the
demonstration list has none: it reads as empty)."""
KINDS = tuple(LISTS)
AnyModel = TaskModel | DemonstrationModel


class PolicyData(Protocol):
    """A task's policy as the library sees it: plain data to save (with key ``"type"``)."""

    def to_data(self) -> dict:
        """Plain data for a ``"policy"`` artifact."""


@dataclass
class Entry:
    """One model of a list: its name, files and what made it."""

    name: str
    kind: str
    n_samples: int
    source: dict = field(default_factory=dict)
    policy: bool = False

    def model_file(self) -> str:
        return f"{self.name}.{self.kind}.joblib"

    def samples_file(self) -> str:
        return f"{self.name}.samples.parquet"

    def policy_file(self) -> str:
        return f"{self.name}.policy.joblib"


@dataclass
class Library:
    """The lists of a library folder (models are loaded when asked for)."""

    folder: Path
    max_size: dict[str, int]
    fixed_reward: bool
    entries: dict[str, list[Entry]]
    domain: dict | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    def check_domain(self, found: dict, where: str | None = None,
                     what: str = "samples") -> None:
        """Refuse what is not of the library's domain (:mod:`armrl.io.provenance`):
        ``found``, named ``where``; without ``where``, the library is what is checked
        against the command's domain ``found``.  A library that records none (written
        before armrl recorded provenance, with no stored samples) is used unchecked."""
        if where is not None and self.domain is not None:
            check_domain(where, what, self.domain, found, against="the library's domain")
        elif where is None:
            check_domain(str(self.folder), "the model library", found, self.domain)

    def model(self, entry: Entry) -> AnyModel:
        """The model of an entry (loaded once, hash-checked)."""
        key = entry.model_file()
        if key not in self._cache:
            art = load_artifact(self.folder / key, kind=f"{entry.kind}_model")
            self._cache[key] = LISTS[entry.kind].from_data(art.data)
        return self._cache[key]

    def samples(self, entry: Entry) -> Transitions:
        """The transitions a transition model was made from."""
        return read_transitions(self.folder / entry.samples_file())

    def policy_path(self, entry: Entry) -> Path | None:
        """The ``"policy"`` artifact of the task's best policy, if stored with the entry."""
        return self.folder / entry.policy_file() if entry.policy else None


def create_library(folder: str | os.PathLike, max_size: int = 10,
                   fixed_reward: bool = False) -> Library:
    """A new, empty library in memory (written by the first :func:`add_models`)."""
    if max_size < 1:
        raise ParameterError(f"max_size: must be >= 1, got {max_size}")
    return Library(Path(folder), {k: max_size for k in KINDS}, fixed_reward,
                   {k: [] for k in KINDS})


@contextlib.contextmanager
def library_lock(folder: str | os.PathLike) -> Iterator[None]:
    """Hold a library's lock (waiting for another holder), what a killed writer left
    recovered (its swap) or deleted (its temporary folder): what reads a library to write
    it anew runs inside (not reentrant)."""
    folder = Path(folder)
    with hold_lock(lock_beside(folder), f"{folder}: model library", wait=True):
        remove_leftovers(folder.parent, of=folder.name)
        yield


def open_library(folder: str | os.PathLike) -> Library:
    """Read a library's index; InputDataError naming the field if it is corrupt."""
    folder = Path(folder)
    path = folder / INDEX
    if not path.is_file() and swap_interrupted(folder):
        with library_lock(folder):  # a kill mid-swap, or a swap under way: wait for its writer
            pass
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputDataError(f"{folder}: not a model library (no {INDEX})") from None
    except (OSError, ValueError) as exc:
        raise InputDataError(f"{path}: corrupt library index ({exc})") from exc
    lib = Library(folder, *_checked_index(doc, path), recorded(doc, str(path)))
    for kind, items in lib.entries.items():
        for i, entry in enumerate(items):
            if not isinstance(entry.name, str) or not is_safe_name(entry.name):
                # an index is data: a name must not lead out of the folder (../../x)
                raise InputDataError(f"{path}: lists.{kind}[{i}].name: {entry.name!r} is not "
                                     f"a safe name ({SAFE_NAME_RULE})")
            if entry.kind != kind:
                raise InputDataError(f"{path}: lists.{kind}[{i}].kind: {entry.kind!r} in the "
                                     f"{kind} list")
            if not (folder / entry.model_file()).is_file():
                raise InputDataError(f"{path}: lists.{kind}: model file {entry.model_file()} "
                                     "is missing")
    if lib.domain is None and lib.entries["transition"]:  # an index from before provenance
        lib.domain = of_transitions(lib.samples(lib.entries["transition"][0]))
    return lib


_ENTRY_TYPES = {"name": str, "kind": str, "n_samples": int, "source": dict, "policy": bool}


def _checked_index(doc, path: Path) -> tuple[dict[str, int], bool, dict[str, list[Entry]]]:
    """``max_size``, ``fixed_reward`` and the lists of an index, each checked for its JSON
    kind and value (an index is data: a size it cannot hold would evict models, a null list
    or a twice-listed model would corrupt the next write); InputDataError naming the field."""
    def bad(field: str, why: str) -> InputDataError:
        return InputDataError(f"{path}: corrupt library index: {field}: {why}")

    if not isinstance(doc, dict):
        raise bad("the index", f"expected a JSON object, got {type(doc).__name__}")
    schema = doc.get("schema")
    if not isinstance(schema, int) or isinstance(schema, bool):
        raise bad("schema", f"expected an integer, got {schema!r}")
    if schema > INDEX_SCHEMA:
        raise InputDataError(f"{path}: schema {schema} is newer than this armrl")
    sizes, lists = doc.get("max_size"), doc.get("lists")
    if not isinstance(sizes, dict) or "transition" not in sizes:
        raise bad("max_size", f"expected an object with a 'transition' size, got {sizes!r}")
    if not isinstance(lists, dict):
        raise bad("lists", f"expected an object, got {lists!r}")
    if not isinstance(doc.get("fixed_reward"), bool):
        raise bad("fixed_reward", f"expected true or false, got {doc.get('fixed_reward')!r}")
    max_size, entries = {}, {}
    for kind in KINDS:
        size = sizes.get(kind, sizes["transition"])
        if not isinstance(size, int) or isinstance(size, bool) or size < 1:
            raise bad(f"max_size.{kind}", f"expected an integer >= 1, got {size!r}")
        items = lists.get(kind, [])
        if not isinstance(items, list):
            raise bad(f"lists.{kind}", f"expected a list, got {items!r}")
        if len(items) > size:
            raise bad(f"lists.{kind}", f"{len(items)} models, more than its max_size {size}")
        for i, item in enumerate(items):
            _check_entry(item, f"lists.{kind}[{i}]", bad)
        names = [item["name"] for item in items]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise bad(f"lists.{kind}", f"lists {twice[0]!r} twice")
        max_size[kind], entries[kind] = size, [Entry(**item) for item in items]
    return max_size, doc["fixed_reward"], entries


def _check_entry(item, where: str, bad) -> None:
    """One entry of a list: an object of :data:`_ENTRY_TYPES` (name, kind, n_samples >= 0,
    source, policy; the name and kind are checked against the folder by the caller)."""
    if not isinstance(item, dict):
        raise bad(where, f"expected an object, got {item!r}")
    unknown = sorted(set(item) - set(_ENTRY_TYPES))
    if unknown or not {"name", "kind", "n_samples"} <= set(item):
        raise bad(where, f"expected the keys {', '.join(_ENTRY_TYPES)}, got {sorted(item)}")
    for key, kind in _ENTRY_TYPES.items():
        value = item.get(key)
        if key in item and key != "name" and (not isinstance(value, kind) or (
                kind is int and isinstance(value, bool))):
            raise bad(f"{where}.{key}", f"expected {kind.__name__}, got {value!r}")
    if item["n_samples"] < 0:
        raise bad(f"{where}.n_samples", f"expected >= 0, got {item['n_samples']}")


def open_or_create(folder: str | os.PathLike, max_size: int = 10,
                   fixed_reward: bool = False) -> Library:
    """The library in ``folder``, or a new one if the folder holds none."""
    if (Path(folder) / INDEX).is_file():
        return open_library(folder)
    if Path(folder).exists() and any(Path(folder).iterdir()):
        raise InputDataError(f"{folder}: exists and is not a model library")
    return create_library(folder, max_size, fixed_reward)


@dataclass
class NewModel:
    """A model to add, with the batch it was fitted on (kept beside a transition model,
    for FQI on a match) and, optionally, its task's best policy."""

    name: str
    model: AnyModel
    batch: Transitions
    policy: PolicyData | None = None
    source: dict = field(default_factory=dict)


def add_models(lib: Library, new: list[NewModel], out: str | os.PathLike | None = None
               ) -> tuple[Library, list[str]]:
    """Alg. 6.4: append each model to its list, or, if the list is full, evict the model
    most similar to the new one (the best score of the new model's training batch).

    Writes the updated library to ``out`` (default: in place) atomically; returns it and
    one line per change.
    """
    out = Path(out or lib.folder)
    _refuse_foreign_files(lib, out)
    for item in new:
        lib.check_domain(of_transitions(item.batch), f"model {item.name!r}")
    if lib.domain is None and new:
        lib.domain = of_transitions(new[0].batch)
    entries = {k: list(v) for k, v in lib.entries.items()}
    notes = []
    for item in new:
        kind = item.model.kind
        if not is_safe_name(item.name):
            raise ParameterError(f"name: {item.name!r} is not a safe name ({SAFE_NAME_RULE})")
        if any(e.name == item.name for e in entries[kind]):
            raise ParameterError(f"name: the {kind} list already holds {item.name!r}")
        entry = Entry(item.name, kind, item.model.n_train, item.source,
                      policy=item.policy is not None)
        if len(entries[kind]) < lib.max_size[kind]:
            entries[kind].append(entry)
            notes.append(f"{kind} list: added {item.name} ({len(entries[kind])}/"
                         f"{lib.max_size[kind]})")
            continue
        scores = [lib.model(e).score(item.batch) for e in entries[kind]]
        victim = int(np.argmax(scores))
        notes.append(f"{kind} list full: {item.name} replaces {entries[kind][victim].name}, "
                     f"the most similar (score {scores[victim]:.3f})")
        entries[kind][victim] = entry
    _write(lib, entries, new, out)
    return open_library(out), notes


def _refuse_foreign_files(lib: Library, out: Path) -> None:
    """An update swaps in a whole new folder, so a file of ``out`` (the library's own
    folder, updated in place) that its index does not own would be deleted: refuse it."""
    if not (out / INDEX).is_file() or out.resolve() != lib.folder.resolve():
        return
    owned = {INDEX}
    for items in lib.entries.values():
        for e in items:
            owned |= {e.model_file(), e.model_file() + ".json", e.samples_file(),
                      e.policy_file(), e.policy_file() + ".json"}
    foreign = sorted(p.name for p in out.iterdir() if p.name not in owned)
    if foreign:
        raise InputDataError(f"{out / foreign[0]}: not a file of the model library (its index "
                             "does not own it), and updating the library would delete it; "
                             "move it out of the library's folder")


def _write(lib: Library, entries: dict[str, list[Entry]], new: list[NewModel],
           out: Path) -> None:
    """The whole new folder, swapped in at once (evicted models are not carried over)."""
    keep = {e.name + "." + e.kind for items in entries.values() for e in items}
    with atomic_dir(out) as tmp:
        if (lib.folder / INDEX).is_file():
            for items in lib.entries.values():
                for e in items:
                    if e.name + "." + e.kind in keep:
                        _link_entry(lib.folder, tmp, e)
        for item in new:
            entry = Entry(item.name, item.model.kind, 0)
            made_on = of_transitions(item.batch)
            save_artifact(tmp / entry.model_file(), item.model.to_data(),
                          kind=f"{item.model.kind}_model", params=item.source,
                          provenance=made_on)
            if item.model.kind == "transition":
                write_transitions(tmp / entry.samples_file(), item.batch)
            if item.policy is not None:
                save_artifact(tmp / entry.policy_file(), item.policy.to_data(), kind="policy",
                              params=item.source, provenance=made_on)
        doc = {"schema": INDEX_SCHEMA, "armrl_version": __version__,
               "fixed_reward": lib.fixed_reward, "max_size": lib.max_size,
               "lists": {k: [e.__dict__ for e in v] for k, v in entries.items()},
               PROVENANCE_KEY: lib.domain}
        atomic_write_text(tmp / INDEX, json.dumps(doc, indent=2, sort_keys=True) + "\n")


def _link_entry(src: Path, dst: Path, entry: Entry) -> None:
    """Carry an entry's files into the new folder (hard links; copies across devices)."""
    names = [entry.model_file(), entry.model_file() + ".json"]
    if entry.kind == "transition":
        names.append(entry.samples_file())
    if entry.policy:
        names += [entry.policy_file(), entry.policy_file() + ".json"]
    for name in names:
        if not (src / name).is_file():
            if name.endswith(".json") or name == entry.samples_file():
                continue
            raise ArtifactError(f"{src / name}: library file missing")
        try:
            os.link(src / name, dst / name)
        except OSError:
            shutil.copy2(src / name, dst / name)
