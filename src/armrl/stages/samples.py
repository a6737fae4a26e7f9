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

import numpy as np

from armrl.envs import make_env
from armrl.envs.core import ArmrlEnv
from armrl.errors import ArmrlWarning, InputDataError, ParameterError
from armrl.io.provenance import of_env
from armrl.io.transitions import Transitions, concat_transitions, read_transitions
from armrl.rl.reward import load_reward

REWARD_WORDS = ("true", "own")
REWARD_HELP = ("rewards: a reward artifact, 'true' (the domain's true reward; the default) "
               "or 'own' (the samples' stored rewards)")


def read_samples(paths: Sequence[str | os.PathLike]) -> Transitions:
    """Join transition files (episode ids renumbered), checking they come from one domain
    and hold at least one row between them."""
    if not paths:
        raise InputDataError("no transitions given (--samples)")
    tr = concat_transitions([checked_transitions(p) for p in paths], [str(p) for p in paths])
    if not tr.domain:
        raise InputDataError(f"{paths[0]}: metadata names no domain")
    if not len(tr):
        raise InputDataError(f"{paths[0]}: no transitions (0 rows)")
    return tr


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
    domain's bounds (by more than the bounds' width: another domain's or unit's states)."""
    if len(tr) >= 2:
        _, counts = np.unique(np.column_stack([tr.s, tr.a, tr.s2]), axis=0,
                              return_counts=True)
        if counts.min() >= 2:
            warnings.warn(f"{where}: every row appears at least twice ({len(counts)} "
                          f"distinct of {len(tr)}): a file joined with itself?", ArmrlWarning,
                          stacklevel=2)
    if tr.domain and len(tr):
        _warn_far_states(tr, samples_env(tr), where)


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
    """The environment the samples come from (their metadata)."""
    return make_env(tr.domain, **{k: v for k, v in tr.params.items() if k != "tasks"})


def rewards_for(samples: Transitions, env: ArmrlEnv, reward: str | os.PathLike | None,
                where: str) -> np.ndarray:
    """The rewards of ``samples`` chosen by a ``reward`` input (module docstring)."""
    if reward is None or str(reward) == "true":
        return env.outcome(samples.s, samples.a, samples.s2)[0]
    if str(reward) == "own":
        missing = np.flatnonzero(~np.isfinite(samples.r))
        if missing.size:
            raise InputDataError(f"{where}: row {missing[0]}, column 'r': unknown reward; give "
                                 "a reward artifact or 'true' to relabel")
        return samples.r
    return load_reward(reward, of_env(env)).reward(samples.s, samples.a)
