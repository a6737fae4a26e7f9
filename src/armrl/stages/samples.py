"""Transition inputs shared by the stages that read stored samples (fqi, models, match).

The rewards such a stage uses are chosen by its ``reward`` input, one vocabulary for
these stages: a reward artifact (from ``irl``), the word ``"true"`` (the domain's true
reward, recomputed from each transition; also what an unbound input means), or
``"own"`` (the rewards stored in the samples, every one of which must then be known).
A manifest binds the input to an artifact or leaves it unbound; the words are given
on the command line.  Recomputing is the default because demonstrations carry
no reward (``preprocess`` stores NaN) while simulator samples store exactly the true
reward, so ``"true"`` works on both.

Every transitions input read here passes the degenerate-input rules of
:func:`warn_degenerate` (docs/design.md §3.1, "Degenerate inputs").
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from armrl.envs.registry import make_env, task_params
from armrl.errors import ArmrlWarning, InputDataError, ParameterError
from armrl.io.provenance import of_env
from armrl.io.transitions import Transitions, concat_transitions, read_transitions

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv

REWARD_WORDS = ("true", "own")
REWARD_HELP = ("rewards: a reward artifact, 'true' (the domain's true reward; the default) "
               "or 'own' (the samples' stored rewards)")


def read_samples(paths: Sequence[str | os.PathLike]) -> Transitions:
    """Join transition files (episode ids renumbered), checking they come from one domain
    and hold at least one row between them."""
    if not paths:
        raise InputDataError("no transitions given (--samples)")
    parts = [checked_transitions(p) for p in paths]
    for path, part in zip(paths[1:], parts[1:], strict=True):
        _same_task(parts[0], part, str(paths[0]), str(path))
    tr = concat_transitions(parts, [str(p) for p in paths])
    if not tr.domain:
        raise InputDataError(f"{paths[0]}: metadata names no domain")
    if not len(tr):
        raise InputDataError(f"{paths[0]}: no transitions (0 rows)")
    return tr


def _same_task(first: Transitions, other: Transitions, first_name: str, name: str) -> None:
    """Refuse joining transitions of two tasks of one domain: the joined file keeps the
    first's parameters, so the other's true rewards would be recomputed on the wrong task.
    (Files of several tasks carry per-row task columns: :func:`true_rewards` judges them.)"""
    if not (first.domain and first.domain == other.domain) or \
            "tasks" in first.params or "tasks" in other.params:
        return
    try:
        mine = task_params(first.domain, first.params)
        theirs = task_params(other.domain, other.params)
    except ParameterError as exc:  # an empty file's metadata is not checked on reading
        raise InputDataError(f"{first_name} or {name}: metadata: {exc}") from None
    for key in sorted(set(mine) | set(theirs)):
        if mine.get(key) != theirs.get(key):
            raise InputDataError(
                f"{name}: a task with {key} = {theirs.get(key)!r}, {first_name} one with "
                f"{key} = {mine.get(key)!r}: transitions of two tasks cannot be joined (the "
                "joined file has one task's rewards and ends); give one task's files")


def read_demonstrations(paths: Sequence[str | os.PathLike], states: Sequence[str]
                        ) -> Transitions:
    """A task's demonstrations (the ``expert`` input of ``learn`` and ``models``): at
    least one row, over the state variables ``states`` of the task they are for."""
    tr = read_samples(paths)
    if tuple(tr.state_names) != tuple(states):
        raise InputDataError(f"{paths[0]}: demonstrations of domain {tr.domain!r} over states "
                             f"({', '.join(tr.state_names)}); this task's are "
                             f"({', '.join(states)})")
    return tr


def checked_transitions(path: str | os.PathLike) -> Transitions:
    """A transitions file, read and passed through :func:`warn_degenerate` (its domain
    made, so an unknown one is named with the file)."""
    tr = read_transitions(path)
    try:
        warn_degenerate(tr, str(path))
    except ParameterError as exc:  # the metadata's domain or parameters
        raise InputDataError(f"{path}: metadata: {exc}") from None
    return tr


def warn_degenerate(tr: Transitions, where: str) -> None:
    """Warn (one line naming ``where``) of transitions that are probably not what the user
    meant: every row duplicated (a file joined with itself), or states far outside the
    domain's bounds (by more than the bounds' width: another domain's or unit's states).

    Rows repeat legitimately when every episode starts from one state: a deterministic
    policy's episodes from one start are all the same episode (Fig. 7.4's zero-start
    rollouts); such a file is not warned of."""
    if len(tr) >= 2:
        _, counts = np.unique(np.column_stack([tr.s, tr.a, tr.s2]), axis=0,
                              return_counts=True)
        if counts.min() >= 2 and not _one_start(tr):
            warnings.warn(f"{where}: every row appears at least twice ({len(counts)} "
                          f"distinct of {len(tr)}): a file joined with itself?", ArmrlWarning,
                          stacklevel=2)
    if tr.domain and len(tr):
        _warn_far_states(tr, samples_env(tr), where)


def _one_start(tr: Transitions) -> bool:
    """Every episode's first row starts from the same state."""
    first = np.unique(tr.episode, return_index=True)[1]
    return len(np.unique(tr.s[first], axis=0)) == 1


