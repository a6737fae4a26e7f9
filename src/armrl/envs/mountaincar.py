"""Continuous mountain car with the thesis's non-smooth reward (thesis §4.2.1)."""

from __future__ import annotations

import functools
from typing import Any

import numba
import numpy as np

from armrl.envs.core import STEP_SIGNATURE, ArmrlEnv, StepKernel, clamp, verified
from armrl.envs.spaces import Box


class MountainCarEnv(ArmrlEnv):
    """Drive an under-powered car up a hill; reward only on the hilltop plateau.

    Description
        Gymnasium's ``MountainCarContinuous`` dynamics (power 0.0015) with the
        reward of §4.2.1: no linear function of (p, v, acc) can express it,
        which is what T-CSIRL's tree reward is shown on.

    Action Space
        ``Box(-1, 1, (1,))``: the acceleration ``acc``.

    Observation Space
        ====  ====  ======  ======  =====
        idx   name  unit    min     max
        ====  ====  ======  ======  =====
        0     p     -       -1.2    0.6
        1     v     1/step  -0.07   0.07
        ====  ====  ======  ======  =====

        Position and velocity have no physical unit: v is the position change
        per step.  (The thesis's 0.7 for v is a typo.)  Velocity and position
        are clipped as in Gymnasium; at the left wall a leftward velocity is
        zeroed.

    Rewards
        0 if ``0.5 <= p <= 0.6``, else -1 (on the state reached).

    Starting State
        Reset start ``"eval"``: p uniform in [-0.6, -0.4], v = 0
        (Gymnasium's).  ``"sampling"`` (random samples): uniform over the
        state bounds.  ``"zero"``: (0, 0).

    Episode End
        Termination: ``p >= 0.5`` (the rewarded plateau; armrl's choice, the
        thesis does not say: docs/design.md).  Truncation: after 999 steps (Gymnasium's).

    Arguments
        None.

    Transition equations, one step each; there is no physical time step
    (``dt = None``: plots count steps)::

        v' = clip(v + acc*power - 0.0025*cos(3p), -0.07, 0.07)
        p' = clip(p + v', -1.2, 0.6);  v' = 0 if p' = -1.2 and v' < 0
    """

    name = "mountaincar"
    state_names = ("p", "v")
    action_names = ("acc",)

    power = 0.0015  # velocity change per unit action per step
    hill = 0.0025  # gravity term coefficient
    p_min, p_max = -1.2, 0.6
    v_max = 0.07
    goal_position = 0.5  # start of the rewarded plateau
    gamma = 0.99  # not given by the thesis: armrl's choice (docs/design.md)
    max_episode_steps = 999
    dt = None  # no physical time: the dynamics are defined per step

    def __init__(self) -> None:
        super().__init__()
        self.observation_space = Box([self.p_min, -self.v_max], [self.p_max, self.v_max])
        self.action_space = Box([-1.0], [1.0])
        self.start_space = Box([-0.6, 0.0], [-0.4, 0.0])
        self.sampling_space = self.observation_space

    def dpg_defaults(self) -> dict[str, Any]:
        """The generic step sizes on 8 tilings of 8 x 8 tiles (docs/learner.md: -91.5 over
        the last 20 of 100 cycles against -161.3 on a 12 x 12 one-hot grid)."""
        return {**super().dpg_defaults(), "basis": "tiles",
                "bases": {"tiles": {"bins": (8, 8), "tilings": 8}}}

    @property
    def params(self) -> dict[str, Any]:
        return {}

    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Gymnasium's Continuous_MountainCar step."""
        p, v = s[:, 0], s[:, 1]
        v2 = np.clip(v + a[:, 0] * self.power - self.hill * np.cos(3 * p), -self.v_max, self.v_max)
        p2 = np.clip(p + v2, self.p_min, self.p_max)
        v2 = np.where((p2 <= self.p_min) & (v2 < 0), 0.0, v2)
        return np.column_stack([p2, v2])

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Terminated on the plateau; reward 0 on the plateau [0.5, 0.6], else -1."""
        p = s2[:, 0]
        terminated = p >= self.goal_position
        return (terminated & (p <= self.p_max)) - 1.0, terminated

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """Success = the plateau was reached."""
        return np.asarray(terminated, dtype=bool)

    def step_kernel(self) -> StepKernel | None:
        """The compiled one-row step (:func:`_step`) and its constants."""
        return verified(self, StepKernel(_compiled_step(), np.array([
            self.power, self.hill, self.v_max, self.p_min, self.p_max, self.goal_position])))


def _step(s, a, c, s2, reward):  # pragma: no cover - compiled
    """One row of :meth:`MountainCarEnv.dynamics` and :meth:`MountainCarEnv.outcome`, in
    their order (the constants ``c`` of :meth:`MountainCarEnv.step_kernel`)."""
    p, v = s[0], s[1]
    v2 = clamp(v + a[0] * c[0] - c[1] * np.cos(3 * p), -c[2], c[2])
    p2 = clamp(p + v2, c[3], c[4])
    if p2 <= c[3] and v2 < 0:
        v2 = 0.0
    s2[0], s2[1] = p2, v2
    terminated = p2 >= c[5]
    reward[0] = (terminated and p2 <= c[4]) - 1.0
    return terminated


@functools.cache
def _compiled_step():
    """:func:`_step` as a cfunc, made on first use."""
    return numba.cfunc(STEP_SIGNATURE, cache=True)(_step)
