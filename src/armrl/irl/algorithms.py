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
from typing import ClassVar

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.irl.logistic import fit_logistic
from armrl.irl.scores import GaussianTreeScore, ProbabilityScore, action_index
from armrl.params import Choice, Interval
from armrl.rl.basis import TabularBasis
from armrl.rl.dpg import DPGParams, make_basis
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
    return TreeParams(criterion=criterion, max_depth=ctx.params.max_depth,
                      min_samples_leaf=ctx.params.leaf(tree))


def _t_score(ctx: Context, s: np.ndarray, a: np.ndarray):
    labels = ctx.actions[action_index(ctx.actions, a)]
    tree = fit_tree(s, labels, _tree_params(ctx, "gini", "score"),
                    feature_names=ctx.env.state_names, rng=ctx.rng)
    return ProbabilityScore.class_tree(tree)


def _ct_score(ctx: Context, s: np.ndarray, a: np.ndarray):
    tree = fit_tree(s, a, _tree_params(ctx, "log_cdf", "score"),
                    feature_names=ctx.env.state_names, rng=ctx.rng)
    return GaussianTreeScore(tree)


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


@dataclass(frozen=True)
class IRLParams:
    """Parameters of ``irl``.

    Attributes
    ----------
    algorithm : the CSIRL variant, ``"d-csirl"``, ``"t-csirl"`` or ``"ct-csirl"``.
    gamma : discount of the inverse Bellman step (default: the domain's).
    max_depth : depth limit of the score and reward trees (the thesis's 20).
    min_samples_leaf : smallest leaf of the score and reward trees (both, when set;
        unset, 50 except 5 for T-CSIRL's score tree).  Evidence, CT-CSIRL
        (three arm tasks): with 5 its linear-Gaussian score tree overfits (held-out
        log-likelihood -22.3 / -12.8 / -18.0 vs -3.6 / -3.2 / -5.1 with 50) and learners
        on the rewards scored -166 / -270 / -354 vs -97 / -180 / -156 over the last 50
        of 200 cycles.  T-CSIRL (discrete cart-pole, masses 0.1 / 1.0 / 2.0 x 5 seeds,
        Fig. 4.1 data): a reward tree with leaves of 5 samples fits four linear
        coefficients to five points and extrapolates wildly (held-out RMSE on r_hat 1.62,
        up to 6.2; |reward| up to 89 beside an r_hat range of [-1.9, 1]) where 50 gives
        0.18 (at most 0.23; |reward| at most 2.5), and learners on the rewards scored
        155 / 175 / 187 vs 178 / 182 / 186 (last 5 of 20 cycles, seeds 0-4; fresh seeds
        5-9: 173 / 140 / 148 vs 183 / 147 / 174); the classification score tree is best
        held out with 5 (log-likelihood -0.009 vs -0.025 with 50, probabilities floored
        at 1e-3).
    features : D-CSIRL only: ``"raw"`` states (the thesis's baseline) or the
        one-hot ``"tabular"`` basis of the domain's learners.
    preference : the heuristic expert preference of Alg. 4.2 (discrete
        actions only); default on for D- and T-CSIRL, off for CT-CSIRL.
    held_out : fraction of expert episodes held out to report the score's
        log-likelihood (the final score is then fitted on all of them).
    """

    algorithm: str = "ct-csirl"
    gamma: float | None = None
    max_depth: int = 20
    min_samples_leaf: int | None = None
    features: str = "raw"
    preference: bool | None = None
    held_out: float = 0.2

    constraints: ClassVar = {
        "algorithm": Choice(tuple(IRL)), "gamma": Interval(0.0, 1.0),
        "max_depth": Interval(1), "min_samples_leaf": Interval(1),
        "features": Choice(("raw", "tabular")), "held_out": Interval(0.0, 0.5)}

    def leaf(self, tree: str) -> int:
        """The smallest leaf size in force for the ``"score"`` or ``"reward"`` tree."""
        if self.min_samples_leaf is not None:
            return self.min_samples_leaf
        return 5 if (tree, self.algorithm) == ("score", "t-csirl") else 50
