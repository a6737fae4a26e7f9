"""Learning cycles of lockstep COPDAC-Q learners (docs/design.md §8; thesis §4.5.3).

A cycle is one learning episode per learner (on the learning reward: the
environment's or a reward artifact's) followed by ``eval_episodes``
episodes of each learner's deterministic policy scored on the true reward,
plus one episode from the zero state (where the domain has one) that tells
when each learner first reaches the goal from the real-data start.

What else happens during learning is a hook's business (:mod:`armrl.rl.hooks`):
the transfer of Ch. 6-7 (gradient biasing, the model-augmented learner) is a
pair of hooks, :mod:`armrl.transfer`.

One generator drives everything, in a fixed order (learning noise and starts,
evaluation starts, then the champion's evaluation, and whatever the hooks
draw): the same seed gives the same bytes.

A learner whose weights become non-finite (step sizes too large) is stopped after
that cycle's learning episode: its weights are zeroed, it learns no more, its curves
are NaN from that cycle on and it is never the champion; the others go on, with a
warning naming it and the cycle.  When every learner has diverged, ``learn`` raises a
ParameterError naming the step size to lower (docs/design.md §8.2).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ArmrlWarning, ParameterError
from armrl.rl import fused
from armrl.rl.basis import Basis, make_basis
from armrl.rl.dpg import CopdacQ
from armrl.rl.hooks import Hook, LearnStep, Pull, Recording, watches_steps
from armrl.rl.params import DPGParams, LearnParams
from armrl.rl.policies import LinearPolicy
from armrl.rl.rollout import Evaluation, evaluate_starts

RewardFn = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (S, A) -> r


@dataclass
class LearnResult:
    """Curves (cycles, learners) and the policies worth keeping.

    Attributes
    ----------
    mean_return, success_rate, mean_steps : (cycles, L) evaluation on the true reward.
    zero_return, zero_success : (cycles, L) the zero-state episode (NaN / False if none).
    learn_steps : (cycles, L) environment steps of each learning episode.
    theta_first, theta_final : (L, F, d_a) after the first and the last learning episode.
    theta_best, best_cycle : each learner's best evaluated policy and its cycle.
    theta_first_success, first_success_cycle : at the first zero-state success (-1: never).
    champion : the policy kept as "best": ``learner``, ``which`` ("best" or "final"
        snapshot), ``cycle``, and its re-evaluated ``mean_return`` / ``success_rate``
        (and ``diverged``: ``[learner, cycle]`` pairs, when learners were stopped).
    diverged_cycle : (L,) the cycle at which each learner's weights became non-finite
        and it was stopped (-1: never).
    """

    basis: Basis
    settings: dict[str, Any]
    mean_return: np.ndarray
    success_rate: np.ndarray
    mean_steps: np.ndarray
    zero_return: np.ndarray
    zero_success: np.ndarray
    learn_steps: np.ndarray
    theta_first: np.ndarray
    theta_final: np.ndarray
    theta_best: np.ndarray
    best_cycle: np.ndarray
    theta_first_success: np.ndarray
    first_success_cycle: np.ndarray
    learn_time_s: float
    eval_time_s: float
    champion: dict[str, Any]
    critic_best: dict[str, np.ndarray]
    critic_final: dict[str, np.ndarray]
    diverged_cycle: np.ndarray | None = None

    def policy(self, theta: np.ndarray) -> LinearPolicy:
        """A saveable policy from one learner's weights ``(F, d_a)``."""
        return LinearPolicy(self.basis, np.array(theta))

    def best_policy(self) -> LinearPolicy:
        """The champion: the best re-evaluated of every learner's best and final policies,
        with that learner's critic at the time."""
        best = self.champion["which"] == "best"
        i = self.champion["learner"]
        snap, critic = (self.theta_best, self.critic_best) if best else \
            (self.theta_final, self.critic_final)
        return LinearPolicy(self.basis, np.array(snap[i]),
                            {"w": np.array(critic["w"][i]), "v": np.array(critic["v"][i])})