def _warn_far_states(tr: Transitions, env: ArmrlEnv, where: str) -> None:
    low, high = env.observation_space.low, env.observation_space.high
    width = high - low
    bounded = np.isfinite(width)
    if not bounded.any():
        return
    s = tr.s[:, bounded]
    far = (s < (low - width)[bounded]) | (s > (high + width)[bounded])
    if far.any():
        j = int(np.flatnonzero(far.any(axis=0))[0])
        name = np.asarray(tr.state_names)[bounded][j]
        warnings.warn(f"{where}: {int(far.any(axis=1).sum())} of {len(tr)} states lie far "
                      f"outside the {tr.domain} domain's bounds (e.g. {name} beyond "
                      f"[{low[bounded][j]:g}, {high[bounded][j]:g}] by more than its "
                      "width): states of another domain or unit?", ArmrlWarning, stacklevel=3)


def samples_env(tr: Transitions) -> ArmrlEnv:
    """The environment the samples come from (their metadata; of a file of several tasks,
    the parameters they share, the others at their defaults)."""
    return make_env(tr.domain, **{k: v for k, v in tr.params.items() if k != "tasks"})


def true_rewards(tr: Transitions, where: str) -> np.ndarray:
    """The domain's true reward of every row, from the row's own task: a file of one task
    from its metadata; a file of several (metadata ``tasks``, as ``preprocess`` writes
    demonstrations it did not split) from each row's task columns (``goal``,
    ``resistance``).  A row of no listed task, or a file without those columns, is
    refused naming ``where``."""
    tasks = tr.params.get("tasks")
    if not tasks:
        env = samples_env(tr)
        return (env.outcome(tr.s, tr.a, tr.s2)[0] if env.recomputes_reward
                else recorded_rewards(tr, env, where))
    keys = sorted({key for task in tasks for key in task})
    missing = [key for key in keys if key not in tr.extra]
    if missing:
        raise InputDataError(f"{where}: transitions of {len(tasks)} tasks (metadata 'tasks') "
                             f"without the per-row column '{missing[0]}': each row's true "
                             "reward cannot be recomputed; split the file (preprocess "
                             f"--split-by {','.join(keys)}) or give a reward artifact")
    shared = {k: v for k, v in tr.params.items() if k != "tasks"}
    r, done = np.empty(len(tr)), np.zeros(len(tr), dtype=bool)
    for task in tasks:
        rows = np.logical_and.reduce([tr.extra[key] == value for key, value in task.items()])
        env = make_env(tr.domain, **{**shared, **task})
        r[rows] = env.outcome(tr.s[rows], tr.a[rows], tr.s2[rows])[0]
        done |= rows
    stray = np.flatnonzero(~done)
    if stray.size:
        raise InputDataError(f"{where}: row {stray[0]}: its task columns "
                             f"({', '.join(f'{k}={tr.extra[k][stray[0]]}' for k in keys)}) "
                             "name none of the metadata's 'tasks'")
    return r


def recorded_rewards(tr: Transitions, env: ArmrlEnv, where: str) -> np.ndarray:
    """The true reward of a task armrl cannot recompute from (s, a, s'): the rewards its
    environment returned while armrl sampled the file (said in a warning); a file without
    them (an import, a relabelling, demonstrations) is refused naming ``where``."""
    if tr.reward_source != "environment" or not np.isfinite(tr.r).all():
        raise InputDataError(f"{where}: reward 'true': {env.name}'s reward cannot be "
                             "recomputed from (s, a, s'), and this file's rewards are not "
                             "ones the environment returned while armrl sampled it; give "
                             "'own' (its stored rewards) or a reward artifact")
    warnings.warn(f"{where}: {env.name}'s true reward cannot be recomputed from (s, a, s'): "
                  "the rewards the environment returned while armrl sampled this file are "
                  "used", ArmrlWarning, stacklevel=3)
    return tr.r


def rewards_for(samples: Transitions, env: ArmrlEnv, reward: str | os.PathLike | None,
                where: str) -> np.ndarray:
    """The rewards of ``samples`` chosen by a ``reward`` input (module docstring)."""
    if reward is None or str(reward) == "true":
        return true_rewards(samples, where)
    if str(reward) == "own":
        missing = np.flatnonzero(~np.isfinite(samples.r))
        if missing.size:
            raise InputDataError(f"{where}: row {missing[0]}, column 'r': unknown reward; give "
                                 "a reward artifact or 'true' to relabel")
        return samples.r
    from armrl.rl.reward import load_reward

    return load_reward(reward, of_env(env)).reward(samples.s, samples.a)
