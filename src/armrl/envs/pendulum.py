"""Inverted pendulum swing-up: Gymnasium's Pendulum-v1 on the state (theta, thetadot)."""

from __future__ import annotations

from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.envs.spaces import Box


class PendulumEnv(ArmrlEnv):
    """Swing a pendulum up from any angle and hold it upright with a weak torque.

    Description
        Gymnasium's ``Pendulum-v1`` dynamics and reward (a test pins them step
        by step against it), observed as (theta, thetadot) rather than
        Gymnasium's (cos theta, sin theta, thetadot): a grid or tiles over the
        angle use every cell (docs/datasets.md).  The torque limit (2 N m) is
        less than gravity's largest torque (m g l / 2 = 5 N m at g = 10): the
        pendulum must swing to rise.

    Action Space
        ``Box(-2, 2, (1,))``: the torque ``u`` (N m) at the pivot.

    Observation Space
        ====  ========  =====  =====  =====
        idx   name      unit   min    max
        ====  ========  =====  =====  =====
        0     theta     rad    -pi    pi
        1     thetadot  rad/s  -8     8
        ====  ========  =====  =====  =====

        theta = 0 is upright; it is wrapped into [-pi, pi) after each step
        (Gymnasium keeps it unwrapped: the same cos and sin).  thetadot is
        clipped to [-8, 8], as in Gymnasium.

    Rewards
        ``-(theta^2 + 0.1 thetadot^2 + 0.001 u^2)`` on the state before the
        step (Gymnasium's): between about -16.3 and 0.  Good policies return
        about -150 to -200 over an episode.

    Starting State
        Reset start ``"eval"``: theta uniform in [-pi, pi], thetadot in
        [-1, 1] (Gymnasium's).  ``"sampling"`` (random samples): uniform over
        the state bounds.  ``"zero"``: (0, 0), upright at rest.

    Episode End
        No termination.  Truncation: after 200 steps (Gymnasium's).  The task
        declares no success (``has_success`` is False): evaluations report none.

    Arguments
        ``g``, the gravitational acceleration (m/s^2, default 10, Gymnasium's).

    Transition equations, one semi-implicit Euler step of ``dt = 0.05`` s::

        u         = clip(u, -2, 2)
        thetadot' = clip(thetadot + (3 g / (2 l) sin(theta) + 3 / (m l^2) u) dt, -8, 8)
        theta'    = wrap(theta + thetadot' dt)
    """

    name = "pendulum"
    state_names = ("theta", "thetadot")
    action_names = ("u",)

    mass = 1.0  # kg
    length = 1.0  # m
    max_torque = 2.0  # N m
    max_speed = 8.0  # rad/s
    dt = 0.05  # s per step
    gamma = 0.99  # not given by Gymnasium: armrl's choice, as for mountaincar
    max_episode_steps = 200
    has_success = False  # it never terminates: no success is declared

    def __init__(self, g: float = 10.0) -> None:
        super().__init__()
        self.g = float(g)  # m/s^2
        self.observation_space = Box([-np.pi, -self.max_speed], [np.pi, self.max_speed])
        self.action_space = Box([-self.max_torque], [self.max_torque])
        self.start_space = Box([-np.pi, -1.0], [np.pi, 1.0])
        self.sampling_space = self.observation_space

    def dpg_defaults(self) -> dict[str, Any]:
        """Measured (bench/bases.py, 20 learners x 100 cycles, mean of the last 20 cycles
        over seeds 0-2): 8 tilings of 8 x 8 tiles, alpha_theta 0.03 and the learner's
        discount 0.95 reach -442 +- 3, where the generic 12 x 12 one-hot grid at 0.003
        reaches -998 +- 10, the grid at 0.03 -986 +- 18, the tiles at gamma 0.99 -645 +- 28
        (a random policy: about -1200).  The task's own gamma (FQI's) stays 0.99."""
        return {**super().dpg_defaults(), "alpha_theta": 0.03, "gamma": 0.95,
                "basis": "tiles", "bases": {"tiles": {"bins": (8, 8), "tilings": 8}}}

    @property
    def params(self) -> dict[str, Any]:
        return {"g": self.g}

    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Gymnasium's Pendulum-v1 step, the angle wrapped into [-pi, pi)."""
        theta, thetadot = s[:, 0], s[:, 1]
        u = np.clip(a[:, 0], -self.max_torque, self.max_torque)
        accel = 3 * self.g / (2 * self.length) * np.sin(theta) \
            + 3.0 / (self.mass * self.length ** 2) * u
        thetadot2 = np.clip(thetadot + accel * self.dt, -self.max_speed, self.max_speed)
        return np.column_stack([wrap_angle(theta + thetadot2 * self.dt), thetadot2])

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gymnasium's cost on the state before the step, negated; never terminated."""
        u = np.clip(a[:, 0], -self.max_torque, self.max_torque)
        cost = wrap_angle(s[:, 0]) ** 2 + 0.1 * s[:, 1] ** 2 + 0.001 * u ** 2
        return -cost, np.zeros(len(s), dtype=bool)

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """None declared: all False."""
        return np.zeros(np.shape(terminated), dtype=bool)


def wrap_angle(theta: np.ndarray) -> np.ndarray:
    """Angles in [-pi, pi) (Gymnasium's ``angle_normalize``)."""
    return (theta + np.pi) % (2 * np.pi) - np.pi
