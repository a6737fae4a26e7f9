"""Reaching in the plane or in space: the arm's pen (§3.3.5) on two or three axes."""

from __future__ import annotations

import functools
from typing import Any

import numba
import numpy as np

from armrl.envs.core import STEP_SIGNATURE, ArmrlEnv, StepKernel, steps_to_goal, verified
from armrl.envs.registry import REACH_WORKSPACE
from armrl.envs.spaces import Box

AXES = ("x", "y", "z")


class ReachEnv(ArmrlEnv):
    """Move a pen from home to a goal point against an isotropic resistance.

    Description
        The arm's task (:class:`~armrl.envs.arm.ArmEnv`) without its reduction to one
        axis: the pen, a point mass on the PHANToM, is moved by the applied force in the
        plane (x, y) or in space (x, y, z) against a resistance proportional to the
        velocity, each axis with the arm's dynamics, and must stop at the goal.

    Action Space
        ``Box(-1, 1, (d,))``: the forces ``(fx, fy[, fz])`` (N), ``d`` = 2 or 3.

    Observation Space
        ``(x, y[, z], xdot, ydot[, zdot])``: positions in m, x in [-0.02, 0.15], y and
        z in [-0.08, 0.08]; velocities in [-0.5, 0.5] m/s.  The state is clipped to the
        bounds, and an axis's velocity is zeroed when its position hits a bound.

    Rewards
        -1 per step, 0 on the step that reaches the goal (the arm's sparse reward); a
        full failure scores -500.

    Starting State
        ``start``: ``"random"``, uniform over the state bounds; ``"zero"``, home at
        rest.  The reset start ``"sampling"`` draws uniformly over the bounds, and
        ``"zero"`` gives home at rest, whatever ``start`` is.

    Episode End
        Termination: within 0.0054 m of the goal (Euclidean) with speed at most
        0.01 m/s.  Truncation: after 500 steps.

    Arguments
        ``resistance`` k (N s/m), ``goal`` (2 or 3 coordinates in m from home, x first:
        their number sets the dimension), ``start`` ("random" or "zero").

    Transition equations, per axis i, with ``dt = 0.005`` s (the arm's eq. 3.1-3.4)::

        q_i''  = (f_i - k * q_i') / m
        q_i'   = q_i' + q_i'' * dt
        q_i    = q_i'' * dt**2 / 2 + q_i' * dt + q_i
    """

    name = "reach"

    mass = 0.0843  # kg, the pen's (the arm's)
    dt = 0.005  # s per step (200 Hz)
    goal_tolerance = 0.0054  # m, radius of the goal region
    velocity_tolerance = 0.01  # m/s, a speed below this counts as stopped
    speed_max = 0.5  # m/s, per axis
    force_max = 1.0  # N, per axis
    gamma = 0.99
    max_episode_steps = 500

    def __init__(self, resistance: float = 0.0, goal: tuple[float, ...] = (0.06, 0.03),
                 start: str = "random") -> None:
        self.resistance = float(resistance)
        self.goal = tuple(float(g) for g in goal)
        self.start = start
        d = len(self.goal)
        self.state_names = AXES[:d] + tuple(f"{a}dot" for a in AXES[:d])
        self.action_names = tuple(f"f{a}" for a in AXES[:d])
        super().__init__()
        self._low, self._high = np.array(REACH_WORKSPACE[:d]).T
        self.observation_space = Box(np.r_[self._low, [-self.speed_max] * d],
                                     np.r_[self._high, [self.speed_max] * d])
        self.action_space = Box([-self.force_max] * d, [self.force_max] * d)
        self.sampling_space = self.observation_space
        self.start_space = self.observation_space if start == "random" else Box(
            np.zeros(2 * d), np.zeros(2 * d))

    @property
    def params(self) -> dict[str, Any]:
        return {"resistance": self.resistance, "goal": self.goal, "start": self.start}

    @property
    def state_groups(self) -> tuple[tuple[int, ...], ...]:
        """Each axis's position and velocity: ``(x, xdot), (y, ydot)[, (z, zdot)]``."""
        d = len(self.goal)
        return tuple((i, i + d) for i in range(d))

    @property
    def action_groups(self) -> tuple[int, ...]:
        """The force on an axis depends on that axis's position and velocity alone (the
        axes' dynamics are independent)."""
        return tuple(range(len(self.goal)))

    def potential(self, s: np.ndarray) -> np.ndarray:
        """Minus the steps to the goal at 0.1 m/s (:func:`steps_to_goal`), by the
        Euclidean distance of the pen to the goal point."""
        d = len(self.goal)
        offset = np.asarray(s)[:, :d] - self.goal
        return steps_to_goal(np.sqrt(np.einsum("ij,ij->i", offset, offset)), self.dt)

    def irl_defaults(self) -> dict[str, Any]:
        """CT-CSIRL's reward read off its score tree (``reward_model: score``): the
        thesis's reward tree regressed on r_hat left the learners at 15.9% success in
        space and 87.7% in the plane, the score's own agreement 93.4% and 99.7%
        (docs/irl.md, "The reach task in the plane and in space")."""
        return {"reward_model": "score"}

    def dpg_defaults(self) -> dict[str, Any]:
        """Tile coding of each axis's (position, velocity) on its own (8 x 8 tiles, 8
        tilings: ``group_tiles``) with the potential-based shaping of the distance to the
        goal, measured to learn where the linear basis and the one-hot grid never
        reached the goal (docs/learner.md); the one-hot grid of 12 bins per dimension
        (``basis: tabular``) as the generic choice."""
        from armrl.envs.gym_adapter import LINEAR_STEPS

        box, n = self.observation_space, len(self.state_names)
        return {"alpha_theta": 0.003, "alpha_w": 0.1, "alpha_v": 0.5, "sigma": 1.0,
                "bins": (12,) * n, "basis_low": tuple(map(float, box.low)),
                "basis_high": tuple(map(float, box.high)), "basis": "group_tiles",
                "shaping": "potential",
                "bases": {"linear": dict(LINEAR_STEPS),
                          "group_tiles": {"bins": (8,) * n, "tilings": 8}}}

    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The arm's equations on every axis, then the bounds (compiled)."""
        out = np.empty_like(s)
        _dynamics(s, a, self._constants(), out)
        return out

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Terminated at the goal and stopped; reward -1 per step, 0 on reaching it."""
        reward, terminated = np.empty(len(s2)), np.empty(len(s2), dtype=bool)
        _outcome(s2, self._constants(), reward, terminated)
        return reward, terminated

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """Success = the goal was reached."""
        return np.asarray(terminated, dtype=bool)

    def step_kernel(self) -> StepKernel | None:
        """The compiled one-row step (:func:`_step`) and its constants."""
        return verified(self, StepKernel(_compiled_step(), self._constants()))

    def _constants(self) -> np.ndarray:
        """What the compiled rows read: d, k, m, dt, dt^2 / 2, the speed bound, the
        tolerances, then the d lower and d upper position bounds and the goal (built once
        per task and parameters: every step reads them)."""
        key = (self.resistance, self.goal)
        if getattr(self, "_constants_of", (None,))[0] != key:
            self._constants_of = key, np.array(
                [len(self.goal), self.resistance, self.mass, self.dt, self.dt * self.dt / 2,
                 self.speed_max, self.goal_tolerance, self.velocity_tolerance, *self._low,
                 *self._high, *self.goal])
        return self._constants_of[1]


@numba.njit(cache=True, nogil=True, inline="always")
def _dynamics_row(s, a, c, out):  # pragma: no cover - compiled
    """Each axis as the arm's ``_dynamics_row`` (same operations, same order; NaN stays
    NaN), constants ``c`` of :meth:`ReachEnv._constants`."""
    d = int(c[0])
    k, mass, dt, half_dt2, v_max = c[1], c[2], c[3], c[4], c[5]
    for i in range(d):
        lo, hi = c[8 + i], c[8 + d + i]
        acc = (a[i] - k * s[d + i]) / mass
        v = s[d + i] + acc * dt
        q = acc * half_dt2 + v * dt + s[i]
        hit = q <= lo or q >= hi
        q = lo if q < lo else (hi if q > hi else q)
        v = -v_max if v < -v_max else (v_max if v > v_max else v)
        out[i] = q
        out[d + i] = 0.0 if hit else v


@numba.njit(cache=True, nogil=True, inline="always")
def _reached(s2, c):  # pragma: no cover - compiled
    """Within the goal's radius and stopped: the episode's end."""
    d = int(c[0])
    dist2, speed2 = 0.0, 0.0
    for i in range(d):
        dist2 += (s2[i] - c[8 + 2 * d + i]) ** 2
        speed2 += s2[d + i] ** 2
    return np.sqrt(dist2) <= c[6] and np.sqrt(speed2) <= c[7]


@numba.njit(cache=True, nogil=True)
def _dynamics(s, a, c, out):  # pragma: no cover - compiled
    for i in range(s.shape[0]):
        _dynamics_row(s[i], a[i], c, out[i])


@numba.njit(cache=True, nogil=True)
def _outcome(s2, c, reward, terminated):  # pragma: no cover - compiled
    for i in range(s2.shape[0]):
        terminated[i] = _reached(s2[i], c)
        reward[i] = terminated[i] - 1.0


def _step(s, a, c, s2, reward):  # pragma: no cover - compiled
    """One row of :meth:`ReachEnv.dynamics` and :meth:`ReachEnv.outcome`: the same
    bits, for the learners' compiled episodes (:mod:`armrl.rl.fused`)."""
    _dynamics_row(s, a, c, s2)
    terminated = _reached(s2, c)
    reward[0] = terminated - 1.0
    return terminated


@functools.cache
def _compiled_step():
    """:func:`_step` as a cfunc, made on first use (as the arm's)."""
    return numba.cfunc(STEP_SIGNATURE, cache=True)(_step)
