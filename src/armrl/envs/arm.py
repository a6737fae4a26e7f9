"""The arm simulator of the thesis (§3.3.5, eq. 3.1-3.4): a pen moved along one axis."""

from __future__ import annotations

import functools
from typing import Any

import numba
import numpy as np

from armrl.envs.core import STEP_SIGNATURE, ArmrlEnv, StepKernel, steps_to_goal, verified
from armrl.envs.spaces import Box


class ArmEnv(ArmrlEnv):
    """Move a pen from home to a goal against a velocity-proportional resistance.

    Description
        The Fitts' task of §3.3.3: a subject moves a pen (a point mass on a
        PHANToM haptic device) along the x axis from home (x = 0) to a goal
        region and stops there.  The device's motors resist with a force
        proportional to the velocity.

    Action Space
        ``Box(-1, 1, (1,))``: the force ``f`` (N) the subject applies.

    Observation Space
        ====  ==========  =====  ======  =====
        idx   name        unit   min     max
        ====  ==========  =====  ======  =====
        0     x           m      -0.02   0.15
        1     xdot        m/s    -0.5    0.5
        ====  ==========  =====  ======  =====

        Bounds are armrl's (the thesis gives none; docs/design.md).  The state
        is clipped to them, and the velocity is zeroed when the position hits
        a bound.

    Rewards
        -1 per step, 0 on the step that reaches the goal (the "true" sparse
        reward used for evaluation); a full failure scores -500.

    Starting State
        The task parameter ``start`` is the task's evaluation start
        distribution, i.e. the box a reset with the start ``"eval"`` (the
        default word of :data:`~armrl.envs.STARTS`) draws from:
        ``"random"``, uniform over the state bounds; ``"zero"``, (0, 0), the
        configuration the recordings were made in.  Whatever it is, the reset
        start ``"sampling"`` (random samples, thesis §5.3.2) draws uniformly
        over the state bounds and the reset start ``"zero"`` gives (0, 0).

    Episode End
        Termination: ``|x - goal| <= 0.0054`` and ``|xdot| <= 0.01``.
        Truncation: after 500 steps.

    Arguments
        ``resistance`` k (N s/m, thesis values 0.0, 0.5, 1.5, 2.5, 3.0),
        ``goal`` (m from home, thesis values 0.0528, 0.0726, 0.0792, 0.1017,
        0.1081), ``start`` ("random" or "zero": the evaluation starts, see
        Starting State; not a word of the reset vocabulary).

    Transition equations (eq. 3.1-3.4), with ``dt = 0.005`` s per step
    (200 Hz, the preprocess stage's default rate for the recordings)::

        f_r    = f - k * xdot
        xddot  = f_r / m
        xdot'  = xdot + xddot * dt
        x'     = xddot * dt**2 / 2 + xdot' * dt + x
    """

    name = "arm"
    state_names = ("x", "xdot")
    action_names = ("f",)

    mass = 0.0843  # kg, pen mass
    dt = 0.005  # s per step (200 Hz)
    goal_tolerance = 0.0054  # m, half-width of the goal region
    velocity_tolerance = 0.01  # m/s, |xdot| below this counts as stopped
    x_min, x_max = -0.02, 0.15  # m
    xdot_max = 0.5  # m/s
    force_max = 1.0  # N
    gamma = 0.99  # not given by the thesis: armrl's choice (docs/design.md)
    max_episode_steps = 500

    def __init__(self, resistance: float = 0.0, goal: float = 0.0792,
                 start: str = "random") -> None:
        super().__init__()
        self.resistance = float(resistance)  # N s/m
        self.goal = float(goal)  # m
        self.start = start
        self.observation_space = Box([self.x_min, -self.xdot_max], [self.x_max, self.xdot_max])
        self.action_space = Box([-self.force_max], [self.force_max])
        self.sampling_space = self.observation_space
        self.start_space = self.observation_space if start == "random" else Box([0, 0], [0, 0])

    @property
    def params(self) -> dict[str, Any]:
        return {"resistance": self.resistance, "goal": self.goal, "start": self.start}

    def dpg_defaults(self) -> dict[str, Any]:
        """Measured to learn (docs/design.md §8.3, docs/learner.md): the thesis's 0.001
        rates reach under 20% success; 8 tilings of 8 x 8 tiles reach -64 / 99% where
        the thesis's 12 x 12 one-hot grid (``basis: tabular``) reaches -214 / 66%, and the
        critic's traces (``trace_decay`` 0.7) learn the first 100 cycles 26% faster."""
        return {"alpha_theta": 0.003, "alpha_w": 0.1, "alpha_v": 0.5, "sigma": 1.0,
                "bins": (12, 12), "basis_low": (self.x_min, -self.xdot_max),
                "basis_high": (self.x_max, self.xdot_max),
                "basis": "tiles",
                "bases": {"tiles": {"bins": (8, 8), "tilings": 8, "trace_decay": 0.7}}}

    def potential(self, s: np.ndarray) -> np.ndarray:
        """Minus the steps to the goal at 0.1 m/s (:func:`steps_to_goal`); the arm learns
        without it by default (the thesis's reward), ``shaping: potential`` uses it."""
        return steps_to_goal(np.abs(np.asarray(s)[:, 0] - self.goal), self.dt)

    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Eq. 3.1-3.4, then the state bounds (compiled: this is the learners' hot loop)."""
        out = np.empty_like(s)
        _dynamics(s, a, self.resistance, self.mass, self.dt, self.dt * self.dt / 2,
                  self.x_min, self.x_max, self.xdot_max, out)
        return out

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Terminated in the goal region and stopped; reward -1 per step, 0 on reaching it."""
        reward, terminated = np.empty(len(s2)), np.empty(len(s2), dtype=bool)
        _outcome(s2, self.goal, self.goal_tolerance, self.velocity_tolerance, reward,
                 terminated)
        return reward, terminated

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """Success = the goal was reached."""
        return np.asarray(terminated, dtype=bool)

    def step_kernel(self) -> StepKernel | None:
        """The compiled one-row step (:func:`_step`) and its constants."""
        return verified(self, StepKernel(_compiled_step(), np.array([
            self.resistance, self.mass, self.dt, self.dt * self.dt / 2, self.x_min, self.x_max,
            self.xdot_max, self.goal, self.goal_tolerance, self.velocity_tolerance])))


# The arm's step, compiled: numpy paid its per-call overhead on every one of about 15
# operations on a batch of 20 to 200 rows.  The numpy arithmetic in its order, so the
# same bits (tests/rl/test_compiled.py compares them with the numpy versions).
# bench/learn.py, 20 / 200 rows: dynamics 9x / 10x faster (5.7 us against 52 on 20 rows),
# outcome 4x / 4x (5.0 us against 20.5).


@numba.njit(cache=True, nogil=True, inline="always")
def _dynamics_row(s, a, k, mass, dt, half_dt2, x_min, x_max, xdot_max, out
                  ):  # pragma: no cover - compiled
    """Eq. 3.1-3.4 on one row into ``out``, then the bounds (NaN stays NaN, as
    np.maximum / np.minimum keep it); the velocity is zeroed where x hits a bound."""
    xddot = (a[0] - k * s[1]) / mass
    xdot2 = s[1] + xddot * dt
    x2 = xddot * half_dt2 + xdot2 * dt + s[0]
    hit = x2 <= x_min or x2 >= x_max
    x2 = x_min if x2 < x_min else (x_max if x2 > x_max else x2)
    xdot2 = -xdot_max if xdot2 < -xdot_max else (xdot_max if xdot2 > xdot_max else xdot2)
    out[0] = x2
    out[1] = 0.0 if hit else xdot2


@numba.njit(cache=True, nogil=True, inline="always")
def _reached(s2, goal, goal_tolerance, velocity_tolerance):  # pragma: no cover - compiled
    """In the goal region and stopped: the episode's end."""
    return abs(s2[0] - goal) <= goal_tolerance and abs(s2[1]) <= velocity_tolerance


@numba.njit(cache=True, nogil=True)
def _dynamics(s, a, k, mass, dt, half_dt2, x_min, x_max, xdot_max, out):  # pragma: no cover
    """ArmEnv.dynamics into ``out``, row by row (:func:`_dynamics_row`)."""
    for i in range(s.shape[0]):
        _dynamics_row(s[i], a[i], k, mass, dt, half_dt2, x_min, x_max, xdot_max, out[i])


@numba.njit(cache=True, nogil=True)
def _outcome(s2, goal, goal_tolerance, velocity_tolerance, reward, terminated
             ):  # pragma: no cover
    """ArmEnv.outcome into ``reward``, ``terminated``."""
    for i in range(s2.shape[0]):
        terminated[i] = _reached(s2[i], goal, goal_tolerance, velocity_tolerance)
        reward[i] = terminated[i] - 1.0


def _step(s, a, c, s2, reward):  # pragma: no cover - compiled
    """One row of :meth:`ArmEnv.dynamics` and :meth:`ArmEnv.outcome` (the constants ``c``
    of :meth:`ArmEnv.step_kernel`, in :func:`_dynamics`'s then :func:`_outcome`'s order):
    the same bits, for the learners' compiled episodes (:mod:`armrl.rl.fused`)."""
    _dynamics_row(s, a, c[0], c[1], c[2], c[3], c[4], c[5], c[6], s2)
    terminated = _reached(s2, c[7], c[8], c[9])
    reward[0] = terminated - 1.0
    return terminated


@functools.cache
def _compiled_step():
    """:func:`_step` as a cfunc, made on first use (making one costs every command that
    imports the arm about 0.6 s, even from numba's cache)."""
    return numba.cfunc(STEP_SIGNATURE, cache=True)(_step)