@dataclass
class Snapshots:
    """The learners' weights worth keeping, updated as the cycles go (one row per learner).

    Attributes
    ----------
    theta_first : (L, F, d_a) after the first learning episode (None before it).
    theta_best, w_best, v_best : actor and critic at each learner's best evaluation.
    best_return, best_cycle : (L,) that evaluation's mean return and cycle (-inf, -1: none).
    theta_first_success, first_success_cycle : at the first zero-state success (-1: never).
    """

    theta_best: np.ndarray
    w_best: np.ndarray
    v_best: np.ndarray
    best_return: np.ndarray
    best_cycle: np.ndarray
    theta_first_success: np.ndarray
    first_success_cycle: np.ndarray
    theta_first: np.ndarray | None = None

    @classmethod
    def empty(cls, agent: CopdacQ) -> Snapshots:
        """Nothing kept yet: zero weights, no cycle."""
        L = len(agent.theta)
        return cls(np.zeros_like(agent.theta), np.zeros_like(agent.w), np.zeros_like(agent.v),
                   np.full(L, -np.inf), np.full(L, -1), np.zeros_like(agent.theta),
                   np.full(L, -1))

    def first_episode(self, agent: CopdacQ) -> None:
        """After cycle 0's learning episode (a copy: the agent's weights change in place)."""
        self.theta_first = agent.theta.copy()

    def zero_state(self, cycle: int, success: np.ndarray, agent: CopdacQ) -> None:
        """A zero-state evaluation: keep the policy of each learner succeeding for the
        first time (a later success never overwrites it)."""
        new = success & (self.first_success_cycle < 0)
        self.first_success_cycle[new] = cycle
        self.theta_first_success[new] = agent.theta[new]  # fancy indexing copies

    def evaluated(self, cycle: int, mean_return: np.ndarray, agent: CopdacQ) -> None:
        """A cycle's evaluation: keep actor and critic where it beats the learner's best.

        Strictly better only: on a tie the earlier cycle stays.  A NaN return is never
        better, so a learner whose every evaluation is NaN keeps zeros and cycle -1."""
        better = mean_return > self.best_return
        self.best_return[better], self.best_cycle[better] = mean_return[better], cycle
        self.theta_best[better] = agent.theta[better]
        self.w_best[better], self.v_best[better] = agent.w[better], agent.v[better]


def learn(env: ArmrlEnv, params: LearnParams, rng: np.random.Generator,
          reward: RewardFn | None = None, hooks: Sequence[Hook] = (),
          progress: Callable[[int, int], None] | None = None) -> LearnResult:
    """Run ``params.cycles`` learning cycles of ``params.learners`` COPDAC-Q learners.

    Parameters
    ----------
    env : the task; evaluation always uses its true reward.
    params : the learners' settings and the experiment's shape.
    rng : the one generator of the run (learning, evaluation, and the hooks').
    reward : ``(S, A) -> r`` learned on instead of the environment's reward (an IRL
        reward).
    hooks : called at the start, each cycle and each step, in this order
        (:mod:`armrl.rl.hooks`).
    progress : ``progress(cycles done, cycles)`` after each cycle.

    Returns
    -------
    LearnResult
    """
    cfg = params.resolve(env)
    agent = _agent(env, params, cfg)
    basis, L, C = agent.basis, params.learners, params.cycles
    start, has_zero = params.start, _has_zero_start(env)
    curves = {k: np.full((C, L), np.nan) for k in ("mean_return", "success_rate", "mean_steps",
                                                     "zero_return", "learn_steps")}
    zero_success = np.zeros((C, L), dtype=bool)
    kept = Snapshots.empty(agent)
    batch = env.vector(L, rng=rng)
    shaping = env.potential if cfg.get("shaping") == "potential" else None
    fast = None if shaping else _compiled(env, basis, reward, hooks)
    for hook in hooks:
        hook.on_start(agent)
    learn_time = eval_time = 0.0
    diverged = np.full(L, -1)
    for c in range(C):
        t0 = time.perf_counter()
        if cfg.get("actor_decay"):  # the actor's schedule (DPGParams.actor_decay)
            agent.alpha_theta = cfg["alpha_theta"] / (1.0 + c / cfg["actor_decay"])
        for hook in hooks:
            hook.on_cycle(c)
        alive = diverged < 0
        if fast is None:
            curves["learn_steps"][c] = _learning_episode(env, batch, agent, cfg["sigma"], rng,
                                                         reward, start, hooks, alive, shaping)
        else:
            found, rewards, record, pull = fast
            curves["learn_steps"][c] = fused.learning_episode(
                found, rewards, batch, agent, cfg["sigma"], rng, start, alive, record, pull)
        alive = _stop_diverged(env, params, cfg, agent, diverged, c)
        if c == 0:
            kept.first_episode(agent)
        t1 = time.perf_counter()
        # the zero-state episode of each learner (where the domain has one) runs in the
        # evaluation episodes' batch, its start drawn after theirs: the generator's order
        ev, zero = _evaluate_policies(env, basis, agent.theta, params.eval_episodes, rng,
                                      start, zero=has_zero)
        for key, outcome in (("mean_return", ev.returns), ("success_rate", ev.success),
                             ("mean_steps", ev.steps)):
            curves[key][c] = outcome.mean(axis=1)  # over each learner's episodes
        if has_zero:
            curves["zero_return"][c], zero_success[c] = zero.returns[:, 0], zero.success[:, 0]
            zero_success[c] &= alive
        for key in curves:  # a stopped learner has no results
            curves[key][c, ~alive] = np.nan
        if has_zero:
            kept.zero_state(c, zero_success[c], agent)
        kept.evaluated(c, curves["mean_return"][c], agent)
        eval_time += time.perf_counter() - t1
        learn_time += t1 - t0
        if progress:
            progress(c + 1, C)
    champion = _champion(env, basis, kept, agent.theta, C - 1, params.final_episodes, rng,
                         start, diverged < 0)
    if (diverged >= 0).any():
        champion["diverged"] = [[int(i), int(diverged[i])] for i in np.flatnonzero(diverged >= 0)]
        warnings.warn(f"{_stopped(diverged)} ({int((diverged >= 0).sum())} of {L} learners): "
                      f"stopped and left out of the results; "
                      f"{_to_lower(env, params, cfg)}", ArmrlWarning, stacklevel=2)
    return LearnResult(
        basis=basis, settings=cfg, zero_success=zero_success, theta_first=kept.theta_first,
        theta_final=agent.theta.copy(),
        theta_best=kept.theta_best, best_cycle=kept.best_cycle,
        theta_first_success=kept.theta_first_success,
        first_success_cycle=kept.first_success_cycle,
        critic_best={"w": kept.w_best, "v": kept.v_best},
        critic_final={"w": agent.w.copy(), "v": agent.v.copy()},
        learn_time_s=learn_time, eval_time_s=eval_time, champion=champion,
        diverged_cycle=diverged, **curves)


