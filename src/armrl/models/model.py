"""Task models for matching (thesis §6.3, docs/design.md §10): transition (s, a) -> s' and
reward (s, a) -> r, as linear-Gaussian trees or plain linear-Gaussians.

Score of a batch (eq. 6.4 divided by n, the thesis's "log odds"): the mean
log f_CDF per sample, minus the model's own mean on its training data (the
baseline adjustment of §6.6.3).  Rejection (§7.2): a model keeps the
``reject_percentile`` percentile of its training log-likelihoods; a batch
whose median log-likelihood falls below it does not match.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from armrl.errors import InputDataError, ParameterError
from armrl.io.transitions import Transitions
from armrl.params import Choice, Interval
from armrl.trees import Tree, TreeParams, fit_tree

KINDS = ("transition", "reward")
REJECT_SLACK = 1e-9


@dataclass(frozen=True)
class ModelParams:
    """How a task model is made.

    Attributes
    ----------
    model : ``"lg-tree"`` (linear-Gaussian tree, multi-output for s') or ``"lg"`` (one
        linear-Gaussian: a tree of depth 0).
    max_depth : depth of an ``lg-tree`` (the thesis's 3).
    inputs : ``lg`` only: keep the best ``inputs`` of the (state, action) inputs, by
        best subset over all combinations (§6.6.3) (default: all of them).
    min_leaf : smallest leaf of an ``lg-tree``.
    reject_percentile : percentile of the training log-likelihoods below which a
        batch's median is rejected (§7.2's N_reject).
    """

    model: str = "lg-tree"
    max_depth: int = 3
    inputs: int | None = None
    min_leaf: int = 20
    reject_percentile: float = 30.0

    constraints: ClassVar = {"model": Choice(("lg-tree", "lg")), "max_depth": Interval(0),
                             "inputs": Interval(1), "min_leaf": Interval(1),
                             "reject_percentile": Interval(0.0, 100.0)}


def targets(tr: Transitions, kind: str) -> np.ndarray:
    """What a model of ``kind`` predicts: s' (n, d_s) or r (n, 1)."""
    if kind == "transition":
        return tr.s2
    known = np.isfinite(tr.r)
    if not known.all():
        raise InputDataError(f"row {int(np.flatnonzero(~known)[0])}, column 'r': a reward "
                             "model needs known rewards (relabel with a reward artifact)")
    return tr.r[:, None]


@dataclass
class TaskModel:
    """A fitted transition or reward model of one task."""

    kind: str
    tree: Tree
    inputs: tuple[int, ...]  # columns of [s, a] the model reads
    baseline: float  # mean training log-likelihood per sample
    reject_below: float  # reject_percentile-th percentile of the training log-likelihoods
    n_train: int
    params: dict

    def log_likelihood(self, tr: Transitions) -> np.ndarray:
        """Per-sample log f_CDF of the batch's s' (or r) given (s, a), floored (eq. 4.6)."""
        X = np.column_stack([tr.s, tr.a])[:, list(self.inputs)]
        return self.tree.log_prob(X, targets(tr, self.kind))

    def assess(self, tr: Transitions) -> tuple[float, float]:
        """:meth:`score` and :meth:`margin` of a batch from one log-likelihood pass."""
        ll = self.log_likelihood(tr)
        return float(np.mean(ll) - self.baseline), float(np.median(ll) - self.reject_below)

    def score(self, tr: Transitions) -> float:
        """Baseline-adjusted mean log-likelihood per sample (Tables 6.1-6.4)."""
        return float(np.mean(self.log_likelihood(tr)) - self.baseline)

    def margin(self, tr: Transitions) -> float:
        """The batch's median log-likelihood minus the model's p_reject: what §7.2's
        rejection tests (below zero rejects)."""
        return self.assess(tr)[1]

    def rejects(self, tr: Transitions) -> bool:
        """§7.2: the batch's median log-likelihood is below the model's p_reject (less a
        1e-9 that absorbs rounding where the model fits exactly and both are about 0)."""
        return rejected(self.margin(tr))

    def to_data(self) -> dict[str, Any]:
        return {"kind": self.kind, "tree": self.tree.to_dict(), "inputs": list(self.inputs),
                "baseline": self.baseline, "reject_below": self.reject_below,
                "n_train": self.n_train, "params": self.params}

    @classmethod
    def from_data(cls, data: dict) -> TaskModel:
        return cls(data["kind"], Tree.from_dict(data["tree"]), tuple(data["inputs"]),
                   float(data["baseline"]), float(data["reject_below"]), int(data["n_train"]),
                   dict(data["params"]))


def rejected(margin: float) -> bool:
    """§7.2's rejection of a batch with this :meth:`TaskModel.margin`."""
    return bool(margin < -REJECT_SLACK)


def fit_model(tr: Transitions, kind: str, params: ModelParams,
              rng: np.random.Generator | None = None) -> TaskModel:
    """A transition or reward model of one task's transitions."""
    if kind not in KINDS:
        raise ParameterError(f"kind: expected one of {KINDS}, got {kind!r}")
    X, Y = np.column_stack([tr.s, tr.a]), targets(tr, kind)
    names = [f"s_{n}" for n in tr.state_names] + [f"a_{n}" for n in tr.action_names]
    n_inputs = X.shape[1]
    k = n_inputs if params.inputs is None else params.inputs
    if k > n_inputs:
        raise ParameterError(f"inputs: at most {n_inputs} ({', '.join(names)}), got {k}")
    depth = params.max_depth if params.model == "lg-tree" else 0
    tree_params = TreeParams(criterion="log_cdf", max_depth=depth,
                             min_samples_leaf=params.min_leaf)
    best = None
    for cols in itertools.combinations(range(n_inputs), k):  # best subset (§6.6.3)
        tree = fit_tree(X[:, cols], Y, tree_params, feature_names=[names[c] for c in cols],
                        rng=rng)
        ll = tree.log_prob(X[:, cols], Y)
        if best is None or ll.mean() > best[2].mean():
            best = (cols, tree, ll)
    cols, tree, ll = best
    return TaskModel(kind=kind, tree=tree, inputs=tuple(int(c) for c in cols),
                     baseline=float(ll.mean()),
                     reject_below=float(np.percentile(ll, params.reject_percentile)),
                     n_train=len(tr), params={"model": params.model, "max_depth": depth,
                                              "inputs": [names[c] for c in cols],
                                              "min_leaf": params.min_leaf,
                                              "reject_percentile": params.reject_percentile})
