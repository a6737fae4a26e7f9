"""Cart-pole, angle part only (thesis §3.3.7), continuous or discrete force."""

from __future__ import annotations

import functools
from typing import Any

import numba
import numpy as np

from armrl.envs.core import STEP_SIGNATURE, ArmrlEnv, StepKernel, clamp, verified
from armrl.envs.spaces import Box


class CartPoleEnv(ArmrlEnv):
    """Keep a pole upright on a cart by pushing the cart.

    Description
        The classic Barto, Sutton & Anderson (1983) cart-pole, restricted to
        the pole's angle and angular velocity as in the thesis.  The thesis's
        eq. 3.5/3.6 are garbled; these are Gymnasium's CartPoleEnv dynamics
        (a test pins them against it; docs/design.md).

    Action Space
        ``Box(-1, 1, (1,))``; the force on the cart is ``10 * a`` N.  With
        ``discrete=True`` the action is mapped to the nearer of {-1, 1}
        (0 maps to 1, so that the cart is always pushed).

    Observation Space
        ====  ========  =====  =====  =====
        idx   name      unit   min    max
        ====  ========  =====  =====  =====
        0     theta     rad    -pi/2  pi/2
        1     thetadot  rad/s  -10    10
        ====  ========  =====  =====  =====

        Wide bounds that an episode cannot reach before it terminates; states
        are clipped to them.

    Rewards
        1 per step, 0 on the step where ``|theta| > pi/15``.  Maximum return
        200.  A non-finite state counts as fallen.

    Starting State
        Reset start ``"eval"``: uniform in [-0.05, 0.05] for both variables.
        ``"sampling"`` (random samples, thesis §5.3.2): theta in
        [-pi/15, pi/15], thetadot in [-2, 2].  ``"zero"``: (0, 0).

    Episode End
        Termination: ``|theta| > pi/15`` (or a non-finite state).
        Truncation: after 200 steps.

    Arguments
        ``pole_mass`` m_p (kg, thesis range 0.1-2.0), ``discrete`` (bool).

    Transition equations (one Euler step of ``dt = 0.02`` s, Gymnasium's ``tau``)::

        F        = 10 * a
        temp     = (F + m_p*l*thetadot**2*sin(theta)) / (m_c + m_p)
        thetaacc = (g*sin(theta) - cos(theta)*temp)
                   / (l*(4/3 - m_p*cos(theta)**2/(m_c + m_p)))
        theta'    = theta + dt*thetadot
        thetadot' = thetadot + dt*thetaacc
    """

    name = "cartpole"
    state_names = ("theta", "thetadot")
    action_names = ("a",)

    gravity = 9.8  # m/s^2
    cart_mass = 1.0  # kg
    half_length = 0.5  # m, half the pole's length
    force_scale = 10.0  # N per unit action
    dt = 0.02  # s per step (Gymnasium calls it tau)
    theta_limit = np.pi / 15  # rad, the pole has fallen beyond this
    gamma = 0.9
    max_episode_steps = 200

    def __init__(self, pole_mass: float = 1.0, discrete: bool = False) -> None:
        super().__init__()
        self.pole_mass = float(pole_mass)  # kg
        self.discrete = bool(discrete)
        self.discrete_actions = (-1.0, 1.0) if self.discrete else None
        self.observation_space = Box([-np.pi / 2, -10.0], [np.pi / 2, 10.0])
        self.action_space = Box([-1.0], [1.0])
        self.start_space = Box([-0.05, -0.05], [0.05, 0.05])
        self.sampling_space = Box([-self.theta_limit, -2.0], [self.theta_limit, 2.0])

    @property
    def params(self) -> dict[str, Any]:
        return {"pole_mass": self.pole_mass, "discrete": self.discrete}

    def dpg_defaults(self) -> dict[str, Any]:
        """4 x 20 bins (docs/design.md); the thesis's 0.001 rates learn nothing in 20
        cycles."""
        if self.discrete:  # one-hot: tiles fail on IRL rewards (Fig. 4.1, docs/learner.md)
            return {"alpha_theta": 0.03, "alpha_w": 0.03, "alpha_v": 1.0, "sigma": 1.0,
                    "bins": (4, 20), "basis_low": (-self.theta_limit, -6.0),
                    "basis_high": (self.theta_limit, 6.0)}
        return {"alpha_theta": 0.03, "alpha_w": 0.01, "alpha_v": 1.0, "sigma": 0.3,
                "bins": (4, 20), "basis_low": (-self.theta_limit, -4.0),
                "basis_high": (self.theta_limit, 4.0)}

    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Barto's angular dynamics, one Euler step."""
        theta, thetadot = s[:, 0], s[:, 1]
        force = self.force_scale * a[:, 0]
        total_mass = self.cart_mass + self.pole_mass
        sin, cos = np.sin(theta), np.cos(theta)
        temp = (force + self.pole_mass * self.half_length * thetadot**2 * sin) / total_mass
        thetaacc = (self.gravity * sin - cos * temp) / (
            self.half_length * (4.0 / 3.0 - self.pole_mass * cos**2 / total_mass))
        out = np.empty_like(s)
        out[:, 0] = theta + self.dt * thetadot
        out[:, 1] = thetadot + self.dt * thetaacc
        return self.observation_space.clip(out)

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Terminated when fallen (``|theta| > pi/15``, written so that NaN counts as
        fallen); reward 1 per step, 0 on the step the pole falls."""
        terminated = ~(np.abs(s2[:, 0]) <= self.theta_limit)
        return 1.0 - terminated, terminated

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """Success = balanced until the time limit."""
        return np.asarray(truncated, dtype=bool) & ~np.asarray(terminated, dtype=bool)

    def step_kernel(self) -> StepKernel | None:
        """The compiled one-row step (:func:`_step`) and its constants."""
        box = self.observation_space
        return verified(self, StepKernel(_compiled_step(), np.array([
            self.force_scale, self.pole_mass, self.half_length, self.cart_mass + self.pole_mass,
            self.gravity, self.dt, box.low[0], box.low[1], box.high[0], box.high[1],
            self.theta_limit])))


def _step(s, a, c, s2, reward):  # pragma: no cover - compiled
    """One row of :meth:`CartPoleEnv.dynamics` and :meth:`CartPoleEnv.outcome`, in their
    order (the constants ``c`` of :meth:`CartPoleEnv.step_kernel`)."""
    theta, thetadot = s[0], s[1]
    force = c[0] * a[0]
    sin, cos = np.sin(theta), np.cos(theta)
    temp = (force + c[1] * c[2] * thetadot**2 * sin) / c[3]
    thetaacc = (c[4] * sin - cos * temp) / (c[2] * (4.0 / 3.0 - c[1] * cos**2 / c[3]))
    s2[0] = clamp(theta + c[5] * thetadot, c[6], c[8])
    s2[1] = clamp(thetadot + c[5] * thetaacc, c[7], c[9])
    terminated = not abs(s2[0]) <= c[10]  # NaN counts as fallen
    reward[0] = 1.0 - terminated
    return terminated


@functools.cache
def _compiled_step():
    """:func:`_step` as a cfunc, made on first use."""
    return numba.cfunc(STEP_SIGNATURE, cache=True)(_step)
