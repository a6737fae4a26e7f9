"""Run episodes in lockstep batches: random samples, policy rollouts, evaluation
(docs/design.md §5.1).

One loop (:func:`run_episodes`) steps a batch of episodes on the
environment's batch form and keeps every step; :func:`collect` turns batches
into transitions stored whole, episode by episode (``n`` counts transitions
and the last episode is cut there), and :func:`evaluate` into returns.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.rl.fused import LinearRows
from armrl.rl.policies import Policy

ActFn = Callable[[np.ndarray], np.ndarray]
RANDOM_EPISODE_STEPS = 10  # random samples' episode length (§5.3.2)


@dataclass
class EpisodeBatch:
    """``width`` episodes of at most ``horizon`` steps; arrays are (width, horizon, ...).

    ``alive[i, t]`` is True where episode i took step t.
    """

    s: np.ndarray
    a: np.ndarray
    s2: np.ndarray
    r: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    alive: np.ndarray

    @property
    def steps(self) -> np.ndarray:
        """(width,) length of each episode."""
        return self.alive.sum(axis=1)

    def flat(self, first_episode: int = 0) -> dict[str, np.ndarray]:
        """The steps taken, episode by episode, as transition columns (ids from
        ``first_episode``)."""
        keep = self.alive
        steps = np.broadcast_to(np.arange(keep.shape[1]), keep.shape)
        episodes = np.broadcast_to((first_episode + np.arange(keep.shape[0]))[:, None],
                                   keep.shape)
        return {"episode": episodes[keep], "step": steps[keep], "s": self.s[keep],
                "a": self.a[keep], "s2": self.s2[keep], "r": self.r[keep],
                "terminated": self.terminated[keep], "truncated": self.truncated[keep]}


@dataclass
class Evaluation:
    """Per-episode outcomes on the true reward: return, success, length."""

    returns: np.ndarray
    success: np.ndarray
    steps: np.ndarray

    @classmethod
    def of(cls, env: ArmrlEnv, batches: list[EpisodeBatch]) -> Evaluation:
        """The outcomes of the episodes of ``batches``, in order."""
        parts = []
        for eb in batches:
            last = np.maximum(eb.steps - 1, 0)
            rows = np.arange(len(last))
            parts.append((np.where(eb.alive, eb.r, 0.0).sum(axis=1),
                          env.is_success(eb.terminated[rows, last], eb.truncated[rows, last]),
                          eb.steps))
        return cls(*(np.concatenate(x) for x in zip(*parts, strict=True)))

    def summary(self, env: ArmrlEnv | None = None) -> dict[str, float | None]:
        """``mean_return``, ``success_rate``, ``mean_steps`` (the JSON of ``armrl evaluate``);
        the success rate is None for an ``env`` that declares no success."""
        return {"mean_return": float(self.returns.mean()),
                "success_rate": declared_rate(env, self.success.mean()),
                "mean_steps": float(self.steps.mean())}


def declared_rate(env: ArmrlEnv | None, rate: float) -> float | None:
    """``rate`` as a float, or None where ``env`` declares no success
    (:attr:`ArmrlEnv.has_success`)."""
    return float(rate) if env is None or env.has_success else None


def success_text(rate: float | None) -> str:
    """A success rate as printed: ``"success 42%"``, or ``"no success declared"``."""
    return "no success declared" if rate is None else f"success {rate:.0%}"


def run_episodes(env: ArmrlEnv, act: ActFn, width: int, rng: np.random.Generator,
                 horizon: int | None = None, start: str = "eval") -> EpisodeBatch:
    """Run ``width`` episodes of ``act`` in lockstep until all have ended, keeping every
    step.  An episode cut by ``horizon`` (shorter than the environment's own limit)
    ends with ``truncated = True``."""
    horizon = env.max_episode_steps if horizon is None else min(int(horizon),
                                                                 env.max_episode_steps)
    if horizon < 1:
        raise ParameterError(f"episode_steps: must be >= 1, got {horizon}")
    batch = env.vector(width, rng=rng)
    s = batch.reset(start=start)
    d_s, d_a = len(env.state_names), len(env.action_names)
    S, S2 = np.empty((horizon, width, d_s)), np.empty((horizon, width, d_s))
    A, R = np.empty((horizon, width, d_a)), np.empty((horizon, width))
    term, trunc = np.zeros((horizon, width), bool), np.zeros((horizon, width), bool)
    alive = np.zeros((horizon, width), bool)
    for t in range(horizon):
        np.logical_not(batch.done, out=alive[t])
        S[t] = s
        s, R[t], term[t], trunc[t], A[t] = batch.step(act(s))
        S2[t] = s
        if batch.done.all():
            break
    trunc[t] |= alive[t] & ~term[t]  # the horizon cuts what is left
    return EpisodeBatch(S.swapaxes(0, 1), A.swapaxes(0, 1), S2.swapaxes(0, 1), R.T,
                        term.T, trunc.T, alive.T)


def sample_random(env: ArmrlEnv, n: int, rng: np.random.Generator,
                  episode_steps: int | None = None, start: str = "sampling") -> Transitions:
    """``n`` transitions of uniform random actions from random starts (docs/design.md §5.1).

    Short episodes (``episode_steps``, default 10 as in §5.3.2) from the
    domain's sampling starts, which are wider than its evaluation starts.
    """
    return collect(env, lambda s: env.sample_actions(rng, len(s)), n, rng,
                   episode_steps=episode_steps or RANDOM_EPISODE_STEPS, start=start)


def rollout_policy(env: ArmrlEnv, policy: Policy, n: int, rng: np.random.Generator,
                   episode_steps: int | None = None, start: str = "eval") -> Transitions:
    """``n`` transitions of ``policy`` (expert samples), from the evaluation starts by default."""
    return collect(env, checked_act(env, policy), n, rng, episode_steps=episode_steps,
                   start=start)


def collect(env: ArmrlEnv, act: ActFn, n: int, rng: np.random.Generator,
            episode_steps: int | None = None, start: str = "eval") -> Transitions:
    """Run batches of episodes of ``act`` until ``n`` transitions are stored.

    Each batch holds enough episodes for ``n`` if every episode ran to its
    limit (at most 256); episodes are numbered in order.
    """
    if n < 1:
        raise ParameterError(f"n: need at least one transition, got {n}")
    horizon = min(env.max_episode_steps, episode_steps or env.max_episode_steps)
    width = int(min(256, -(-n // max(horizon, 1))))
    parts, total = [], 0
    while total < n:
        eb = run_episodes(env, act, width, rng, horizon=episode_steps, start=start)
        parts.append(eb.flat(first_episode=len(parts) * width))
        total += len(parts[-1]["episode"])
    cat = {k: np.concatenate([p[k] for p in parts])[:n] for k in parts[0]}
    cat["truncated"][-1] |= ~cat["terminated"][-1]  # the cut at n ends the last episode
    return to_transitions(env, cat)


def to_transitions(env: ArmrlEnv, columns: dict[str, np.ndarray]) -> Transitions:
    """Transitions of ``env`` from flat columns (as :meth:`EpisodeBatch.flat` gives): the
    rewards its steps returned, marked as the environment's where it cannot recompute them
    (:data:`armrl.io.transitions.REWARD_SOURCE`)."""
    return Transitions(**columns, state_names=env.state_names, action_names=env.action_names,
                       domain=env.name, params=env.params,
                       reward_source="" if env.recomputes_reward else "environment")


def evaluate(env: ArmrlEnv, act: ActFn | None, n_episodes: int, rng: np.random.Generator,
             start: str = "eval", width: int | None = None,
             keep: list[EpisodeBatch] | None = None,
             act_rows: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
             ) -> Evaluation:
    """Returns (true reward, undiscounted), success and length of ``n_episodes`` episodes,
    run ``width`` at a time (default up to 1000).

    With ``keep`` every step is kept and the batches appended to it; otherwise
    finished episodes leave the batch as they end, and ``act_rows(s, rows)`` (if
    given, instead of ``act(s)``) learns which episodes (0..n-1) the rows are.
    """
    if n_episodes < 1:
        raise ParameterError(f"episodes: need at least one, got {n_episodes}")
    width = width or min(n_episodes, 1000, env.max_batch or n_episodes)
    firsts = range(0, n_episodes, width)
    if keep is not None:
        batches = [run_episodes(env, act, min(width, n_episodes - f), rng, start=start)
                   for f in firsts]
        keep.extend(batches)
        return Evaluation.of(env, batches)
    act_rows = act_rows or (lambda s, rows: act(s))
    parts = [_outcomes(env, act_rows, f, min(width, n_episodes - f), rng, start) for f in firsts]
    return Evaluation(*(np.concatenate(x) for x in zip(*parts, strict=True)))


def evaluate_starts(env: ArmrlEnv, act_rows: Callable[[np.ndarray, np.ndarray], np.ndarray],
                    groups: Sequence[tuple[int, str]], rng: np.random.Generator
                    ) -> list[Evaluation]:
    """The outcomes of each group of ``groups`` = ``(episodes, start)`` pairs, all run in
    one batch: what one :func:`evaluate` (``act_rows``, one batch) per group, in turn,
    gives, for the per-step cost of one batch (episodes of a batch do not interact, and
    the starts are drawn group after group, as those calls draw them).  ``act_rows(s,
    rows)`` numbers the episodes 0.. across the groups, in order.  An environment with a
    :attr:`~armrl.envs.core.ArmrlEnv.max_batch` runs them in batches of at most that many,
    one after the other: the same starts, drawn in the same order."""
    counts = [int(n) for n, _ in groups]
    if min(counts, default=0) < 1:
        raise ParameterError(f"episodes: need at least one per start, got {counts}")
    parts = [_outcomes(env, act_rows, first, sum(n for n, _ in chunk), rng, chunk)
             for first, chunk in batch_groups(groups, env.max_batch or sum(counts))]
    returns, success, steps = (np.concatenate(x) for x in zip(*parts, strict=True))
    cuts = np.cumsum(counts)[:-1]
    return [Evaluation(*parts) for parts in zip(np.split(returns, cuts),
                                                np.split(success, cuts),
                                                np.split(steps, cuts), strict=True)]


def batch_groups(groups: Sequence[tuple[int, str]], size: int
                 ) -> list[tuple[int, list[tuple[int, str]]]]:
    """``(episodes, start)`` groups cut into batches of at most ``size`` episodes, in
    order: ``(first episode, the batch's groups)`` pairs."""
    out, first, batch, room = [], 0, [], size
    for n, start in groups:
        while n > 0:
            take = min(n, room)
            batch.append((take, start))
            n, room = n - take, room - take
            if room == 0:
                out.append((first, batch))
                first, batch, room = first + size, [], size
    if batch:
        out.append((first, batch))
    return out


def _outcomes(env: ArmrlEnv, act_rows, first: int, width: int, rng: np.random.Generator,
              start: str | Sequence[tuple[int, str]]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return, success and length of ``width`` episodes, all from ``start`` or from each
    start of ``(episodes, start)`` groups in turn; an episode leaves the batch when it
    ends, so the batch shrinks to the episodes still running (its running returns with
    it: no scatter per step)."""
    batch = env.vector(width, rng=rng)
    if isinstance(start, str):
        s = batch.reset(start=start)
    else:  # one group after the other: the draws of one batch per group
        at = 0
        for n, group_start in start:
            mask = np.zeros(width, dtype=bool)
            mask[at:at + n] = True
            s = batch.reset(mask=mask, start=group_start)
            at += n
    if isinstance(act_rows, LinearRows):  # whole episodes compiled, where they can be
        out = act_rows.outcomes(s, first)
        if out is not None:
            return out
    rows = first + np.arange(width)  # the episodes of the batch, in act_rows' numbering
    running = np.zeros(width)  # their returns so far
    returns, steps = np.zeros(width), np.zeros(width, dtype=np.int64)
    success = np.zeros(width, dtype=bool)
    while True:
        s, r, term, trunc, _ = batch.step(act_rows(s, rows))
        running += r
        ended = batch.done  # term | trunc: no episode of the batch had ended before
        if ended.any():
            out = rows[ended] - first
            returns[out], steps[out] = running[ended], batch.elapsed[ended]
            success[out] = env.is_success(term[ended], trunc[ended])
            keep = ~ended
            if not keep.any():
                return returns, success, steps
            batch, rows, s, running = batch.subset(keep), rows[keep], s[keep], running[keep]


def checked_act(env: ArmrlEnv, policy: Policy) -> ActFn:
    """``policy.act`` after a check that it fits the environment's shapes."""
    space = env.observation_space  # its finite point nearest zero: never an infinite corner
    probe = np.clip(np.zeros(len(env.state_names)), space.low, space.high)[None]
    try:
        out = np.asarray(policy.act(probe))
    except (ValueError, IndexError) as exc:
        raise ParameterError(f"policy does not fit environment {env!r} ({exc})") from exc
    if out.shape != (1, len(env.action_names)):
        raise ParameterError(f"policy gives actions of shape {out.shape[1:]}, environment "
                             f"{env!r} needs ({len(env.action_names)},)")
    return policy.act
