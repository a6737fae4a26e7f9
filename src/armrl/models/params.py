"""How a task model is made (``models`` and ``match``), declared apart from the code that
fits it (the commands build their options without importing the tree engine;
docs/design.md §14, "Start-up")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from armrl.params import IF_SET, Choice, Interval

SCORES = ("gaussian", "f_cdf")
"""How a model scores a batch (:mod:`armrl.models.model`)."""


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
    score : ``"gaussian"`` (floored Gaussian log density: a transition batch's median,
        a reward batch's clipped mean; the default) or ``"f_cdf"`` (the thesis's mean
        log f_CDF, Tables 6.1-6.4); see the module.
    density_floor : ``gaussian`` only: leaf standard deviations are floored at this
        times the output's standard deviation in the training data.
    end_floor, end_radius : the demonstration model (:mod:`armrl.models.demonstration`):
        its end-state standard deviations are floored at ``end_floor`` times each state
        dimension's range over the demonstrations, and a batch whose median end state
        is more than ``end_radius`` floored standard deviations away is rejected.
    screen : an ``lg-tree``'s split search evaluates eq. 4.9 on this many candidates per
        node and feature, those the Gram statistics rank first (default: the tree
        engine's, 64); 0: on every candidate, the thesis's search (docs/design.md §6.2).
    """

    model: str = "lg-tree"
    max_depth: int = 3
    inputs: int | None = None
    min_leaf: int = 20
    reject_percentile: float = 30.0
    score: str = "gaussian"
    density_floor: float = 0.01
    end_floor: float = 0.1
    end_radius: float = 2.0
    screen: int | None = field(default=None, metadata=IF_SET)

    constraints: ClassVar = {"model": Choice(("lg-tree", "lg")), "max_depth": Interval(0),
                             "inputs": Interval(1), "min_leaf": Interval(1),
                             "reject_percentile": Interval(0.0, 100.0),
                             "score": Choice(SCORES),
                             "density_floor": Interval(0.0, open_low=True),
                             "end_floor": Interval(0.0, open_low=True),
                             "end_radius": Interval(0.0, open_low=True),
                             "screen": Interval(0)}
