"""Cascaded supervised IRL, top to bottom (thesis Alg. 4.1; Alg. 4.4 for CT-CSIRL).

1. score: a classifier (D-, T-CSIRL) or a linear-Gaussian tree (CT-CSIRL) of the
   expert's action given the state, fitted on the demonstrations;
2. its Q function, ``q(s, a)``, read off the score;
3. the inverse Bellman step over expert AND random transitions (§4.1.2),
   ``r_hat = q(s, a) - gamma * q(s', pi_C(s'))`` (the thesis lost the minus sign);
4. optionally the heuristic expert preference (Alg. 4.2) for discrete actions;
5. a regression of ``r_hat`` on ``(s, a)``: the reward.

What each variant uses as score and reward is :data:`armrl.irl.algorithms.IRL`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import InputDataError, ParameterError
from armrl.io.transitions import Transitions
from armrl.irl.algorithms import IRL, Context
from armrl.irl.params import IRLParams
from armrl.rl.reward import AbsorbingReward, AgreementReward


@dataclass
class IRLResult:
    """A fitted reward, what the fit report shows, and the fit's wall time (not in the
    report, which is recorded: docs/design.md, "Rerun identity")."""

    reward: Any
    report: dict[str, Any] = field(default_factory=dict)
    fit_time_s: float = 0.0


def fit_irl(expert: Transitions, random: Transitions, env: ArmrlEnv, params: IRLParams,
            rng: np.random.Generator) -> IRLResult:
    """Alg. 4.1 / 4.4: score from the expert, inverse Bellman over expert and random
    transitions, (preference,) reward regression.  Returns the reward and a fit report."""
    _check_compatible(expert, random, env)
    params = resolved(params, env)
    variant = IRL[params.algorithm]
    for key in ("score_q", "reward_model"):
        if getattr(params, key) is not None and params.algorithm != "ct-csirl":
            raise ParameterError(f"{key}: only CT-CSIRL reads its Q off a linear-Gaussian "
                                 f"score tree, not {params.algorithm}")
    if params.reward_model == "score" and params.r_hat is not None:
        raise ParameterError("r_hat: reward_model 'score' is the agreement itself (no r_hat "
                             "is regressed); leave r_hat unset")
    actions = discrete_actions(env, expert, params.algorithm) if variant.discrete else None
    preference = variant.preference if params.preference is None else params.preference
    if preference and actions is None:
        raise ParameterError("preference: the heuristic expert preference (Alg. 4.2) needs "
                             "discrete actions")
    ctx = Context(params, env, actions, rng)
    t0 = time.perf_counter()
    train, test = split_episodes(expert, params.held_out, rng)
    held_out_ll = None
    if test.any():  # report only: the score used below is fitted on every expert episode
        probe = variant.fit_score(ctx, expert.s[train], expert.a[train])
        held_out_ll = float(np.mean(probe.log_likelihood(expert.s[test], expert.a[test])))
    score = variant.fit_score(ctx, expert.s, expert.a)
    # the inverse Bellman step runs over expert AND random transitions (§4.1.2)
    s, a, s2 = (np.concatenate([expert.s, random.s]), np.concatenate([expert.a, random.a]),
                np.concatenate([expert.s2, random.s2]))
    terminated = np.concatenate([expert.terminated, random.terminated])
    gamma = env.gamma if params.gamma is None else params.gamma
    agreement = params.r_hat == "agreement" or params.reward_model == "score"
    r_hat = score_agreement(score, s, a) if agreement else \
        inverse_bellman(score, s, a, s2, terminated, gamma)
    if preference:
        s, a, r_hat = heuristic_expert_preference(s, a, r_hat, expert.s, expert.a, actions)
    if params.reward_model == "score":  # the agreement of the score itself (docs/irl.md)
        reward = AgreementReward(score.tree, score.bounds)
    else:
        reward = variant.fit_reward(ctx, s, a, r_hat)
    fitted = reward.reward(s, a)
    absorbing = params.absorbing or auto_absorbing(env, terminated.any())
    report = {
        "algorithm": params.algorithm, "gamma": gamma, "expert_transitions": len(expert),
        "random_transitions": len(random), "preference": bool(preference),
        "score_held_out_log_likelihood": held_out_ll,
        "score_train_log_likelihood": float(np.mean(score.log_likelihood(expert.s, expert.a))),
        "r_hat_range": [float(r_hat.min()), float(r_hat.max())],
        "reward_range": [float(fitted.min()), float(fitted.max())],
        "reward_fit_rmse": float(np.sqrt(np.mean((fitted - r_hat) ** 2))),
        **_tree_sizes(score, reward, params),
        **({"reward_model": "score"} if params.reward_model == "score" else {}),
        **({"absorbing": absorbing} if absorbing != "zero" else {}),
    }
    if absorbing != "zero":  # the range the map reads is the fitted one (report's range)
        if not np.isfinite(fitted).all():
            raise InputDataError(f"absorbing {absorbing!r}: the fitted reward is not finite "
                                 f"on every transition (range {report['reward_range']}), so "
                                 "it has no range to map; use absorbing 'zero'")
        try:
            reward = AbsorbingReward(reward, absorbing, float(fitted.min()),
                                     float(fitted.max()))
        except ValueError as exc:  # a range whose span overflows
            raise InputDataError(f"absorbing {absorbing!r}: {exc}; use absorbing 'zero'") \
                from exc
    return IRLResult(reward=reward, report=report, fit_time_s=time.perf_counter() - t0)


def auto_absorbing(env: ArmrlEnv, ends: bool = True) -> str:
    """``IRLParams.absorbing`` unset: ``"worst"`` where the task declares a success that a
    termination is not (the cart-pole's: balanced to the time limit, so its terminations
    are falls) and the fitted transitions hold terminations (``ends``), else ``"zero"``
    (the thesis's: the arm's, the reach's and mountain car's terminations are their goals;
    where nothing ends, a map would change only the reward's scale: docs/irl.md, "The
    episode's end")."""
    ended = env.is_success(np.array([True]), np.array([False]))
    return "worst" if ends and env.has_success and not bool(ended[0]) else "zero"


def resolved(params: IRLParams, env: ArmrlEnv) -> IRLParams:
    """``params`` with the domain's IRL defaults (:meth:`ArmrlEnv.irl_defaults`) where a
    field is unset: ``absorbing`` for every variant (what the task's ends are), the rest
    for the CT-CSIRL they were measured on."""
    unset = {k: v for k, v in env.irl_defaults().items() if getattr(params, k) is None
             and (k == "absorbing" or params.algorithm == "ct-csirl")}
    if "reward_model" in unset and params.r_hat is not None:  # r_hat asks for a reward tree
        del unset["reward_model"]
    return dataclasses.replace(params, **unset) if unset else params


def _tree_sizes(score, reward, params: IRLParams) -> dict:
    out = {}
    for label, model in (("score", score), ("reward", reward)):
        tree = getattr(model, "tree", None)
        if tree is not None and (label == "score" or tree is not getattr(score, "tree", None)):
            out[f"{label}_tree"] = {"depth": int(tree.max_depth), "leaves": int(tree.n_leaves),
                                    "min_leaf": params.leaf(label)}
    return out


def _check_compatible(expert: Transitions, random: Transitions, env: ArmrlEnv) -> None:
    for label, tr in (("expert", expert), ("random", random)):
        if len(tr) == 0:
            raise InputDataError(f"{label} transitions: the file holds no transitions")
        if tr.state_names != env.state_names or tr.action_names != env.action_names:
            raise InputDataError(
                f"{label} transitions: states {tr.state_names} / actions {tr.action_names} do "
                f"not match {env.name}'s {env.state_names} / {env.action_names}")


def inverse_bellman(score, s: np.ndarray, a: np.ndarray, s2: np.ndarray,
                    terminated: np.ndarray, gamma: float) -> np.ndarray:
    """r_hat = Q(s, a) - gamma * Q(s', pi_C(s')) (Alg. 4.1 step 3, with the minus sign the
    thesis lost); a terminal transition has no bootstrap term."""
    bootstrap = np.where(terminated, 0.0, score.q_best(s2))
    return score.q(s, a) - gamma * bootstrap


def score_agreement(score, s: np.ndarray, a: np.ndarray) -> np.ndarray:
    """r_hat = Q(s, a) - Q(s, pi_C(s)): how far the action is from the score's own, on the
    score's scale (at most 0).  It is :func:`inverse_bellman`'s r_hat minus F = Q(s,
    pi_C(s)) - gamma Q(s', pi_C(s')), potential-based shaping with potential -Q(s,
    pi_C(s)) (zero at a terminal state), so both rewards have the same optimal policies
    (Ng, Harada & Russell 1999); without F the learners need not cross the penalty F puts
    on entering the states where the expert is precise (docs/irl.md)."""
    return score.q(s, a) - score.q_best(s)


def heuristic_expert_preference(s: np.ndarray, a: np.ndarray, r_hat: np.ndarray,
                                expert_s: np.ndarray, expert_a: np.ndarray,
                                actions: np.ndarray) -> tuple[np.ndarray, ...]:
    """Alg. 4.2: every action the expert did not take in an expert state gets
    r_min = min(r_hat) - 1, added as extra training samples."""
    r_min = r_hat.min() - 1.0
    others = [(expert_s[expert_a[:, 0] != act], act) for act in actions]
    extra_s = np.concatenate([s_ for s_, _ in others])
    extra_a = np.concatenate([np.full((len(s_), 1), act) for s_, act in others])
    return (np.concatenate([s, extra_s]), np.concatenate([a, extra_a]),
            np.concatenate([r_hat, np.full(len(extra_s), r_min)]))


def discrete_actions(env: ArmrlEnv, expert: Transitions, algorithm: str) -> np.ndarray:
    """The action set of a discrete-action variant, or ParameterError."""
    if env.discrete_actions is not None:
        return np.asarray(env.discrete_actions, dtype=float)
    values = np.unique(expert.a)
    if expert.a.shape[1] != 1 or len(values) > 10:
        raise ParameterError(f"algorithm {algorithm}: needs discrete actions, but "
                             f"{env.name} has continuous ones; use ct-csirl")
    return values


def split_episodes(tr: Transitions, fraction: float,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Row masks (train, held out) holding out ``fraction`` of the episodes (at least one
    episode stays in training)."""
    episodes = np.unique(tr.episode)
    n_out = min(round(fraction * len(episodes)), len(episodes) - 1)
    if n_out <= 0:
        return np.ones(len(tr), dtype=bool), np.zeros(len(tr), dtype=bool)
    out = np.isin(tr.episode, rng.choice(episodes, size=n_out, replace=False))
    return ~out, out
