"""Cascaded supervised IRL (Alg. 4.1; SPEC 4.3), the parts every variant shares."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.params import Choice, Interval


@dataclass(frozen=True)
class IRLParams:
    """Parameters of ``irl``.

    Attributes
    ----------
    algorithm : ``"d-csirl"``, ``"t-csirl"`` or ``"ct-csirl"`` (SPEC 4.3).
    gamma : discount of the inverse Bellman step (default: the domain's).
    max_depth : depth limit of the score and reward trees (the thesis's 20).
    min_samples_leaf : smallest leaf of the score and reward trees (both, when set).
        Unset, each tree takes its default: 50 for the reward trees of T- and CT-CSIRL
        and for CT-CSIRL's score tree, 5 for T-CSIRL's score tree.  Evidence, CT-CSIRL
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
        "algorithm": Choice(("d-csirl", "t-csirl", "ct-csirl")), "gamma": Interval(0.0, 1.0),
        "max_depth": Interval(1), "min_samples_leaf": Interval(1),
        "features": Choice(("raw", "tabular")), "held_out": Interval(0.0, 0.5)}


    def leaf(self, tree: str) -> int:
        """The smallest leaf size in force for the ``"score"`` or ``"reward"`` tree."""
        if self.min_samples_leaf is not None:
            return self.min_samples_leaf
        return 5 if (tree, self.algorithm) == ("score", "t-csirl") else 50


@dataclass
class IRLResult:
    """A fitted reward, and what the fit report shows."""

    reward: Any
    report: dict[str, Any] = field(default_factory=dict)


def inverse_bellman(score, s: np.ndarray, a: np.ndarray, s2: np.ndarray,
                    terminated: np.ndarray, gamma: float) -> np.ndarray:
    """r_hat = Q(s, a) - gamma * Q(s', pi_C(s')) (Alg. 4.1 step 3, with the minus sign the
    thesis lost); a terminal transition has no bootstrap term."""
    bootstrap = np.where(terminated, 0.0, score.q_best(s2))
    return score.q(s, a) - gamma * bootstrap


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