def _stop_diverged(env: ArmrlEnv, params: LearnParams, cfg: dict[str, Any], agent: CopdacQ,
                   diverged: np.ndarray, cycle: int) -> np.ndarray:
    """Stop the learners whose weights became non-finite in ``cycle`` (recorded in
    ``diverged``); returns the mask of those still learning.  One reduction over the
    weights per cycle, not per step.

    Raises
    ------
    ParameterError
        Every learner has diverged: the message names the step size to lower.
    """
    new = (diverged < 0) & ~agent.finite()
    if new.any():
        diverged[new] = cycle
        agent.stop(new)
    if (diverged >= 0).all():
        raise ParameterError(f"learn: every learner diverged, {_stopped(diverged)}; "
                             f"{_to_lower(env, params, cfg)}")
    return diverged < 0


def _stopped(diverged: np.ndarray, most: int = 5) -> str:
    """``weights non-finite: learner 0 at cycle 3, learner 4 at cycle 7, ...``."""
    stopped = np.flatnonzero(diverged >= 0)
    shown = ", ".join(f"learner {i} at cycle {diverged[i]}" for i in stopped[:most])
    return f"weights non-finite: {shown}{', ...' if len(stopped) > most else ''}"


def _to_lower(env: ArmrlEnv, params: LearnParams, cfg: dict[str, Any]) -> str:
    """Which setting to lower: the step size or exploration noise (sigma) furthest above
    the domain's default (a huge sigma overflows the actions as a huge step size does)."""
    defaults = DPGParams(basis=cfg["basis"]).resolve(env)
    ratio = {k: cfg[k] / defaults[k] if defaults[k] > 0 else np.inf
             for k in ("alpha_w", "alpha_theta", "alpha_v", "sigma")}
    key = max(ratio, key=ratio.get)
    return (f"lower {key} (--{key.replace('_', '-')}; now {cfg[key]:g}, the domain's "
            f"default {defaults[key]:g})")


def _agent(env: ArmrlEnv, params: LearnParams, cfg: dict[str, Any]) -> CopdacQ:
    """``params.learners`` zero-initialised learners (Alg. 6.1 step 2) on the settings' basis."""
    basis = make_basis(cfg)
    return CopdacQ(basis, params.learners, env.action_space.low, env.action_space.high,
                   gamma=cfg["gamma"], alpha_theta=cfg["alpha_theta"], alpha_w=cfg["alpha_w"],
                   alpha_v=cfg["alpha_v"], clamp_theta=cfg["clamp_theta"],
                   actor_warmup=params.actor_warmup, trace_decay=cfg["trace_decay"],
                   natural=cfg.get("actor") == "natural")

def _compiled(env: ArmrlEnv, basis: Basis, reward: RewardFn | None, hooks: Sequence[Hook]
              ) -> tuple | None:
    """The compiled forms a learning episode runs on (:mod:`armrl.rl.fused`): the kernels,
    the reward's tables and the step hooks' forms (a Recording, then a Pull, each
    optional); or None: the numpy loop (a piece has no compiled form, or the hooks that
    watch the steps are not at most one Recording followed by at most one Pull)."""
    found, rewards = fused.kernels(env, basis), fused.reward_tables(reward)
    forms = [hook.compiled_step() for hook in hooks if watches_steps(hook)]
    record = forms.pop(0) if forms and isinstance(forms[0], Recording) else None
    pull = forms.pop(0) if forms and isinstance(forms[0], Pull) else None
    if forms or found is None or rewards is None:
        return None
    return found, rewards, record, pull


