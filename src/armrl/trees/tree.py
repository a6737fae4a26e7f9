"""The fitted tree: parallel flat node arrays, like scikit-learn's ``tree_``.

Node ``i`` is internal when ``feature[i] >= 0``: rows with ``x[feature] <
threshold`` go to ``children_lt[i]``, ``== threshold`` to ``children_eq[i]``,
``> threshold`` to ``children_gt[i]``.  A binary node has ``children_eq[i] ==
children_gt[i]``.  Leaves have ``LEAF`` children, ``UNDEFINED`` feature and a
NaN threshold.  ``node_values`` holds the leaf-model parameters of every node
(internal nodes too), first axis = node; ``leaf_info`` the tree-wide ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armrl.errors import ArtifactError, InputDataError, ParameterError
from armrl.trees.leaves import LEAVES
from armrl.trees.route import MAX_EINSUM_INPUTS, einsum_order_holds, predict_split, walk, walk_split

LEAF = -1
"""Child index of a leaf."""
UNDEFINED = -2
"""Feature index of a leaf."""
ROLES = ("state", "action")

_NODE_ARRAYS = (
    "children_lt",
    "children_eq",
    "children_gt",
    "feature",
    "threshold",
    "n_node_samples",
    "node_depth",
)
FORMAT_VERSION = 1


@dataclass(eq=False)
class Tree:
    """A fitted regression or classification tree (see module docstring for the arrays)."""

    children_lt: np.ndarray
    children_eq: np.ndarray
    children_gt: np.ndarray
    feature: np.ndarray
    threshold: np.ndarray
    n_node_samples: np.ndarray
    node_depth: np.ndarray
    node_values: dict
    leaf_info: dict
    leaf_kind: str
    criterion: str
    feature_roles: tuple
    feature_names: tuple
    n_outputs: int
    output_1d: bool
    params: dict = field(default_factory=dict)

    @property
    def n_features(self) -> int:
        return len(self.feature_roles)

    @property
    def node_count(self) -> int:
        return len(self.feature)

    @property
    def is_leaf(self) -> np.ndarray:
        return self.feature < 0

    @property
    def n_leaves(self) -> int:
        return int(self.is_leaf.sum())

    @property
    def max_depth(self) -> int:
        return int(self.node_depth.max())

    @property
    def action_features(self) -> np.ndarray:
        return np.flatnonzero(np.asarray(self.feature_roles) == "action")

    @property
    def state_features(self) -> np.ndarray:
        return np.flatnonzero(np.asarray(self.feature_roles) == "state")

    def check_X(self, X: np.ndarray) -> np.ndarray:
        """``X`` as a finite float (n, d) array, or InputDataError."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise InputDataError(f"X must have shape (n, {self.n_features}), got {X.shape}")
        if not np.isfinite(X).all():
            raise InputDataError(
                f"row {int(np.flatnonzero(~np.isfinite(X).all(1))[0])}: non-finite"
            )
        return X

    def apply(self, X: np.ndarray) -> np.ndarray:
        """Index of the leaf reached by each row of ``X`` (n, d) -> (n,)."""
        return self.route(self.check_X(X))

    def route(self, X: np.ndarray, nodes: np.ndarray | None = None) -> np.ndarray:
        """Leaves reached from ``nodes`` (default: the root) by rows of a checked ``X``."""
        return walk(self.feature, self.threshold, self.children_lt, self.children_eq,
                    self.children_gt, X, nodes)

    def _output(self, values: np.ndarray) -> np.ndarray:
        return values[:, 0] if self.output_1d else values

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Predictions: (n,) for 1-D training labels, else (n, k); class labels for class leaves."""
        X = self.check_X(X)
        if X.flags.c_contiguous:  # einsum's order on other layouts is another's
            return self.predict_trusted(X)
        leaf = LEAVES[self.leaf_kind]
        return self._output(leaf.predict(self.node_values, self.leaf_info, self.route(X), X))

    def predict_trusted(self, S: np.ndarray, A: np.ndarray | None = None) -> np.ndarray | None:
        """:meth:`predict` at the rows of ``[S | A]`` (``A``: trailing columns, default
        none) for internal hot loops, or None if a row is not finite (the caller's public
        path then reports it): the same values, bit for bit, as :meth:`predict` of the
        joined rows, without its checks (as scikit-learn's ``check_input=False``).

        Trusted: C-contiguous float64 2-D arrays, as many rows, widths summing to
        :attr:`n_features` (the values are :meth:`predict`'s of the C-contiguous join: on
        other layouts einsum sums in another order).  A one-output linear leaf on at most
        ``MAX_EINSUM_INPUTS`` inputs is one compiled call (:func:`predict_split`)."""
        if A is None:
            A = S[:, :0]
        tables = self.linear_tables()
        if tables is not None:
            out = predict_split(*tables, S, A)
            if out is None or self.output_1d:
                return out
            return out[:, None]
        nodes = walk_split(self.feature, self.threshold, self.children_lt, self.children_eq,
                           self.children_gt, S, A)
        if nodes is None:
            return None
        X = S if A.shape[1] == 0 else np.ascontiguousarray(np.column_stack([S, A]))
        leaf = LEAVES[self.leaf_kind]
        return self._output(leaf.predict(self.node_values, self.leaf_info, nodes, X))

    def linear_tables(self) -> tuple[np.ndarray, ...] | None:
        """``(feature, threshold, children_lt, children_eq, children_gt, coef, intercept)``
        as :func:`predict_split` takes them, where it gives :meth:`predict`'s values (one
        output of linear leaves on at most ``MAX_EINSUM_INPUTS`` inputs, float64, in an
        einsum order that holds); None where it does not."""
        values = self.node_values
        if (self.leaf_kind in ("linear", "linear_gaussian") and self.n_outputs == 1
                and self.n_features <= MAX_EINSUM_INPUTS
                and values["coef"].dtype == values["intercept"].dtype == np.float64
                and einsum_order_holds(self.n_features)):
            return (self.feature, self.threshold, self.children_lt, self.children_eq,
                    self.children_gt, values["coef"], values["intercept"])
        return None

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Class probabilities (n, n_classes), columns in the order of ``leaf_info['classes']``."""
        self._require("class", "predict_proba")
        return LEAVES["class"].predict_proba(self.node_values, self.leaf_info, self.apply(X))

    def log_prob(self, X: np.ndarray, y: np.ndarray) -> np.ndarray:
        """log f_CDF of labels ``y`` given ``X`` (n,): sum over outputs (eq. 4.6, floored)."""
        X, Y = self._labelled(X, y, "log_prob")
        leaf = LEAVES["linear_gaussian"]
        return leaf.log_prob(self.node_values, self.leaf_info, self.route(X), X, Y)

    def log_density(self, X: np.ndarray, y: np.ndarray, sigma_min: np.ndarray) -> np.ndarray:
        """Gaussian log density of labels ``y`` given ``X`` (n,), summed over outputs, each
        leaf's standard deviation floored at ``sigma_min`` (one per output)."""
        X, Y = self._labelled(X, y, "log_density")
        leaf = LEAVES["linear_gaussian"]
        return leaf.log_density(self.node_values, self.leaf_info, self.route(X), X, Y,
                                np.asarray(sigma_min, dtype=float))

    def _labelled(self, X: np.ndarray, y: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
        """Checked inputs and labels (n, n_outputs) for a linear-Gaussian tree's densities."""
        self._require("linear_gaussian", what)
        X = self.check_X(X)
        Y = np.asarray(y, dtype=float).reshape(len(X), -1)
        if Y.shape[1] != self.n_outputs:
            raise InputDataError(f"y must have {self.n_outputs} output(s), got {Y.shape[1]}")
        return X, Y

    def _require(self, kind: str, what: str) -> None:
        if self.leaf_kind != kind:
            raise ParameterError(
                f"{what} needs {kind} leaves; this tree has {self.leaf_kind} leaves"
            )

    def describe(self, max_depth: int = 2) -> str:
        """Human-readable summary: size, depth, leaves and the splits of the top levels."""
        roles = self.feature_roles
        n_act = sum(r == "action" for r in roles)
        lines = [
            f"tree: criterion {self.criterion}, {self.leaf_kind} leaves, "
            f"{self.n_features} features ({self.n_features - n_act} state, {n_act} action), "
            f"{self.n_outputs} output(s)",
            f"depth {self.max_depth}, {self.n_leaves} leaves, {self.node_count} nodes, "
            f"{int(self.n_node_samples[0])} samples",
            f"top splits (depth <= {max_depth}):",
        ]
        lines += self._describe_node(0, "", max_depth)
        return "\n".join(lines)

    def _describe_node(self, node: int, indent: str, max_depth: int) -> list[str]:
        n = int(self.n_node_samples[node])
        if self.feature[node] < 0:
            return [f"{indent}  leaf (n={n})"]
        f = int(self.feature[node])
        name = self.feature_names[f] + (" [action]" if self.feature_roles[f] == "action" else "")
        t = f"{self.threshold[node]:.6g}"
        ternary = self.children_eq[node] != self.children_gt[node]
        tests = ("<", "==", ">") if ternary else ("<", ">=")
        kids = (
            (self.children_lt, self.children_eq, self.children_gt)
            if ternary
            else (self.children_lt, self.children_gt)
        )
        out = [f"{indent}  node {node} (n={n}): split on {name} at {t}"]
        if self.node_depth[node] >= max_depth:
            return out
        for test, kid in zip(tests, kids, strict=True):
            out.append(f"{indent}    {name} {test} {t}:")
            out += self._describe_node(int(kid[node]), indent + "    ", max_depth)
        return out

    def to_dict(self) -> dict:
        """Plain data (arrays, dicts, strings) for :func:`armrl.io.artifacts.save_artifact`."""
        out = {k: getattr(self, k) for k in _NODE_ARRAYS}
        out.update(
            format=FORMAT_VERSION,
            node_values=dict(self.node_values),
            leaf_info=dict(self.leaf_info),
            leaf_kind=self.leaf_kind,
            criterion=self.criterion,
            feature_roles=list(self.feature_roles),
            feature_names=list(self.feature_names),
            n_outputs=int(self.n_outputs),
            output_1d=bool(self.output_1d),
            params=dict(self.params),
        )
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Tree:
        """Inverse of :meth:`to_dict` (ArtifactError on a malformed payload)."""
        try:
            if data["format"] != FORMAT_VERSION or data["leaf_kind"] not in LEAVES:
                raise ArtifactError("unknown tree format or leaf kind")
            return cls(
                **{k: np.asarray(data[k]) for k in _NODE_ARRAYS},
                node_values=dict(data["node_values"]),
                leaf_info=dict(data["leaf_info"]),
                leaf_kind=data["leaf_kind"],
                criterion=data["criterion"],
                feature_roles=tuple(data["feature_roles"]),
                feature_names=tuple(data["feature_names"]),
                n_outputs=int(data["n_outputs"]),
                output_1d=bool(data["output_1d"]),
                params=dict(data["params"]),
            )
        except (KeyError, TypeError) as exc:
            raise ArtifactError(f"malformed tree payload ({exc})") from exc
