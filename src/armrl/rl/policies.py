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
from armrl.rl.basis import TabularBasis


class Policy(Protocol):
    """A deterministic policy over rows of states."""

    def act(self, s: np.ndarray) -> np.ndarray:
        """Actions ``(n, d_a)`` for states ``(n, d_s)``."""

    def to_data(self) -> dict:
        """Plain data (arrays, lists, numbers) for an artifact, with key ``"type"``."""


@dataclass(frozen=True)
class LinearPolicy:
    """mu(s) = theta^T phi(s) on a tabular basis (SPEC 4.7, Alg. 6.5's pi_tabular).

    Parameters
    ----------
    basis : the state basis phi.
    theta : (n_features, d_a) weights.
    critic : optionally the learner's COPDAC-Q critic when the policy was kept,
        ``{"w": (n_features, d_a), "v": (n_features,)}`` (for ``learn --bias-critic``).
    """

    basis: TabularBasis
    theta: np.ndarray
    critic: dict | None = None

    def act(self, s: np.ndarray) -> np.ndarray:
        """mu(s): the weight row of each state's cell (phi is one-hot)."""
        return self.theta[self.basis.index(s)]

    def to_data(self) -> dict:
        data = {"type": "linear_tabular", "basis": self.basis.to_data(),
                "theta": np.asarray(self.theta, dtype=np.float64)}
        if self.critic is not None:
            data["critic"] = {k: np.asarray(v, dtype=np.float64) for k, v in self.critic.items()}
        return data

    @classmethod
    def from_data(cls, data: dict) -> LinearPolicy:
        return cls(TabularBasis.from_data(data["basis"]), np.asarray(data["theta"]),
                   data.get("critic"))


def linearize_policy(basis: TabularBasis, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Alg. 6.5: theta = least squares from phi(states) to the actions, (n_features, d_a).

    phi is one-hot, so each cell's weight is the mean action of its states;
    a cell without states gets 0 (the minimum-norm solution)."""
    cells = basis.index(states)
    count = np.bincount(cells, minlength=basis.n_features)[:, None]
    total = np.stack([np.bincount(cells, weights=actions[:, j], minlength=basis.n_features)
                      for j in range(actions.shape[1])], axis=1)
    return np.divide(total, count, out=np.zeros_like(total), where=count > 0)


POLICY_TYPES: dict[str, type] = {"linear_tabular": LinearPolicy}


def save_policy(path: str | os.PathLike, policy: Policy, params: dict | None = None) -> str:
    """Save ``policy`` as a ``"policy"`` artifact; returns its sha256."""
    return save_artifact(path, policy.to_data(), kind="policy", params=params)


def load_policy(path: str | os.PathLike) -> Policy:
    """Load a ``"policy"`` artifact (hash-checked) into its policy class."""
    return load_typed(path, "policy", POLICY_TYPES)
