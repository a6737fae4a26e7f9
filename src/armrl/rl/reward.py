"""Reward functions as artifacts: what ``learn --reward`` and ``fqi --reward`` accept.

A reward is anything with ``reward(S, A) -> r`` (rows of states and actions to
rewards); calling a reward model is the same (``model(S, A)``: what
:func:`armrl.rl.learn.learn` takes, and a tree reward's learners then run compiled,
:mod:`armrl.rl.fused`).  It is saved as a ``"reward"`` artifact whose data is
``{"type": <name in REWARD_TYPES>, ...}``; ``"true"`` on the command line
means the environment's own reward.
"""

from __future__ import annotations

import os
from typing import Protocol

import numpy as np

from armrl.errors import ArtifactError
from armrl.io.artifacts import load_typed, save_artifact
from armrl.rl.basis import TabularBasis, cell_means
from armrl.trees import Tree
from armrl.trees.leaves import LinearLeaf, gaussian_log_pdf, log_f_cdf


class Reward(Protocol):
    """A learned reward over rows of (state, action)."""

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Rewards ``(n,)`` for states ``(n, d_s)`` and actions ``(n, d_a)``."""

    def __call__(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The same as :meth:`reward`."""

    def to_data(self) -> dict:
        """Plain data for an artifact, with key ``"type"``."""


REWARD_TYPES: dict[str, type] = {}


def save_reward(path: str | os.PathLike, reward: Reward, params: dict | None = None,
                provenance: dict | None = None) -> str:
    """Save ``reward`` as a ``"reward"`` artifact, with the ``provenance`` of the domain
    it was learned on (:mod:`armrl.io.provenance`); returns its sha256."""
    return save_artifact(path, reward.to_data(), kind="reward", params=params,
                         provenance=provenance)


def load_reward(path: str | os.PathLike, domain: dict | None = None) -> Reward:
    """Load a ``"reward"`` artifact (hash-checked) into its reward class; given the
    provenance of the ``domain`` it will label, refuse one of another domain."""
    return load_typed(path, "reward", REWARD_TYPES, domain)


