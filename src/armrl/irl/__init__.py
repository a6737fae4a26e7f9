"""Inverse RL from demonstrations: D-, T- and CT-CSIRL (thesis Ch. 4, SPEC 4.3)."""

from __future__ import annotations

import time

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import InputDataError, ParameterError
from armrl.io.transitions import Transitions
from armrl.irl.algorithms import IRL, Context
from armrl.irl.core import (
    IRLParams,
    IRLResult,
    discrete_actions,
    heuristic_expert_preference,
    inverse_bellman,
    split_episodes,
)

__all__ = ["IRL", "IRLParams", "IRLResult", "fit_irl", "heuristic_expert_preference",
           "inverse_bellman"]


def fit_irl(expert: Transitions, random: Transitions, env: ArmrlEnv, params: IRLParams,
            rng: np.random.Generator) -> IRLResult:
    """Alg. 4.1 / 4.4: score from the expert, inverse Bellman over expert and random
    transitions, (preference,) reward regression.  Returns the reward and a fit report."""
    _check_compatible(expert, random, env)
    variant = IRL[params.algorithm]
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
    r_hat = inverse_bellman(score, s, a, s2, terminated, gamma)
    if preference:
        s, a, r_hat = heuristic_expert_preference(s, a, r_hat, expert.s, expert.a, actions)
    reward = variant.fit_reward(ctx, s, a, r_hat)
    fitted = reward.reward(s, a)
    report = {
        "algorithm": params.algorithm, "gamma": gamma, "expert_transitions": len(expert),
        "random_transitions": len(random), "preference": bool(preference),
        "score_held_out_log_likelihood": held_out_ll,
        "score_train_log_likelihood": float(np.mean(score.log_likelihood(expert.s, expert.a))),
        "r_hat_range": [float(r_hat.min()), float(r_hat.max())],
        "reward_range": [float(fitted.min()), float(fitted.max())],
        "reward_fit_rmse": float(np.sqrt(np.mean((fitted - r_hat) ** 2))),
        "fit_time_s": time.perf_counter() - t0,
        **_tree_sizes(score, reward, params),
    }
    return IRLResult(reward=reward, report=report)


def _tree_sizes(score, reward, params: IRLParams) -> dict:
    out = {}
    for label, model in (("score", score), ("reward", reward)):
        tree = getattr(model, "tree", None)
        if tree is not None:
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
