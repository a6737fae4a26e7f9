"""Learning cycles of lockstep COPDAC-Q learners (SPEC 4.7; thesis §4.5.3).

A cycle is one learning episode per learner (on the learning reward: the
environment's or a reward artifact's) followed by ``eval_episodes``
episodes of each learner's deterministic policy scored on the true reward,
plus one episode from the zero state (where the domain has one) that tells
when each learner first reaches the goal from the real-data start.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.models import Library
from armrl.params import Choice, Interval, Pattern
from armrl.rl.augmented import Augmentation, schedule_steps
from armrl.rl.basis import TabularBasis
from armrl.rl.biasing import Biasing, policy_weights
from armrl.rl.dpg import CopdacQ, DPGParams
from armrl.rl.fqi import FQIParams
from armrl.rl.policies import LinearPolicy, Policy
from armrl.rl.rollout import evaluate

RewardFn = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (S, A) -> r
START_CHOICES = {"random": "eval", "zero": "zero"}


@dataclass(frozen=True)
class LearnParams(DPGParams):
    """``learn``: COPDAC-Q settings plus the experiment's shape.

    Attributes
    ----------
    learners : independent learners run in lockstep.
    cycles : learning episodes per learner.
    eval_episodes : evaluation episodes per learner after each learning episode.
    start : ``"random"`` (the domain's evaluation starts) or ``"zero"`` (the
        all-zero state, the arm's real-data start), for learning and evaluation.
    w_input, w_decay : the biasing rate of eq. 6.3, when learning is biased toward a
        policy (SPEC 4.7.2's defaults; the thesis's 0.001 / 0.001 is too weak).
    final_episodes : each learner's best and final policies are evaluated again on
        this many episodes to choose the one kept as "best": the best of a few
        evaluation episodes per cycle is mostly luck.
    schedule : with a model library: when each learner runs match / FQI / bias
        (``"pow2"``: at learning steps 1, 2, 4, 8, ... as §7.2; ``"every:N"``).
    fqi_n_init, fqi_n_fqi : the FQI run on a matched model world (Alg. 5.3 / 5.4; 20 init
        iterations solved a matched arm world to -298, 100 to -164: bench notes, issue 7).
    bias_critic : also bias the critic (w, v) toward the critic kept with the biasing
        policy (beyond the thesis: a learner started at a good theta forgets it while
        its own critic is still zero).
    world_reward : with a model library, what labels the matched world's samples for
        FQI: ``"model"`` (the matched reward model, Alg. 6.3) or ``"own"`` (the reward
        this learner learns on; beyond the thesis: :mod:`armrl.rl.augmented`).
    actor_warmup : each learner's first that many learning steps update only its critic
        (beyond the thesis; meant for learners biased toward a policy, whose cold
        critic's first gradients pull them off it: :mod:`armrl.rl.dpg`).  0: none.

    Fig. 6.1 (``bench/fig6_1.py --seed 1``: fresh seeds, 120 learners per condition, two
    source sets; gain over no biasing in mean return over cycles 1-100), near source
    set 0 / set 1: defaults -4.2% / +31.5%, ``bias_critic`` +12.7% / +41.3%,
    ``actor_warmup=3000`` +7.4% / +39.0%, both +22.1% / +43.4%; both were also the best
    for the medium and far sources over cycles 1-100, and far sources' last 20 cycles
    stay within 10% of no biasing with each (pooled -0.6% / +1.3% / -0.3% / +2.3%).  The
    head start still fades: a warmed critic does not stop the drift off a good policy
    once lambda has decayed.  Both stay off by default: with a model library (Ch. 7)
    ``bias_critic`` was worse on Fig. 7.1's last 20 cycles (-306.7 vs -247.0, one seed).
    """

    learners: int = 20
    cycles: int = 500
    eval_episodes: int = 10
    start: str = "random"
    w_input: float = 0.01
    w_decay: float = 0.001
    final_episodes: int = 100
    schedule: str = "pow2"
    fqi_n_init: int = 100
    fqi_n_fqi: int = 5
    bias_critic: bool = False
    world_reward: str = "model"
    actor_warmup: int = 0

    constraints: ClassVar = {**DPGParams.constraints, "learners": Interval(1),
                             "cycles": Interval(1), "eval_episodes": Interval(1),
                             "start": Choice(tuple(START_CHOICES)),
                             "w_input": Interval(0.0, 1.0), "w_decay": Interval(0.0),
                             "final_episodes": Interval(1), "fqi_n_init": Interval(0),
                             "schedule": Pattern(r"pow2|every:[1-9][0-9]*", "pow2 or every:N"),
                             "fqi_n_fqi": Interval(0), "actor_warmup": Interval(0),
                             "world_reward": Choice(("model", "own"))}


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
        snapshot), ``cycle``, and its re-evaluated ``mean_return`` / ``success_rate``.
    bias_log : with a model library, one row per matching decision (Alg. 6.1).
    """

    basis: TabularBasis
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
    bias_log: dict[str, list] | None = None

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


def learn(env: ArmrlEnv, params: LearnParams, rng: np.random.Generator,
          reward: RewardFn | None = None, bias: Policy | None = None,
          library: Library | None = None,
          progress: Callable[[int, int], None] | None = None) -> LearnResult:
    """Run ``params.cycles`` learning cycles of ``params.learners`` COPDAC-Q learners.

    ``reward`` replaces the environment's reward during learning (an IRL
    reward); evaluation always uses the environment's true reward.  ``bias``
    is a fixed policy every learner's gradient is biased toward (Alg. 6.2,
    eq. 6.6; thesis Fig. 6.1); ``library`` runs the model-augmented learner of
    Alg. 6.1 instead (match, FQI, bias; see :mod:`armrl.rl.augmented`).
    """
    cfg = params.resolve(env)
    basis = TabularBasis(cfg["basis_low"], cfg["basis_high"], cfg["bins"])
    L, N, C = params.learners, params.eval_episodes, params.cycles
    agent = CopdacQ(basis, L, env.action_space.low, env.action_space.high, gamma=cfg["gamma"],
                    alpha_theta=cfg["alpha_theta"], alpha_w=cfg["alpha_w"],
                    alpha_v=cfg["alpha_v"], clamp_theta=cfg["clamp_theta"],
                    actor_warmup=params.actor_warmup)
    if bias is not None and library is not None:
        raise ParameterError("bias a learner toward a fixed policy or a model library, not both")
    biasing = Biasing(L, params.w_input, params.w_decay) if (bias or library) else None
    if bias is not None:
        critic = getattr(bias, "critic", None) if params.bias_critic else None
        biasing.set_target(np.arange(L), policy_weights(bias, basis),
                           critic if getattr(bias, "basis", None) == basis else None)
    augment = None
    if library is not None:
        augment = Augmentation(env, library, basis, biasing,
                               FQIParams(n_init=params.fqi_n_init, n_fqi=params.fqi_n_fqi,
                                         gamma=cfg["gamma"], bins=cfg["bins"]),
                               schedule_steps(params.schedule), rng,
                               bias_critic=params.bias_critic,
                               own_reward=_labeller(env, reward) if params.world_reward == "own"
                               else None)
    start = START_CHOICES[params.start]
    has_zero = _has_zero_start(env)
    curves = {k: np.full((C, L), np.nan) for k in ("mean_return", "success_rate", "mean_steps",
                                                     "zero_return", "learn_steps")}
    zero_success = np.zeros((C, L), dtype=bool)
    slot = np.repeat(np.arange(L), N)  # evaluation slot -> learner
    keep = {"best": np.zeros_like(agent.theta), "first_success": np.zeros_like(agent.theta),
            "best_w": np.zeros_like(agent.w), "best_v": np.zeros_like(agent.v)}
    best_return, best_cycle = np.full(L, -np.inf), np.full(L, -1)
    first_success = np.full(L, -1)
    batch = env.vector(L)
    batch.rng = rng
    learn_time = eval_time = 0.0
    for c in range(C):
        t0 = time.perf_counter()
        if augment is not None:
            augment.cycle = c
        curves["learn_steps"][c] = _learning_episode(env, batch, agent, cfg["sigma"], rng,
                                                     reward, start, biasing, augment)
        t1 = time.perf_counter()
        ev = evaluate(env, None, L * N, rng, start=start, width=L * N,
                      act_rows=lambda s, rows: agent.mu(basis.index(s), slot[rows]))
        curves["mean_return"][c] = ev.returns.reshape(L, N).mean(axis=1)
        curves["success_rate"][c] = ev.success.reshape(L, N).mean(axis=1)
        curves["mean_steps"][c] = ev.steps.reshape(L, N).mean(axis=1)
        if has_zero:
            zero = evaluate(env, None, L, rng, start="zero", width=L,
                            act_rows=lambda s, rows: agent.mu(basis.index(s), rows))
            curves["zero_return"][c], zero_success[c] = zero.returns, zero.success
            new = zero.success & (first_success < 0)
            first_success[new] = c
            keep["first_success"][new] = agent.theta[new]
        better = curves["mean_return"][c] > best_return
        best_return[better], best_cycle[better] = curves["mean_return"][c][better], c
        keep["best"][better] = agent.theta[better]
        keep["best_w"][better], keep["best_v"][better] = agent.w[better], agent.v[better]
        if c == 0:
            theta_first = agent.theta.copy()
        eval_time += time.perf_counter() - t1
        learn_time += t1 - t0
        if progress:
            progress(c + 1, C)
    champion = _champion(env, basis, keep["best"], agent.theta, best_cycle, C - 1,
                         params.final_episodes, rng, start)
    return LearnResult(
        basis=basis, settings=cfg, zero_success=zero_success, theta_first=theta_first,
        theta_final=agent.theta.copy(), theta_best=keep["best"], best_cycle=best_cycle,
        theta_first_success=keep["first_success"], first_success_cycle=first_success,
        critic_best={"w": keep["best_w"], "v": keep["best_v"]},
        critic_final={"w": agent.w.copy(), "v": agent.v.copy()},
        learn_time_s=learn_time, eval_time_s=eval_time, champion=champion,
        bias_log=augment.log if augment is not None else None, **curves)


def _champion(env: ArmrlEnv, basis: TabularBasis, theta_best: np.ndarray,
              theta_final: np.ndarray, best_cycle: np.ndarray, last_cycle: int,
              episodes: int, rng: np.random.Generator, start: str) -> dict[str, Any]:
    """Evaluate every learner's best and final policy on ``episodes`` more episodes (one
    batch) and return the best of them (earliest learner, "best" before "final", on ties)."""
    thetas = np.concatenate([theta_best, theta_final])  # (2L, F, d_a)
    slot = np.repeat(np.arange(len(thetas)), episodes)
    flat = thetas.reshape(-1, thetas.shape[-1])
    offset = slot * basis.n_features
    ev = evaluate(env, None, len(slot), rng, start=start, width=len(slot),
                  act_rows=lambda s, rows: flat[offset[rows] + basis.index(s)])
    returns = ev.returns.reshape(len(thetas), episodes).mean(axis=1)
    i = int(np.argmax(returns))
    L = len(theta_best)
    return {"learner": i % L, "which": "best" if i < L else "final",
            "cycle": int(best_cycle[i % L]) if i < L else last_cycle,
            "mean_return": float(returns[i]),
            "success_rate": float(ev.success.reshape(len(thetas), episodes)[i].mean())}


def _learning_episode(env: ArmrlEnv, batch, agent: CopdacQ, sigma: float,
                      rng: np.random.Generator, reward: RewardFn | None, start: str,
                      biasing: Biasing | None = None,
                      augment: Augmentation | None = None) -> np.ndarray:
    """One exploratory episode per learner with COPDAC-Q updates; returns steps taken."""
    s = batch.reset(start=start)
    cells = agent.basis.index(s)
    active = np.ones(batch.n, dtype=bool)
    steps = np.zeros(batch.n)
    noise_shape = (batch.n, len(env.action_names))
    while active.any():
        a = agent.mu(cells) + sigma * rng.standard_normal(noise_shape)
        s2, r, terminated, truncated, applied = batch.step(a)
        if reward is not None:
            r = reward(s, applied)
        cells2 = agent.basis.index(s2)
        agent.update(cells, a, r, cells2, terminated | ~np.isfinite(s2).all(axis=1), active)
        if augment is not None:
            augment.observe(s, applied, r, s2, terminated, active)  # Alg. 6.1 steps 5-10
        if biasing is not None:
            biasing.apply(agent.theta, active, agent.w, agent.v)  # eq. 6.6's biasing term
        steps += active
        active &= ~(terminated | truncated)
        s, cells = s2, cells2
    return steps


def _labeller(env: ArmrlEnv, reward: RewardFn | None) -> Callable[[Transitions], np.ndarray]:
    """Samples -> the learner's own reward for them (``reward``, else the environment's)."""
    if reward is not None:
        return lambda tr: np.asarray(reward(tr.s, tr.a), dtype=float)
    return lambda tr: env.outcome(tr.s, tr.a, tr.s2)[0]


def _has_zero_start(env: ArmrlEnv) -> bool:
    try:
        env.vector(1).reset(start="zero")
    except ParameterError:
        return False
    return True
