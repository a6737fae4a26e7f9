"""PHANToM Premium 1.5 kinematics (docs/design.md §4.1; Cavusoglu, Feygin & Tendick 2002).

Origin at the home position, where all joint angles are 0; ``q1`` turns the
base, ``q2`` is the angle of the first link and ``q3`` the absolute angle of
the second link (driven through the parallelogram)::

    r = l1*cos(q2) + l2*sin(q3)
    x = sin(q1)*r
    y = l2 - l2*cos(q3) + l1*sin(q2)
    z = -l1 + cos(q1)*r

x is the movement axis of the task; the device's walls keep y and z near 0.
Every function takes arrays of shape ``(..., 3)`` and works on the last axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.errors import ParameterError


@dataclass(frozen=True)
class PhantomGeometry:
    """Link lengths of the device (thesis §3.3.3, docs/design.md §4.1).

    Attributes
    ----------
    l1 : length of the first link, m.
    l2 : length of the second link, m.
    """

    l1: float = 0.215  # m
    l2: float = 0.170  # m

    def __post_init__(self) -> None:
        for name in ("l1", "l2"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ParameterError(f"geometry: {name} must be a positive length in m, "
                                     f"got {value!r}")


DEFAULT_GEOMETRY = PhantomGeometry()


def forward_kinematics(q: np.ndarray, geometry: PhantomGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Pen position ``p = (x, y, z)`` (m) of joint angles ``q`` (rad), docs/design.md §4.1.

    Parameters
    ----------
    q : (..., 3) joint angles.

    Returns
    -------
    (..., 3) pen positions, origin at the home position ``q = 0``.
    """
    q = np.asarray(q, dtype=np.float64)
    l1, l2 = geometry.l1, geometry.l2
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    r = l1 * np.cos(q2) + l2 * np.sin(q3)
    return np.stack([np.sin(q1) * r,
                     l2 - l2 * np.cos(q3) + l1 * np.sin(q2),
                     -l1 + np.cos(q1) * r], axis=-1)


def jacobian(q: np.ndarray, geometry: PhantomGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Jacobian ``J(q) = dp/dq`` so that pen velocity is ``J(q) @ qdot`` (docs/design.md §4.1).

    Parameters
    ----------
    q : (..., 3) joint angles.

    Returns
    -------
    (..., 3, 3) with rows (x, y, z) and columns (q1, q2, q3).
    """
    q = np.asarray(q, dtype=np.float64)
    l1, l2 = geometry.l1, geometry.l2
    s1, s2, s3 = np.sin(q[..., 0]), np.sin(q[..., 1]), np.sin(q[..., 2])
    c1, c2, c3 = np.cos(q[..., 0]), np.cos(q[..., 1]), np.cos(q[..., 2])
    r = l1 * c2 + l2 * s3
    zero = np.zeros_like(r)
    rows = [[c1 * r, -l1 * s1 * s2, l2 * s1 * c3],
            [zero, l1 * c2, l2 * s3],
            [-s1 * r, -l1 * c1 * s2, l2 * c1 * c3]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def inverse_kinematics(p: np.ndarray, geometry: PhantomGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Joint angles ``q`` with ``forward_kinematics(q) == p``, on the home branch.

    Parameters
    ----------
    p : (..., 3) pen positions (m).

    Returns
    -------
    (..., 3) joint angles (rad); the elbow branch that contains the home pose.

    Raises
    ------
    ParameterError
        If a point is out of the device's reach.

    Notes
    -----
    ``q1 = atan2(x, z + l1)`` and ``r = hypot(x, z + l1)``.  With
    ``psi = q3 - pi/2`` the remaining equations are a planar two-link arm,
    ``l1*(cos q2, sin q2) + l2*(cos psi, sin psi) = (r, y - l2)``, solved by
    the law of cosines with ``psi - q2 = -acos(c)`` (the home pose has
    ``psi - q2 = -pi/2``).
    """
    p = np.asarray(p, dtype=np.float64)
    l1, l2 = geometry.l1, geometry.l2
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    q1 = np.arctan2(x, z + l1)
    r = np.hypot(x, z + l1)
    h = y - l2
    c = (r * r + h * h - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if np.any(~(np.abs(c) <= 1.0)):
        raise ParameterError("inverse_kinematics: point out of the device's reach "
                             f"(l1={l1}, l2={l2})")
    gamma = -np.arccos(c)
    q2 = np.arctan2(h, r) - np.arctan2(l2 * np.sin(gamma), l1 + l2 * np.cos(gamma))
    q3 = q2 + gamma + np.pi / 2.0
    return np.stack([q1, q2, q3], axis=-1)


def cartesian_velocity(q: np.ndarray, dq: np.ndarray,
                       geometry: PhantomGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Pen velocity ``J(q) @ dq`` (m/s) of joint angular velocities ``dq`` (rad/s).

    Parameters
    ----------
    q, dq : (..., 3) joint angles and angular velocities.

    Returns
    -------
    (..., 3) pen velocities.
    """
    return np.einsum("...ij,...j->...i", jacobian(q, geometry), np.asarray(dq, np.float64))


def joint_velocity(q: np.ndarray, pdot: np.ndarray,
                   geometry: PhantomGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Joint angular velocities ``J(q)^-1 @ pdot`` (rad/s) of pen velocities (m/s).

    Parameters
    ----------
    q, pdot : (..., 3) joint angles and pen velocities.

    Returns
    -------
    (..., 3) joint angular velocities.
    """
    pdot = np.asarray(pdot, dtype=np.float64)
    return np.linalg.solve(jacobian(q, geometry), pdot[..., None])[..., 0]
