"""What armrl knows about some Gymnasium ids beyond their spaces: the true reward and
termination from (s, a, s'), how to set the wrapped environment's state, wide sampling
starts and whether the task has a success (docs/datasets.md, "gym:<id> tasks").

A wrapped id without an entry here still runs (its own rewards, its own starts), but
its true reward cannot be recomputed, it cannot start from a given state, and it
declares no success unless the ``success`` parameter names one.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Outcome = Callable[[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]],
                   tuple[np.ndarray, np.ndarray]]
Convert = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class GymTask:
    """One Gymnasium id as armrl knows it.

    Attributes
    ----------
    outcome : ``outcome(s, a, s2, kwargs)``: reward ``(n,)`` and termination ``(n,)`` of
        observed transitions (rows of observations and clipped actions), as the wrapped
        step computes them; ``kwargs`` are the ``gymnasium.make`` keyword arguments.
    state_low, state_high : the sampling starts' box, in the wrapped environment's own
        state coordinates (``unwrapped.state``).
    eval_low, eval_high : a box of observations holding every start of the wrapped
        environment's own reset (the ``"eval"`` starts).
    to_obs, from_obs : state rows to observation rows and back.
    state_dtype : dtype of ``unwrapped.state``.
    success : ``"terminated"``, or None: the task declares no success.
    """

    outcome: Outcome
    state_low: tuple[float, ...]
    state_high: tuple[float, ...]
    eval_low: tuple[float, ...]
    eval_high: tuple[float, ...]
    to_obs: Convert
    from_obs: Convert
    state_dtype: type
    success: str | None


@functools.cache
def _pendulum():
    """The built-in pendulum (imported on first use: listing the tasks needs no simulator)."""
    from armrl.envs.pendulum import PendulumEnv

    return PendulumEnv()


def _identity(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _pendulum_outcome(s: np.ndarray, a: np.ndarray, s2: np.ndarray, kwargs: dict[str, Any]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Pendulum-v1's reward, the built-in ``pendulum``'s (the same task on (theta,
    thetadot)); it never terminates."""
    return _pendulum().outcome(_pendulum_state(s), a, _pendulum_state(s2))


def _pendulum_obs(state: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(state[:, 0]), np.sin(state[:, 0]), state[:, 1]])


def _pendulum_state(obs: np.ndarray) -> np.ndarray:
    return np.column_stack([np.arctan2(obs[:, 1], obs[:, 0]), obs[:, 2]])


def _mountaincar_outcome(s: np.ndarray, a: np.ndarray, s2: np.ndarray, kwargs: dict[str, Any]
                         ) -> tuple[np.ndarray, np.ndarray]:
    """MountainCarContinuous-v0: terminated at position >= 0.45 with velocity >=
    ``goal_velocity`` (default 0); reward 100 then, minus 0.1 a^2 every step."""
    terminated = (s2[:, 0] >= 0.45) & (s2[:, 1] >= float(kwargs.get("goal_velocity", 0.0)))
    return 100.0 * terminated - 0.1 * a[:, 0] ** 2, terminated


GYM_TASKS: dict[str, GymTask] = {
    "Pendulum-v1": GymTask(
        _pendulum_outcome, state_low=(-np.pi, -8.0), state_high=(np.pi, 8.0),
        eval_low=(-1.0, -1.0, -1.0), eval_high=(1.0, 1.0, 1.0),
        to_obs=_pendulum_obs, from_obs=_pendulum_state, state_dtype=np.float64, success=None),
    "MountainCarContinuous-v0": GymTask(
        _mountaincar_outcome, state_low=(-1.2, -0.07), state_high=(0.6, 0.07),
        eval_low=(-0.6, 0.0), eval_high=(-0.4, 0.0),
        to_obs=_identity, from_obs=_identity, state_dtype=np.float32, success="terminated"),
}
"""The Gymnasium ids armrl knows (by id, without a ``module:`` part)."""
