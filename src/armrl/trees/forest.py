"""An averaging forest of trees (the FQI ensemble, docs/design.md §9.3), fitted in parallel
with joblib threads (the compiled tree kernels release the GIL; processes would pickle every
tree back).

Tree ``i`` gets its own generator from ``np.random.SeedSequence(seed).spawn(n)``,
so the forest is the same for every ``n_jobs``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from joblib import Parallel, delayed

from armrl.errors import ArtifactError
from armrl.trees.builder import fit_tree
from armrl.trees.line import flatten_forest
from armrl.trees.params import ForestParams
from armrl.trees.route import forest_levels, forest_sum
from armrl.trees.tree import Tree


@dataclass(eq=False)
class Forest:
    """N fitted trees; predictions are their average."""

    trees: list
    params: dict = field(default_factory=dict)

    @property
    def n_estimators(self) -> int:
        return len(self.trees)

    @property
    def feature_roles(self) -> tuple:
        return self.trees[0].feature_roles

    @cached_property
    def flat(self) -> tuple:
        """The trees' node arrays joined for the compiled Q-MAX walk (computed once: a
        policy acting with the forest walks it at every step)."""
        return flatten_forest(self.trees)

    @cached_property
    def levels(self) -> tuple | None:
        """The trees' node arrays for the compiled predict of constant one-output leaves
        on one feature count (:func:`~armrl.trees.route.forest_levels`), or None: the
        trees' own predict (other leaves, trees that disagree on their features, or more
        nodes than int32 ids)."""
        first = self.trees[0]
        if any(t.leaf_kind != "constant" or t.n_outputs != 1 or t.n_features != first.n_features
               for t in self.trees):
            return None
        return forest_levels(self.trees)

    def predict(self, X: np.ndarray, n_jobs: int = 1) -> np.ndarray:
        """Mean prediction of the trees, shaped like one tree's: the sum in tree order
        over the number of trees (the same bits on either path and for any ``n_jobs``,
        the threads sharing the rows of the compiled path)."""
        first = self.trees[0]
        if self.levels is not None:
            X = np.ascontiguousarray(first.check_X(X))
            total = forest_sum(self.levels, X, n_jobs) / len(self.trees)
            return total if first.output_1d else total[:, None]
        total = first.predict(X)
        for tree in self.trees[1:]:
            total = total + tree.predict(X)
        return total / len(self.trees)

    def describe(self) -> str:
        """Human-readable summary: size and depth of the trees, then the first tree's top."""
        depths = [t.max_depth for t in self.trees]
        leaves = [t.n_leaves for t in self.trees]
        head = (
            f"forest of {len(self.trees)} trees: depth {min(depths)}-{max(depths)}, "
            f"leaves {min(leaves)}-{max(leaves)} (mean {np.mean(leaves):.0f})\nfirst tree:\n"
        )
        return head + self.trees[0].describe(max_depth=1)

    def to_dict(self) -> dict:
        """Plain data for :func:`armrl.io.artifacts.save_artifact`."""
        return {"format": 1, "trees": [t.to_dict() for t in self.trees], "params": self.params}

    @classmethod
    def from_dict(cls, data: dict) -> Forest:
        """Inverse of :meth:`to_dict` (ArtifactError on a malformed payload)."""
        try:
            return cls([Tree.from_dict(t) for t in data["trees"]], dict(data["params"]))
        except (KeyError, TypeError) as exc:
            raise ArtifactError(f"malformed forest payload ({exc})") from exc


def fit_forest(
    X: np.ndarray,
    y: np.ndarray,
    params: ForestParams | None = None,
    *,
    roles: Sequence[str] | None = None,
    feature_names: Sequence[str] | None = None,
    seed: int | None = 0,
    n_jobs: int = 1,
) -> Forest:
    """Fit ``params.n_estimators`` trees on all of ``(X, y)``, each with its own seed.

    Parameters
    ----------
    X, y, roles, feature_names : as for :func:`armrl.trees.fit_tree`.
    params : forest parameters (default :class:`ForestParams`: 50 extra-trees).
    seed : root of the per-tree seeds (``SeedSequence(seed).spawn``).
    n_jobs : joblib worker threads; results do not depend on it.
    """
    params = ForestParams() if params is None else params
    seeds = np.random.SeedSequence(seed).spawn(params.n_estimators)
    job = delayed(fit_tree)
    # the root's row order, the same for every tree: sorted once (the compiled growth's)
    order = np.argsort(X[:, 0], kind="stable") if isinstance(X, np.ndarray) and \
        X.ndim == 2 and X.shape[1] else None  # (a malformed X: fit_tree says why)
    kwargs = {"roles": roles, "feature_names": feature_names, "order": order}
    trees = Parallel(n_jobs=n_jobs, prefer="threads")(
        job(X, y, params.tree, rng=np.random.default_rng(s), **kwargs) for s in seeds
    )
    return Forest(list(trees), params.to_dict())
