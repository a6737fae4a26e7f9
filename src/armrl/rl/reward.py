"""Reward functions as artifacts: what ``learn --reward`` and ``fqi --reward`` accept.

A reward is anything with ``reward(S, A) -> r`` (rows of states and actions to
rewards).  It is saved as a ``"reward"`` artifact whose data is
``{"type": <name in REWARD_TYPES>, ...}``; ``"true"`` on the command line
means the environment's own reward.
"""

from __future__ import annotations

import os
from typing import Protocol

import numpy as np

from armrl.errors import ArtifactError
from armrl.io.artifacts import load_artifact, save_artifact


class Reward(Protocol):
    """A learned reward over rows of (state, action)."""

    def reward(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Rewards ``(n,)`` for states ``(n, d_s)`` and actions ``(n, d_a)``."""

    def to_data(self) -> dict:
        """Plain data for an artifact, with key ``"type"``."""


REWARD_TYPES: dict[str, type] = {}


def save_reward(path: str | os.PathLike, reward: Reward, params: dict | None = None) -> str:
    """Save ``reward`` as a ``"reward"`` artifact; returns its sha256."""
    return save_artifact(path, reward.to_data(), kind="reward", params=params)


def load_reward(path: str | os.PathLike) -> Reward:
    """Load a ``"reward"`` artifact (hash-checked) into its reward class."""
    data = load_artifact(path, kind="reward").data
    kind = data.get("type") if isinstance(data, dict) else None
    if kind not in REWARD_TYPES:
        raise ArtifactError(f"{path}: unknown reward type {kind!r} "
                            f"(known: {', '.join(REWARD_TYPES) or 'none'})")
    try:
        return REWARD_TYPES[kind].from_data(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ArtifactError(f"{path}: malformed {kind} reward ({exc})") from exc
