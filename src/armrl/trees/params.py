"""Tree and forest parameters, validated once at the edge (SPEC 4.4).

Each parameter set is a frozen dataclass with a docstring per field and a
declarative table of allowed values (like scikit-learn's parameter
constraints).  ``__post_init__`` checks the table and raises
:class:`armrl.errors.ParameterError` naming the field.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from numbers import Integral, Real
from typing import Any

from armrl.errors import ParameterError

CRITERION_NAMES = ("sse", "r2", "linear_sse", "log_cdf", "gini", "entropy")


@dataclass(frozen=True)
class Choice:
    """The value must be one of ``options``."""

    options: tuple

    def check(self, value: Any) -> str | None:
        if value in self.options:
            return None
        return f"must be one of {', '.join(map(repr, self.options))}, got {value!r}"


@dataclass(frozen=True)
class Number:
    """A number in ``[low, high]`` (``low`` excluded when ``open_low``); ``None`` if allowed."""

    kind: type
    low: float = -math.inf
    high: float = math.inf
    open_low: bool = False
    none_ok: bool = False

    def check(self, value: Any) -> str | None:
        if value is None:
            return None if self.none_ok else "must not be None"
        wanted = Integral if self.kind is int else Real
        if isinstance(value, bool) or not isinstance(value, wanted):
            return f"must be {'an integer' if self.kind is int else 'a number'}, got {value!r}"
        below = value <= self.low if self.open_low else value < self.low
        if below or value > self.high or (isinstance(value, float) and math.isnan(value)):
            low = "(" if self.open_low else "["
            return f"must be in {low}{self.low}, {self.high}], got {value!r}"
        return None


@dataclass(frozen=True)
class PositiveFloats:
    """``None``, a positive number, or a non-empty sequence of positive numbers."""

    def check(self, value: Any) -> str | None:
        if value is None:
            return None
        values = value if isinstance(value, tuple | list) else (value,)
        ok = len(values) > 0 and all(
            isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0
            for v in values
        )
        return None if ok else f"must be None, a positive number or positive numbers, got {value!r}"


def _validate(params: Any, table: dict) -> None:
    for item in fields(params):
        message = table[item.name].check(getattr(params, item.name))
        if message is not None:
            raise ParameterError(f"{type(params).__name__}.{item.name} {message}")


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
    """``"exact"`` scores every unique threshold, ``"candidates"`` at most
    ``max_candidates`` rank-quantile thresholds per feature and node, ``"bins"`` only the
    binary splits at ``max_candidates`` global quantiles of each feature (fixed before
    growth, as linear-tree's and LightGBM's bins; ternary splits unrestricted); ``"auto"``
    is ``"candidates"`` for ``log_cdf`` (no sufficient statistics) and ``"exact"``
    otherwise."""
    max_candidates: int = 255
    """Size of the candidate threshold set (per feature, node and split shape; with
    ``"bins"``, global quantiles per feature)."""
    max_features: int | None = None
    """Features drawn at random per node; ``None``: all of them."""
    delta: float | tuple[float, ...] | None = None
    """Half-width of the f_CDF box (eq. 4.6), one per output (or one for all);
    ``None``: ``delta_scale`` times each output's standard deviation in the training data."""
    delta_scale: float = 0.1
    """Default delta relative to the output's standard deviation (1 if that is 0)."""
    sigma_floor: float = 1e-3
    """Leaf standard deviations are floored at ``sigma_floor * delta`` (exact fits)."""

    def __post_init__(self) -> None:
        _validate(self, _TREE_CONSTRAINTS)
        if self.splitter == "random" and self.thresholds in ("candidates", "bins"):
            raise ParameterError(f"TreeParams.thresholds {self.thresholds!r} has no effect with "
                                 "splitter 'random' (one drawn threshold per feature)")

    def to_dict(self) -> dict:
        """JSON-able dict of the fields."""
        out = asdict(self)
        if isinstance(out["delta"], tuple | list):
            out["delta"] = [float(v) for v in out["delta"]]
        return out


_TREE_CONSTRAINTS = {
    "criterion": Choice(CRITERION_NAMES),
    "split": Choice(("ternary", "binary")),
    "splitter": Choice(("best", "random")),
    "max_depth": Number(int, 0, none_ok=True),
    "min_samples_split": Number(int, 2),
    "min_samples_leaf": Number(int, 1),
    "thresholds": Choice(("auto", "exact", "candidates", "bins")),
    "max_candidates": Number(int, 1),
    "max_features": Number(int, 1, none_ok=True),
    "delta": PositiveFloats(),
    "delta_scale": Number(float, 0.0, open_low=True),
    "sigma_floor": Number(float, 0.0, open_low=True),
}


def _extra_trees() -> TreeParams:
    return TreeParams(splitter="random", split="binary")


@dataclass(frozen=True)
class ForestParams:
    """An averaging ensemble of randomised trees (the FQI ensemble, SPEC 4.5)."""

    n_estimators: int = 50
    """Number of trees."""
    tree: TreeParams = field(default_factory=_extra_trees)
    """Parameters of every tree (default: extra-trees, binary random splits)."""

    def __post_init__(self) -> None:
        _validate(self, _FOREST_CONSTRAINTS)

    def to_dict(self) -> dict:
        """JSON-able dict of the fields."""
        return {"n_estimators": self.n_estimators, "tree": self.tree.to_dict()}


@dataclass(frozen=True)
class _IsTreeParams:
    def check(self, value: Any) -> str | None:
        ok = isinstance(value, TreeParams)
        return None if ok else f"must be a TreeParams, got {type(value).__name__}"


_FOREST_CONSTRAINTS = {"n_estimators": Number(int, 1), "tree": _IsTreeParams()}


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
