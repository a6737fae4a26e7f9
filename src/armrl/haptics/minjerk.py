"""Minimum-jerk sub-movements (Flash & Hogan 1985) and how long a person takes for one.

A minimum-jerk reach of amplitude ``D`` and duration ``T`` follows
``x(t) = x0 + D*s(t/T)`` with ``s(u) = 10u^3 - 15u^4 + 6u^5``: it starts and
ends at rest with zero acceleration.  Its duration comes from Fitts' law in
the Shannon form (MacKenzie 1992), lengthened when the force the movement
needs against the pen mass and the viscous resistance would exceed what
the person is willing to apply.
"""

from __future__ import annotations

import numpy as np

PEAK_SPEED_SHAPE = 1.875  # max of s'(u), at u = 1/2
PEAK_ACCEL_SHAPE = 10.0 / np.sqrt(3.0)  # max of |s''(u)|, at u = 1/2 -+ sqrt(3)/6


def minimum_jerk_shape(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised minimum-jerk position, velocity and acceleration ``s, s', s''`` at ``u``.

    Parameters
    ----------
    u : (n,) normalised time ``t/T``; clipped to [0, 1] (at rest before and after).

    Returns
    -------
    Three (n,) arrays; ``s`` goes from 0 to 1, ``s'`` and ``s''`` vanish at both ends.
    """
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    u2 = u * u
    s = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
    ds = 30.0 * u2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds


def fitts_duration(distance: np.ndarray, width: float, a: float, b: float) -> np.ndarray:
    """Movement time ``a + b*log2(D/W + 1)`` (s) of Fitts' law, Shannon form.

    Parameters
    ----------
    distance : amplitude ``D`` of the movement (m); its sign is ignored.
    width : target width ``W`` (m); the thesis's target is 2 x 0.0054 m.
    a : intercept (s); b : slope (s/bit).
    """
    return a + b * np.log2(np.abs(distance) / width + 1.0)


def effort_duration(distance: np.ndarray, resistance: float, mass: float,
                    peak_force: float) -> np.ndarray:
    """Shortest minimum-jerk duration (s) whose applied force stays below ``peak_force``.

    The applied force of the reach is ``f = m*xddot + k*xdot``; with the peaks
    of ``s'`` and ``|s''|`` it is at most ``m*5.774*D/T^2 + k*1.875*D/T``.
    Setting that bound to ``peak_force`` gives a quadratic in ``1/T``.

    Parameters
    ----------
    distance : amplitude (m); resistance : k (N s/m); mass : pen mass (kg);
    peak_force : largest force (N) the person plans to apply.
    """
    d = np.abs(np.asarray(distance, dtype=np.float64))
    qa = mass * PEAK_ACCEL_SHAPE * d
    qb = resistance * PEAK_SPEED_SHAPE * d
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_t = np.where(qa > 0, (np.sqrt(qb * qb + 4.0 * qa * peak_force) - qb) / (2.0 * qa),
                         np.inf)
        return 1.0 / inv_t