def _learning_episode(env: ArmrlEnv, batch, agent: CopdacQ, sigma: float,
                      rng: np.random.Generator, reward: RewardFn | None, start: str,
                      hooks: Sequence[Hook], alive: np.ndarray,
                      potential: Callable[[np.ndarray], np.ndarray] | None = None
                      ) -> np.ndarray:
    """One exploratory episode per learner with COPDAC-Q updates; returns steps taken.
    Only the ``alive`` learners learn (a stopped learner's copy steps, unused).  With a
    ``potential`` the learning reward is shaped: ``r + gamma Phi(s') - Phi(s)``, Phi(s') 0
    where the bootstrap ends (Ng et al. 1999)."""
    s = batch.reset(start=start)
    agent.start_episode()
    cells = agent.encode(s)
    phi = None if potential is None else potential(s)  # Phi(s), then each step's Phi(s')
    active = alive.copy()
    steps = np.zeros(batch.n)
    noise_shape = (batch.n, len(env.action_names))
    while active.any():
        a = rng.standard_normal(noise_shape)  # mu + sigma * noise, without temporaries
        a *= sigma
        a += agent.mu(cells)
        s2, r, terminated, _, applied = batch.step(a)  # truncated: in batch.done
        if reward is not None:
            r = reward(s, applied)  # the learning reward sees the action actually applied
        cells2 = agent.encode(s2)
        # a non-finite next state (a diverged gym env) ends the bootstrap like a terminal
        # (the rows are looked at only if there is one: a reduction per row costs)
        end = terminated if np.isfinite(s2).all() else \
            terminated | ~np.isfinite(s2).all(axis=1)
        if potential is not None:
            phi2 = potential(s2)
            r = r + agent.gamma * np.where(end, 0.0, phi2) - phi
            phi = phi2
        agent.update(cells, a, r, cells2, end, active)
        if hooks:
            step = LearnStep(s, applied, r, s2, terminated, active)
            for hook in hooks:
                hook.on_step(step, agent)
        steps += active
        # a new array, not in place: a hook may keep the step (and its active mask); the
        # batch's done is what ended since the reset: active & ~(terminated | truncated)
        active = ~batch.done & alive
        s, cells = s2, cells2
    return steps


def _evaluate_policies(env: ArmrlEnv, basis: Basis, theta: np.ndarray, episodes: int,
                       rng: np.random.Generator, start: str, zero: bool = False
                       ) -> tuple[Evaluation, Evaluation | None]:
    """Each linear policy of ``theta`` (P, F, d_a) on ``episodes`` episodes from ``start``
    and, with ``zero``, one more from the zero state, all in one batch; the outcomes come
    back as (P, episodes) and (P, 1) arrays (None without ``zero``)."""
    P = len(theta)
    slot = np.repeat(np.arange(P), episodes)  # episode -> policy
    groups = [(len(slot), start)]
    if zero:
        slot, groups = np.concatenate([slot, np.arange(P)]), [*groups, (P, "zero")]
    flat = theta.reshape(-1, theta.shape[-1])  # one index per (policy, feature)
    act_rows = fused.LinearRows(env, basis, flat, slot * basis.n_features)
    evs = evaluate_starts(env, act_rows, groups, rng)
    out = [Evaluation(ev.returns.reshape(P, -1), ev.success.reshape(P, -1),
                      ev.steps.reshape(P, -1)) for ev in evs]
    return out[0], (out[1] if zero else None)


def _champion(env: ArmrlEnv, basis: Basis, kept: Snapshots, theta_final: np.ndarray,
              last_cycle: int, episodes: int, rng: np.random.Generator,
              start: str, alive: np.ndarray) -> dict[str, Any]:
    """Evaluate every ``alive`` learner's best and final policy on ``episodes`` more
    episodes (one batch) and return the best of them (earliest learner, "best" before
    "final", on ties); a stopped learner is never a candidate."""
    learners = np.flatnonzero(alive)
    ev, _ = _evaluate_policies(env, basis, np.concatenate([kept.theta_best[learners],
                                                           theta_final[learners]]),
                               episodes, rng, start)
    returns = ev.returns.mean(axis=1)
    i = int(np.argmax(returns))
    n = len(learners)
    learner = int(learners[i % n])
    return {"learner": learner, "which": "best" if i < n else "final",
            "cycle": int(kept.best_cycle[learner]) if i < n else last_cycle,
            "mean_return": float(returns[i]), "success_rate": float(ev.success[i].mean())}


def _has_zero_start(env: ArmrlEnv) -> bool:
    try:
        env.vector(1).reset(start="zero")
    except ParameterError:
        return False
    return True
