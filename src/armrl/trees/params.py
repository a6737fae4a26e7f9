"""Tree and forest parameters, validated once at the edge (docs/design.md §6).

Each parameter set is a frozen dataclass with a docstring per field and a
declarative table of allowed values (like scikit-learn's parameter
constraints).  ``__post_init__`` checks the table and raises
:class:`armrl.errors.ParameterError` naming the field.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from numbers import Real
from typing import Any, ClassVar

from armrl.errors import ParameterError
from armrl.params import Choice, Interval, validate_fields

CRITERION_NAMES = ("sse", "r2", "linear_sse", "log_cdf", "gini", "entropy")


@dataclass(frozen=True)
class PositiveFloats:
    """``None``, a positive number, or a non-empty sequence of positive numbers."""

    def check(self, where: str, value: Any) -> None:
        values = value if isinstance(value, tuple | list) else (value,)
        ok = len(values) > 0 and all(
            isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0
            for v in values
        )
        if not ok:
            raise ParameterError(f"{where}: must be None, a positive number or positive "
                                 f"numbers, got {value!r}")


@dataclass(frozen=True)
class TreeParams:
    """Hyper-parameters of one regression or classification tree (thesis §2.6, §4.2.2, §4.4)."""

    criterion: str = "sse"
    """Split criterion, which also fixes the leaf model: ``"sse"`` constant leaves,
    ``"r2"`` linear leaves (eq. 4.4), ``"log_cdf"`` linear-Gaussian leaves (eq. 4.6, 4.9),
    ``"gini"`` / ``"entropy"`` class-probability leaves."""
    split: str = "ternary"
    """``"ternary"`` (<, =, > children, §2.6.2) or ``"binary"``."""
    splitter: str = "best"
    """``"best"`` (best threshold per feature) or ``"random"`` (one uniform random threshold
    per drawn feature, extra-trees, Geurts et al. 2006; always binary)."""
    max_depth: int | None = None
    """Nodes at this depth become leaves (root depth 0); ``None``: no limit."""
    min_samples_split: int = 2
    """A node with fewer samples becomes a leaf (Alg. 4.3's M)."""
    min_samples_leaf: int = 1
    """Every non-empty child of a split holds at least this many samples."""
    thresholds: str = "auto"
    """``"exact"`` scores every unique threshold (``log_cdf``: those its ``screen`` keeps),
    ``"candidates"`` at most ``max_candidates`` rank-quantile thresholds per feature and
    node, ``"bins"`` only the binary splits at ``max_candidates`` global quantiles of each
    feature (fixed before growth, as linear-tree's and LightGBM's bins; ternary splits
    unrestricted); ``"auto"`` is ``"candidates"`` for ``log_cdf`` (no sufficient
    statistics) and ``"exact"`` otherwise."""
    max_candidates: int = 255
    """Size of the candidate threshold set (per feature, node and split shape; with
    ``"bins"``, global quantiles per feature)."""
    max_features: int | None = None
    """Features drawn at random per node; ``None``: all of them."""
    split_search: str = "exact"
    """How the ``"best"`` splitter finds a node's best split: ``"exact"`` from prefix sums
    along each feature's sorted order (every candidate of ``thresholds``), ``"hist"`` from
    per-bin sums of the features quantised once at ``max_candidates`` global quantiles
    (:mod:`armrl.trees.hist`; the candidates of ``thresholds="bins"``, compiled; ``sse``,
    binary splits)."""
    screen: int = 64
    """``log_cdf`` only: per node, feature and split shape, eq. 4.9 is evaluated on the
    ``screen`` candidates whose score the children's Gram statistics predict best (their
    counts times the mean log f_CDF of Gaussian residuals of their sigmas), not on every
    candidate; 0: on every candidate (the thesis's search).  64: the tree of every
    candidate on 27 of 28 demonstration sets, 32 on 21, 8 on 6 (bench/screen.py;
    docs/design.md §6.2)."""
    delta: float | tuple[float, ...] | None = None
    """Half-width of the f_CDF box (eq. 4.6), one per output (or one for all);
    ``None``: ``delta_scale`` times each output's standard deviation in the training data."""
    delta_scale: float = 0.1
    """Default delta relative to the output's standard deviation (1 if that is 0)."""
    sigma_floor: float = 1e-3
    """Leaf standard deviations are floored at ``sigma_floor * delta`` (exact fits)."""

    constraints: ClassVar = {
        "criterion": Choice(CRITERION_NAMES),
        "split": Choice(("ternary", "binary")),
        "splitter": Choice(("best", "random")),
        "max_depth": Interval(0),
        "min_samples_split": Interval(2),
        "min_samples_leaf": Interval(1),
        "thresholds": Choice(("auto", "exact", "candidates", "bins")),
        "max_candidates": Interval(1),
        "max_features": Interval(1),
        "split_search": Choice(("exact", "hist")),
        "screen": Interval(0),
        "delta": PositiveFloats(),
        "delta_scale": Interval(0.0, open_low=True),
        "sigma_floor": Interval(0.0, open_low=True),
    }

    def __post_init__(self) -> None:
        validate_fields(self, "TreeParams")
        if self.splitter == "random" and self.thresholds in ("candidates", "bins"):
            raise ParameterError(f"TreeParams.thresholds {self.thresholds!r} has no effect with "
                                 "splitter 'random' (one drawn threshold per feature)")

        if self.split_search == "hist" and (self.criterion, self.split, self.splitter,
                                            self.thresholds) != ("sse", "binary", "best",
                                                                 "auto"):
            raise ParameterError(
                "TreeParams.split_search 'hist' needs criterion 'sse', split 'binary', splitter "
                f"'best' and thresholds 'auto' (its candidates are its bins), got criterion "
                f"{self.criterion!r}, split {self.split!r}, splitter {self.splitter!r}, "
                f"thresholds {self.thresholds!r}")

    def to_dict(self) -> dict:
        """JSON-able dict of the fields (``split_search`` only when not ``"exact"``, ``screen``
        only for ``log_cdf``, where it acts: the other trees saved before they existed keep
        their bytes)."""
        out = asdict(self)
        if out["split_search"] == "exact":
            del out["split_search"]
        if out["criterion"] != "log_cdf":
            del out["screen"]
        if isinstance(out["delta"], tuple | list):
            out["delta"] = [float(v) for v in out["delta"]]
        return out


def _extra_trees() -> TreeParams:
    return TreeParams(splitter="random", split="binary")


@dataclass(frozen=True)
class ForestParams:
    """An averaging ensemble of randomised trees (the FQI ensemble, docs/design.md §9)."""

    n_estimators: int = 50
    """Number of trees."""
    tree: TreeParams = field(default_factory=_extra_trees)
    """Parameters of every tree (default: extra-trees, binary random splits)."""

    constraints: ClassVar = {"n_estimators": Interval(1)}  # tree: its type hint

    def __post_init__(self) -> None:
        validate_fields(self, "ForestParams")

    def to_dict(self) -> dict:
        """JSON-able dict of the fields."""
        return {"n_estimators": self.n_estimators, "tree": self.tree.to_dict()}


def tree_params_from_dict(data: dict) -> TreeParams:
    """Inverse of :meth:`TreeParams.to_dict` (unknown keys raise ParameterError)."""
    known = {item.name for item in fields(TreeParams)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ParameterError(f"TreeParams: unknown field(s) {', '.join(unknown)}")
    values = dict(data)
    if isinstance(values.get("delta"), list):
        values["delta"] = tuple(values["delta"])
    return TreeParams(**values)
