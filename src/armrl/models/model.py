"""Task models for matching (thesis §6.3, docs/design.md §10): transition (s, a) -> s' and
reward (s, a) -> r, as linear-Gaussian trees or plain linear-Gaussians.

Two scores of a batch, each baseline-adjusted by the model's own value on its training
data (§6.6.3):

- ``"gaussian"`` (the default, beyond the thesis): the per-sample Gaussian log
  density, each leaf's sigma floored at ``density_floor`` times the output's training
  standard deviation, summarised as the training data was and minus that.  It does
  not saturate: a neighbouring task's residuals, a few sigmas out, cost a few nats
  each.  A transition model's batch is summarised by its *median* (other dynamics
  move every sample, and a few samples in a leaf with a tiny sigma would sink a
  mean); a reward model's by its *mean*, each sample's log density clipped from below
  at the training 1st percentile (learned rewards of different goals differ on the
  few samples near the goals, which a median ignores).  Measured on Tables 6.1 and
  6.2's arm tasks (docs/design.md §10.7): the median put 35 of 35 transition batches
  on their own model and 9 of 15 reward batches, the clipped mean 34 of 35 and 15 of 15.
- ``"f_cdf"`` (the thesis's, Tables 6.1-6.4): the *mean* log f_CDF per sample (eq. 6.4
  divided by n) minus the training mean.  Its box (0.1 x the output's standard
  deviation) is far wider than a good model's residuals, so every sample near the
  model scores about 0 and close tasks tie (docs/design.md §10.7).

Rejection (§7.2), either score: a model keeps the ``reject_percentile`` percentile of
its training log-likelihoods; a batch whose median log-likelihood falls below it does
not match.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.errors import InputDataError, ParameterError
from armrl.io.transitions import Transitions
from armrl.models.params import ModelParams
from armrl.trees import Tree, TreeParams, fit_tree

KINDS = ("transition", "reward")  # the thesis's lists; the library adds "demonstration"
CLIP_PERCENTILE = 1.0  # the gaussian score's clip of a reward model's log densities
REJECT_SLACK = 1e-9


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
    """A fitted transition or reward model of one task.

    ``baseline`` is the training data's log-likelihoods summarised as the score does
    (:meth:`summary`); ``sigma_min`` is the ``gaussian`` score's floor, one per output,
    and ``clip_below`` its clip of a reward model's log densities (the training 1st
    percentile; -inf where nothing is clipped).
    """

    kind: str
    tree: Tree
    inputs: tuple[int, ...]  # columns of [s, a] the model reads
    baseline: float
    reject_below: float  # reject_percentile-th percentile of the training log-likelihoods
    n_train: int
    params: dict
    score_kind: str = "f_cdf"
    sigma_min: tuple[float, ...] = ()
    clip_below: float = -np.inf

    def summary(self, ll: np.ndarray) -> float:
        """A batch's log-likelihoods in one number (see the module): the mean (``f_cdf``,
        eq. 6.4 / n), the median (``gaussian``, transition) or the clipped mean
        (``gaussian``, reward)."""
        if self.score_kind == "f_cdf":
            return float(np.mean(ll))
        if self.kind == "transition":
            return float(np.median(ll))
        return float(np.mean(np.maximum(ll, self.clip_below)))

    def log_likelihood(self, tr: Transitions) -> np.ndarray:
        """Per-sample log-likelihood of the batch's s' (or r) given (s, a): log f_CDF
        (eq. 4.6, floored) or the floored Gaussian log density, as ``score_kind`` says."""
        X = np.column_stack([tr.s, tr.a])[:, list(self.inputs)]
        if self.score_kind == "f_cdf":
            return self.tree.log_prob(X, targets(tr, self.kind))
        return self.tree.log_density(X, targets(tr, self.kind), np.array(self.sigma_min))

    def assess(self, tr: Transitions) -> tuple[float, float]:
        """:meth:`score` and :meth:`margin` of a batch from one log-likelihood pass."""
        ll = self.log_likelihood(tr)
        return float(self.summary(ll) - self.baseline), \
            float(np.median(ll) - self.reject_below)

    def score(self, tr: Transitions) -> float:
        """Baseline-adjusted score of a batch (Tables 6.1-6.4; see the module)."""
        return self.assess(tr)[0]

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
                "n_train": self.n_train, "params": self.params, "score": self.score_kind,
                "sigma_min": list(self.sigma_min), "clip_below": self.clip_below}

    @classmethod
    def from_data(cls, data: dict) -> TaskModel:
        """A saved model; one saved before the ``gaussian`` score scores with f_CDF."""
        return cls(data["kind"], Tree.from_dict(data["tree"]), tuple(data["inputs"]),
                   float(data["baseline"]), float(data["reject_below"]), int(data["n_train"]),
                   dict(data["params"]), str(data.get("score", "f_cdf")),
                   tuple(float(v) for v in data.get("sigma_min", ())),
                   float(data.get("clip_below", -np.inf)))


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
    screen = {} if params.screen is None else {"screen": params.screen}
    tree_params = TreeParams(criterion="log_cdf", max_depth=depth,
                             min_samples_leaf=params.min_leaf, **screen)
    sd = Y.std(axis=0)
    sigma_min = tuple(float(v) for v in params.density_floor * np.where(sd > 0, sd, 1.0))
    best = None
    for cols in itertools.combinations(range(n_inputs), k):  # best subset (§6.6.3)
        tree = fit_tree(X[:, cols], Y, tree_params, feature_names=[names[c] for c in cols],
                        rng=rng)
        model = TaskModel(kind, tree, tuple(int(c) for c in cols), 0.0, 0.0, len(tr), {},
                          params.score, sigma_min)
        ll = model.log_likelihood(tr)
        if params.score == "gaussian" and kind == "reward":
            model.clip_below = float(np.percentile(ll, CLIP_PERCENTILE))
        model.baseline = model.summary(ll)
        if best is None or model.baseline > best[0].baseline:
            best = (model, ll)
    model, ll = best
    model.reject_below = float(np.percentile(ll, params.reject_percentile))
    model.params = {"model": params.model, "max_depth": depth,
                    "inputs": [names[c] for c in model.inputs], "min_leaf": params.min_leaf,
                    "reject_percentile": params.reject_percentile, "score": params.score}
    return model
