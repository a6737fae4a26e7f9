"""Deterministic policies as artifacts: what ``sample --policy``, ``evaluate`` and
``learn --bias`` accept.

A policy is anything with ``act(S) -> A`` (rows of states to rows of
actions, before the environment's clipping).  It is saved as a ``"policy"``
artifact whose data is ``{"type": <name in POLICY_TYPES>, ...}``, so that a
new policy kind is one class plus one registry line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from armrl.io.artifacts import load_typed, save_artifact
from armrl.rl.basis import (
    BASES,
    Basis,
    GroupTileBasis,
    TabularBasis,
    basis_from_data,
    cell_means,
    linear_values,
    ridge_fit,
)
from armrl.trees import Forest, Tree, argmax_action, reachable_leaves


class Policy(Protocol):
    """A deterministic policy over rows of states."""

    def act(self, s: np.ndarray) -> np.ndarray:
        """Actions ``(n, d_a)`` for states ``(n, d_s)``."""

    def to_data(self) -> dict:
        """Plain data (arrays, lists, numbers) for an artifact, with key ``"type"``."""


@dataclass(frozen=True)
class LinearPolicy:
    """mu(s) = theta^T phi(s) on a basis (docs/design.md §8, Alg. 6.5's pi_tabular).

    Saved as type ``"linear_<basis kind>"`` (``"linear_tabular"``, ``"linear_tiles"``).

    Parameters
    ----------
    basis : the state basis phi (:mod:`armrl.rl.basis`).
    theta : (n_features, d_a) weights.
    critic : optionally the learner's COPDAC-Q critic when the policy was kept,
        ``{"w": (n_features, d_a), "v": (n_features,)}`` (for ``learn --bias-critic``).
    """

    basis: Basis
    theta: np.ndarray
    critic: dict | None = None

    def act(self, s: np.ndarray) -> np.ndarray:
        """mu(s): the weighted sum of the active features' weight rows (on the tabular
        basis, the row of the state's cell)."""
        return linear_values(self.basis, np.asarray(self.theta), s)

    def to_data(self) -> dict:
        data = {"type": f"linear_{self.basis.kind}", "basis": self.basis.to_data(),
                "theta": np.asarray(self.theta, dtype=np.float64)}
        if self.critic is not None:
            data["critic"] = {k: np.asarray(v, dtype=np.float64) for k, v in self.critic.items()}
        return data

    @classmethod
    def from_data(cls, data: dict) -> LinearPolicy:
        return cls(basis_from_data(data["basis"]), np.asarray(data["theta"]),
                   data.get("critic"))


def linearize_policy(basis: Basis, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Alg. 6.5: theta = least squares from phi(states) to the actions, (n_features, d_a).

    On the tabular basis phi is one-hot, so each cell's weight is the mean action of its
    states; a cell without states gets 0 (the minimum-norm solution).  On any other basis:
    :func:`armrl.rl.basis.ridge_fit`, least squares with a small ridge penalty that picks
    the smallest weights where the states leave them free (a tile no state hits: 0); on
    the group tiles, each action on the tiles it reads (:meth:`GroupTileBasis.fit_actions`)."""
    if isinstance(basis, TabularBasis):
        return cell_means(basis.index(states), actions, basis.n_features)
    if isinstance(basis, GroupTileBasis):
        return basis.fit_actions(states, actions)
    return ridge_fit(basis, states, actions)


class TreePolicy:
    """pi_tree: the greedy action of a Q-tree (or forest) within the action bounds (§5.2.1).

    ``leaf_action`` (node_count, d_a), for a single tree and the ``"data"`` rule: the mean
    action of the training samples in each leaf (:func:`armrl.rl.fqi.leaf_actions`).
    """

    def __init__(self, model: Tree | Forest, bounds: np.ndarray, rule: str = "data",
                 seed: int = 0, leaf_action: np.ndarray | None = None) -> None:
        self.model, self.bounds, self.rule, self.seed = model, np.asarray(bounds), rule, seed
        self.leaf_action = None if leaf_action is None else np.asarray(leaf_action)
        self._rng = np.random.default_rng(seed)

    def act(self, s: np.ndarray) -> np.ndarray:
        return greedy_action(self.model, s, self.bounds, self.rule, self._rng, self.leaf_action)

    def to_data(self) -> dict:
        kind = "forest" if isinstance(self.model, Forest) else "tree"
        return {"type": "q_tree", "model_kind": kind, "model": self.model.to_dict(),
                "bounds": self.bounds, "rule": self.rule, "seed": self.seed,
                "leaf_action": self.leaf_action}

    @classmethod
    def from_data(cls, data: dict) -> TreePolicy:
        model_cls = Forest if data["model_kind"] == "forest" else Tree
        return cls(model_cls.from_dict(data["model"]), data["bounds"], data["rule"],
                   data["seed"], data.get("leaf_action"))


def greedy_action(model: Tree | Forest, S: np.ndarray, bounds: np.ndarray, rule: str,
                  rng: np.random.Generator, leaf_action: np.ndarray | None = None) -> np.ndarray:
    """pi_tree(S): an action in the best action box of each state (§5.2.1), (n, d_a).

    ``"midpoint"`` / ``"uniform"``: the thesis's choices in the box; ``"data"``: the mean
    action of the training samples in the best leaf (inside the box; the midpoint for a
    forest, whose best cell between merged breakpoints has no leaf of its own).
    """
    if rule != "data" or leaf_action is None or not isinstance(model, Tree):
        return argmax_action(model, S, bounds, rule="midpoint" if rule == "data" else rule,
                             rng=rng)
    pieces = reachable_leaves(model, S, bounds)
    value = model.node_values["value"][pieces.node, 0]
    order = np.lexsort((pieces.lo[:, 0], -value, pieces.row))  # ties: the smallest action
    best = order[np.r_[True, pieces.row[order][1:] != pieces.row[order][:-1]]]
    lo, hi, node = pieces.lo[best], pieces.hi[best], pieces.node[best]
    mid = lo / 2 + hi / 2
    a = leaf_action[node]
    return np.where(np.isfinite(a), np.clip(a, lo, hi), mid)


# every policy kind is registered here, so that load_policy reads any policy file
# whatever else the caller has imported
POLICY_TYPES: dict[str, type] = {**{f"linear_{kind}": LinearPolicy for kind in BASES},
                                  "q_tree": TreePolicy}


def save_policy(path: str | os.PathLike, policy: Policy, params: dict | None = None,
                provenance: dict | None = None) -> str:
    """Save ``policy`` as a ``"policy"`` artifact, with the ``provenance`` of the domain
    it acts on (:mod:`armrl.io.provenance`); returns its sha256."""
    return save_artifact(path, policy.to_data(), kind="policy", params=params,
                         provenance=provenance)


def load_policy(path: str | os.PathLike, domain: dict | None = None) -> Policy:
    """Load a ``"policy"`` artifact (hash-checked) into its policy class; given the
    provenance of the ``domain`` it will act on, refuse one of another domain."""
    return load_typed(path, "policy", POLICY_TYPES, domain)
