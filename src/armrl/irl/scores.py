"""Score functions of CSIRL (Alg. 4.1 step 2): a Q-score Q(s, a) and a decision rule pi_C.

Each score gives ``q(S, A)``, ``q_best(S) = Q(s, pi_C(s))`` and the
per-sample ``log_likelihood(S, A)`` of the expert's actions (for the fit
report).
"""

from __future__ import annotations

import numpy as np

from armrl.irl.logistic import LogisticRegression
from armrl.rl.basis import TabularBasis
from armrl.rl.reward import GaussianLeaves
from armrl.trees import Tree


def action_index(classes: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Column of the nearest class to each discrete action ``a`` (n, 1)."""
    return np.abs(np.asarray(a)[:, :1] - np.asarray(classes, dtype=float)[None, :]).argmin(axis=1)


class ProbabilityScore:
    """Q(s, a) = P(a | s) of a classifier; pi_C(s) its most probable action (D-, T-CSIRL)."""

    def __init__(self, log_proba, classes: np.ndarray, tree: Tree | None = None) -> None:
        self._log_proba, self.classes = log_proba, np.asarray(classes, dtype=float)
        self.tree = tree  # the classification tree, if the score is one

    def log_likelihood(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        logp = self._log_proba(s)
        return logp[np.arange(len(s)), action_index(self.classes, a)]

    def q(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return np.exp(self.log_likelihood(s, a))

    def q_best(self, s: np.ndarray) -> np.ndarray:
        return np.exp(self._log_proba(s).max(axis=1))

    @classmethod
    def logistic(cls, model: LogisticRegression, basis: TabularBasis | None) -> ProbabilityScore:
        """D-CSIRL: logistic regression on raw states, or on their one-hot cells."""
        if basis is None:
            return cls(model.log_proba, model.classes)
        return cls(lambda s: model.log_proba(basis.features(s)), model.classes)

    @classmethod
    def class_tree(cls, tree: Tree) -> ProbabilityScore:
        """T-CSIRL: a classification tree's class probabilities."""
        def log_proba(s: np.ndarray) -> np.ndarray:
            with np.errstate(divide="ignore"):
                return np.log(tree.predict_proba(s))
        return cls(log_proba, tree.leaf_info["classes"], tree)


class GaussianTreeScore:
    """CT-CSIRL (§4.4.1): Q(s, a) = f_CDF(a; mu(s), sigma^2) of a linear-Gaussian tree,
    floored at 1e-20 (eq. 4.6); pi_C(s) = the leaf mean mu(s).

    With ``bounds`` (``IRLParams.score_q="density"``, docs/irl.md, "The score's Q"):
    Q(s, a) = log N(a; pi_C(s), max(sigma(s), delta)^2) summed over actions, pi_C(s) the
    leaf mean clipped to ``bounds`` (n_action, 2): a slope toward the expert's action
    wherever the learner acts, where f_CDF saturates at 1 and at its floor."""

    def __init__(self, tree: Tree, bounds: np.ndarray | None = None) -> None:
        self.tree = tree
        self.bounds = None if bounds is None else np.asarray(bounds, dtype=float)

    def log_likelihood(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return self.tree.log_prob(s, a)

    def pi_c(self, s: np.ndarray) -> np.ndarray:
        """The score's action (n, n_action): the leaf mean (clipped with ``bounds``)."""
        return GaussianLeaves(self.tree, s, self.bounds).action

    def q(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return GaussianLeaves(self.tree, s, self.bounds).q(a)

    def q_best(self, s: np.ndarray) -> np.ndarray:
        leaves = GaussianLeaves(self.tree, s, self.bounds)
        return leaves.q(leaves.action)