class LinearReward:
    """D-CSIRL's least-squares reward (docs/design.md §7), on raw or tabular features.

    ``features="raw"``: r = w . [s, a, 1].  ``features="tabular"``: one value
    per (basis cell of s, discrete action), the least-squares fit on the
    one-hot features (the mean label per cell and action; 0 where no sample).
    """

    def __init__(self, features: str, weights: np.ndarray, basis: TabularBasis | None = None,
                 actions: np.ndarray | None = None) -> None:
        self.features, self.weights = features, np.asarray(weights, dtype=float)
        self.basis, self.actions = basis, None if actions is None else np.asarray(actions)

    def design(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The feature rows the weights multiply."""
        if self.features == "raw":
            return np.column_stack([s, a, np.ones(len(s))])
        phi = np.zeros((len(s), self.basis.n_features * len(self.actions)))
        phi[np.arange(len(s)), self.cell_action(s, a)] = 1.0
        return phi

    def cell_action(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Index of (cell of s, nearest discrete action to a) in the tabular layout."""
        k = np.abs(np.asarray(a)[:, :1] - self.actions[None, :]).argmin(axis=1)
        return self.basis.index(s) * len(self.actions) + k

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        if self.features == "raw":
            return self.design(s, a) @ self.weights
        return self.weights[self.cell_action(s, a)]

    @classmethod
    def fit(cls, s: np.ndarray, a: np.ndarray, r: np.ndarray, features: str,
            basis: TabularBasis | None = None, actions: np.ndarray | None = None
            ) -> LinearReward:
        """Least squares of ``r`` on the features (minimum norm where underdetermined)."""
        model = cls(features, np.zeros(0), basis, actions)
        if features == "tabular":
            model.weights = cell_means(model.cell_action(s, a), r,
                                       basis.n_features * len(actions))
        else:
            model.weights = np.linalg.lstsq(model.design(s, a), r, rcond=None)[0]
        return model

    __call__ = reward

    def to_data(self) -> dict:
        data = {"type": "linear", "features": self.features, "weights": self.weights}
        if self.features == "tabular":
            data.update(basis=self.basis.to_data(), actions=self.actions)
        return data

    @classmethod
    def from_data(cls, data: dict) -> LinearReward:
        basis = TabularBasis.from_data(data["basis"]) if data["features"] == "tabular" else None
        return cls(data["features"], data["weights"], basis, data.get("actions"))


class TreeReward:
    """A reward model tree over ``[s, a]`` (T- and CT-CSIRL: linear leaves, eq. 4.4)."""

    def __init__(self, tree: Tree) -> None:
        self.tree = tree

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        tree = self.tree
        # the learners' hot loop (one query per environment step) gives C-contiguous float64
        # (n, d_s) and (n, d_a) arrays: predicted without joining or checking them, bit for
        # bit (their join is C-contiguous too: einsum's order depends on the layout);
        # anything else, or a row that is not finite, takes the checked path and its errors
        if (type(s) is np.ndarray and type(a) is np.ndarray and s.dtype == a.dtype == np.float64
                and s.ndim == a.ndim == 2 and len(s) == len(a)
                and s.shape[1] + a.shape[1] == tree.n_features
                and s.flags.c_contiguous and a.flags.c_contiguous):
            out = tree.predict_trusted(s, a)
            if out is not None:
                return out
        return tree.predict(np.column_stack([s, a]))

    __call__ = reward

    def kernel(self) -> tuple[np.ndarray, ...] | None:
        """The tree's tables as the learners' compiled episodes query it
        (:meth:`armrl.trees.Tree.linear_tables`), or None: queried in numpy."""
        return self.tree.linear_tables() if self.tree.output_1d else None

    def to_data(self) -> dict:
        return {"type": "tree", "tree": self.tree.to_dict()}

    @classmethod
    def from_data(cls, data: dict) -> TreeReward:
        return cls(Tree.from_dict(data["tree"]))


class GaussianLeaves:
    """The leaf Gaussians of a linear-Gaussian tree (CT-CSIRL's score, §4.4.1) at rows of
    states, from one walk: ``mean`` mu(s) and ``sigma`` (n, n_action), and its Q and
    pi_C; ``bounds`` (n_action, 2): the density form (``IRLParams.score_q="density"``,
    docs/irl.md)."""

    def __init__(self, tree: Tree, s: np.ndarray, bounds: np.ndarray | None = None) -> None:
        X = tree.check_X(s)
        nodes = tree.route(X)
        self.mean = LinearLeaf.predict(tree.node_values, tree.leaf_info, nodes, X)
        self.sigma = tree.node_values["sigma"][nodes]
        self.delta, self.bounds = tree.leaf_info["delta"], bounds

    @property
    def action(self) -> np.ndarray:
        """pi_C(s): the leaf mean, clipped to ``bounds`` when given."""
        if self.bounds is None:
            return self.mean
        return np.clip(self.mean, self.bounds[:, 0], self.bounds[:, 1])

    def q(self, a: np.ndarray) -> np.ndarray:
        """Q(s, a), (n,): f_CDF(a; mu(s), sigma) (eq. 4.6, the thesis's); with ``bounds``,
        log N(a; pi_C(s), max(sigma(s), delta)^2) summed over actions."""
        a = np.asarray(a, dtype=float).reshape(self.mean.shape)
        if self.bounds is None:
            return np.exp(log_f_cdf(a - self.mean, self.sigma, self.delta).sum(axis=1))
        return gaussian_log_pdf(a - self.action, np.maximum(self.sigma, self.delta)).sum(axis=1)


class AgreementReward:
    """r(s, a) = Q(s, a) - Q(s, pi_C(s)) of CT-CSIRL's score tree itself
    (``IRLParams.reward_model="score"``, docs/irl.md): at most 0, 0 at the expert's
    action; no reward tree regressed on it."""

    def __init__(self, tree: Tree, bounds: np.ndarray | None = None) -> None:
        self.tree = tree
        self.bounds = None if bounds is None else np.asarray(bounds, dtype=float)

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        leaves = GaussianLeaves(self.tree, s, self.bounds)
        return leaves.q(a) - leaves.q(leaves.action)

    __call__ = reward

    def to_data(self) -> dict:
        return {"type": "agreement", "tree": self.tree.to_dict(),
                "bounds": None if self.bounds is None else self.bounds.tolist()}

    @classmethod
    def from_data(cls, data: dict) -> AgreementReward:
        tree = Tree.from_dict(data["tree"])
        if tree.leaf_kind != "linear_gaussian":
            raise ArtifactError(f"agreement reward: a {tree.leaf_kind!r} tree, not a "
                                "linear-Gaussian score tree")
        bounds = data.get("bounds")
        if bounds is None:
            return cls(tree)
        try:
            bounds = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ArtifactError(f"agreement reward: bounds are not numbers ({exc})") from exc
        if bounds.shape != (tree.n_outputs, 2) or not np.isfinite(bounds).all() or \
                np.any(bounds[:, 0] > bounds[:, 1]):
            raise ArtifactError(f"agreement reward: bounds must be {tree.n_outputs} finite "
                                f"(low, high) pairs with low <= high, got shape {bounds.shape}")
        return cls(tree, bounds)


ABSORBING = ("zero", "worst", "best")
"""What the state after a termination is worth to a learner of a learned reward
(:class:`AbsorbingReward`; ``IRLParams.absorbing``)."""


class AbsorbingReward:
    """A learned reward mapped onto [0, 1] (``"worst"``) or [-1, 0] (``"best"``) by its
    range over the transitions it was fitted to, so that the state after a termination,
    where a learner bootstraps 0, is worth the least (or the most) a step can give.

    A reward learned from demonstrations says which actions the expert takes, not what an
    episode's end is worth; with the learners' value 0 after a termination, a reward that
    is at most 0 (the agreement, eq. 4.6's) pays a learner to end the episode, one at
    least 0 pays it to go on (Kostrikov et al. 2019, "Discriminator-Actor-Critic", §4.1).
    The map is a positive affine one, which keeps the optimal policies of a task without
    ends, and clipped, so that a query outside the fitted range keeps the end the extreme
    (docs/irl.md, "The episode's end")."""

    def __init__(self, inner: Reward, absorbing: str, low: float, high: float) -> None:
        if absorbing not in ("worst", "best"):
            raise ValueError(f"absorbing must be 'worst' or 'best', got {absorbing!r}")
        with np.errstate(over="ignore"):
            span = np.float64(high) - np.float64(low)
        if not (np.isfinite(low) and np.isfinite(high) and low <= high and np.isfinite(span)):
            raise ValueError(f"the reward's range must be finite with low <= high, got "
                             f"[{low}, {high}]")
        self.inner, self.absorbing = inner, absorbing
        self.low, self.high = float(low), float(high)

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        shift, span, low, high = self.affine()
        x = (self.inner.reward(s, a) - shift) / span
        # a clip by comparisons (NaN stays NaN, -0.0 its sign), as the compiled
        # learners' map (armrl.rl.fused._map_rewards): np.clip's signed zeros vary by version
        return np.where(x < low, low, np.where(x > high, high, x))

    def affine(self) -> tuple[float, float, float, float]:
        """``(shift, span, low, high)``: the reward is clip((r - shift) / span, low, high).
        A constant fitted reward (no range) maps to the far end: every step worth 1
        ("worst") or -1 ("best")."""
        worst = self.absorbing == "worst"
        if self.high == self.low:  # every step clipped to the far end
            return (self.low, 1.0, *((1.0, 1.0) if worst else (-1.0, -1.0)))
        bounds = (0.0, 1.0) if worst else (-1.0, 0.0)
        return (self.low if worst else self.high, self.high - self.low, *bounds)

    def kernel(self) -> tuple[np.ndarray, ...] | None:
        """The fitted reward's compiled tables (:meth:`affine` is applied after them, in
        the same operations as :meth:`reward`), or None."""
        inner = getattr(self.inner, "kernel", None)
        return inner() if inner else None

    __call__ = reward

    def to_data(self) -> dict:
        return {"type": "absorbing", "absorbing": self.absorbing, "low": self.low,
                "high": self.high, "reward": self.inner.to_data()}

    @classmethod
    def from_data(cls, data: dict) -> AbsorbingReward:
        inner = data["reward"]
        name = inner.get("type") if isinstance(inner, dict) else None
        if name not in INNER_TYPES:  # one level: an absorbing reward of a learned one
            raise ValueError(f"inner reward type {name!r} (known: {', '.join(INNER_TYPES)})")
        low, high = data["low"], data["high"]
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (low, high)):
            raise ValueError(f"the reward's range must be two numbers, got {low!r}, {high!r}")
        return cls(INNER_TYPES[name].from_data(inner), data["absorbing"], low, high)


INNER_TYPES: dict[str, type] = {"linear": LinearReward, "tree": TreeReward,
                                "agreement": AgreementReward}
"""The reward types an :class:`AbsorbingReward` maps."""
REWARD_TYPES.update({**INNER_TYPES, "absorbing": AbsorbingReward})
