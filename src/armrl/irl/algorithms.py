"""The three CSIRL variants, what each uses as score and as reward model, and the
parameters of ``irl`` (docs/design.md, "Inverse RL").

=========  ====================================  =================================  ==========
variant    score (Alg. 4.1 step 2)               reward (step 5)                    preference
=========  ====================================  =================================  ==========
d-csirl    logistic regression (raw | tabular)   least squares (raw | tabular)      Alg. 4.2
t-csirl    classification tree (gini)            model tree, linear leaves (r2)     Alg. 4.2
ct-csirl   linear-Gaussian tree (log f_CDF)      model tree, linear leaves (r2)     none
=========  ====================================  =================================  ==========
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.irl.logistic import fit_logistic
from armrl.irl.params import IRLParams
from armrl.irl.scores import GaussianTreeScore, ProbabilityScore, action_index
from armrl.rl.basis import TabularBasis, make_basis
from armrl.rl.params import DPGParams
from armrl.rl.reward import LinearReward, TreeReward
from armrl.trees import TreeParams, fit_tree


@dataclass(frozen=True)
class Context:
    """What a variant's fits may use."""

    params: IRLParams
    env: ArmrlEnv
    actions: np.ndarray | None  # the discrete action set (D-, T-CSIRL)
    rng: np.random.Generator

    def basis(self) -> TabularBasis:
        """The domain's one-hot learner grid (D-CSIRL with tabular features), whatever the
        domain's default basis."""
        return make_basis(DPGParams(basis="tabular").resolve(self.env))


@dataclass(frozen=True)
class Variant:
    """One CSIRL variant: its score and reward fits."""

    fit_score: Callable
    fit_reward: Callable
    discrete: bool
    preference: bool


def _d_score(ctx: Context, s: np.ndarray, a: np.ndarray):
    basis = ctx.basis() if ctx.params.features == "tabular" else None
    X = basis.features(s) if basis else s
    labels = ctx.actions[action_index(ctx.actions, a)]
    return ProbabilityScore.logistic(fit_logistic(X, labels, standardize=basis is None), basis)


def _d_reward(ctx: Context, s: np.ndarray, a: np.ndarray, r_hat: np.ndarray):
    basis = ctx.basis() if ctx.params.features == "tabular" else None
    return LinearReward.fit(s, a, r_hat, ctx.params.features, basis, ctx.actions)


def _tree_params(ctx: Context, criterion: str, tree: str) -> TreeParams:
    screen = {} if ctx.params.screen is None else {"screen": ctx.params.screen}
    return TreeParams(criterion=criterion, max_depth=ctx.params.max_depth,
                      min_samples_leaf=ctx.params.leaf(tree), **screen)


def _t_score(ctx: Context, s: np.ndarray, a: np.ndarray):
    labels = ctx.actions[action_index(ctx.actions, a)]
    tree = fit_tree(s, labels, _tree_params(ctx, "gini", "score"),
                    feature_names=ctx.env.state_names, rng=ctx.rng)
    return ProbabilityScore.class_tree(tree)


def _ct_score(ctx: Context, s: np.ndarray, a: np.ndarray):
    tree = fit_tree(s, a, _tree_params(ctx, "log_cdf", "score"),
                    feature_names=ctx.env.state_names, rng=ctx.rng)
    box = ctx.env.action_space
    bounds = np.column_stack([box.low, box.high]) if ctx.params.score_q == "density" else None
    return GaussianTreeScore(tree, bounds)


def _tree_reward(ctx: Context, s: np.ndarray, a: np.ndarray, r_hat: np.ndarray):
    env = ctx.env
    tree = fit_tree(np.column_stack([s, a]), r_hat, _tree_params(ctx, "r2", "reward"),
                    roles=["state"] * s.shape[1] + ["action"] * a.shape[1],
                    feature_names=env.state_names + env.action_names, rng=ctx.rng)
    return TreeReward(tree)


IRL: dict[str, Variant] = {
    "d-csirl": Variant(_d_score, _d_reward, discrete=True, preference=True),
    "t-csirl": Variant(_t_score, _tree_reward, discrete=True, preference=True),
    "ct-csirl": Variant(_ct_score, _tree_reward, discrete=False, preference=False),
}


