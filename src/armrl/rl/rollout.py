"""Collect transitions from an environment: uniform random actions or a policy (SPEC 4.2).

Episodes run in lockstep batches on the environment's batch form and are
stored whole, episode by episode, in order; ``n`` counts transitions and the
last episode is cut there.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.rl.policies import Policy

ActFn = Callable[[np.ndarray], np.ndarray]


def sample_random(env: ArmrlEnv, n: int, rng: np.random.Generator, episode_steps: int = 10,
                  start: str = "sampling") -> Transitions:
    """``n`` transitions of uniform random actions from random starts (SPEC 4.2).

    Short episodes (``episode_steps``, default 10 as in §5.3.2) from the
    domain's sampling starts, which are wider than its evaluation starts.
    """
    return collect(env, lambda s: env.sample_actions(rng, len(s)), n, rng,
                   episode_steps=episode_steps, start=start)


def rollout_policy(env: ArmrlEnv, policy: Policy, n: int, rng: np.random.Generator,
                   episode_steps: int | None = None, start: str = "eval") -> Transitions:
    """``n`` transitions of ``policy`` (expert samples), from the evaluation starts by default."""
    return collect(env, _checked(env, policy), n, rng, episode_steps=episode_steps, start=start)


def collect(env: ArmrlEnv, act: ActFn, n: int, rng: np.random.Generator,
            episode_steps: int | None = None, start: str = "eval",
            batch_episodes: int | None = None) -> Transitions:
    """Run episodes of ``act`` until ``n`` transitions are stored.

    Parameters
    ----------
    env : the environment.
    act : states ``(b, d_s)`` -> actions ``(b, d_a)``.
    n : number of transitions to return (the last episode is cut there).
    rng : source of every random choice (starts, and ``act``'s if it uses it).
    episode_steps : episode length limit; the environment's own limit if None.
        An episode cut by it ends with ``truncated = True``.
    start : ``"eval"`` or ``"sampling"`` starts.
    batch_episodes : episodes run in lockstep per batch (default: enough for
        ``n`` if every episode ran to its limit, at most 256).
    """
    if n < 1:
        raise ParameterError(f"n: need at least one transition, got {n}")
    horizon = env.max_episode_steps if episode_steps is None else int(episode_steps)
    if horizon < 1:
        raise ParameterError(f"episode_steps: must be >= 1, got {episode_steps}")
    horizon = min(horizon, env.max_episode_steps)
    width = batch_episodes or int(min(256, -(-n // horizon)))
    batch = env.vector(width)
    batch.rng = rng
    parts, total, first_episode = [], 0, 0
    while total < n:
        part = _run_batch(env, batch, act, horizon, start, first_episode)
        parts.append(part)
        total += len(part["episode"])
        first_episode += width
    return _to_transitions(env, parts, n)


def _run_batch(env: ArmrlEnv, batch, act: ActFn, horizon: int, start: str,
               first_episode: int) -> dict[str, np.ndarray]:
    """One lockstep batch of whole episodes, flattened episode by episode."""
    width = batch.n
    s = batch.reset(start=start)
    d_s, d_a = len(env.state_names), len(env.action_names)
    S, A, S2 = np.empty((horizon, width, d_s)), np.empty((horizon, width, d_a)), \
        np.empty((horizon, width, d_s))
    R = np.empty((horizon, width))
    term, trunc = np.zeros((horizon, width), bool), np.zeros((horizon, width), bool)
    alive = np.zeros((horizon, width), bool)
    for t in range(horizon):
        alive[t] = ~batch.done
        S[t] = s
        s, R[t], term[t], trunc[t], A[t] = batch.step(act(s))
        S2[t] = s
        if not (~batch.done).any():
            break
    trunc[t] |= alive[t] & ~term[t]  # the sampling horizon cuts what is left
    keep = alive.T  # episode-major order
    steps = np.broadcast_to(np.arange(horizon), (width, horizon))
    episodes = np.broadcast_to(first_episode + np.arange(width)[:, None], (width, horizon))
    return {"episode": episodes[keep], "step": steps[keep],
            "s": S.transpose(1, 0, 2)[keep], "a": A.transpose(1, 0, 2)[keep],
            "s2": S2.transpose(1, 0, 2)[keep], "r": R.T[keep],
            "terminated": term.T[keep], "truncated": trunc.T[keep]}


def _to_transitions(env: ArmrlEnv, parts: list[dict], n: int) -> Transitions:
    cat = {k: np.concatenate([p[k] for p in parts])[:n] for k in parts[0]}
    cat["truncated"][-1] |= ~cat["terminated"][-1]  # the cut at n ends the last episode
    return Transitions(**cat, state_names=env.state_names, action_names=env.action_names,
                       domain=env.name, params=env.params)


def _checked(env: ArmrlEnv, policy: Policy) -> ActFn:
    """``policy.act`` after a check that it fits the environment's shapes."""
    probe = env.observation_space.low[None]
    try:
        out = np.asarray(policy.act(probe))
    except (ValueError, IndexError) as exc:
        raise ParameterError(f"policy does not fit environment {env!r} ({exc})") from exc
    if out.shape != (1, len(env.action_names)):
        raise ParameterError(f"policy gives actions of shape {out.shape[1:]}, environment "
                             f"{env!r} needs ({len(env.action_names)},)")
    return policy.act
