"""The PHANToM's angular velocity sensors (thesis §3.3.3), as armrl simulates them.

Each joint's sensor watches slots spaced ``slot_angle`` apart and measures
angular velocity by timing the travel between consecutive slots with an
80 MHz clock.  A data card reads the most recent value at 1 kHz.  The model:

- the reading at time ``tau`` is ``dir * slot_angle / max(interval, elapsed)``
  where ``interval`` is the time between the last two slot crossings
  (counted in whole clock ticks: quantisation), ``elapsed`` the time since
  the last one (so the reading decays once the joint stops), and ``dir`` the
  direction of the last crossing; 0 before two crossings, after ``timeout``
  without one, and right after a reversal (two crossings in opposite
  directions time no travel between slots);
- the card's read instants jitter around the nominal 1 kHz grid (Gaussian,
  ``jitter`` s standard deviation); the logged ``t`` stays the nominal grid.

The slot spacing is our assumption: 2 pi / 40000 rad, about the device's
nominal 0.03 mm resolution at the tip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SlotEncoder:
    """Parameters of the slot-timing velocity sensor.

    Attributes
    ----------
    slot_angle : angle between slots (rad).
    clock_hz : clock that times the travel between slots (Hz).
    timeout : a reading older than this (s) is reported as 0.
    jitter : standard deviation of the read instants around the nominal grid (s).
    """

    slot_angle: float = 2.0 * np.pi / 40000.0  # rad
    clock_hz: float = 80e6  # Hz
    timeout: float = 0.02  # s
    jitter: float = 10e-6  # s


DEFAULT_ENCODER = SlotEncoder()


def slot_crossings(t: np.ndarray, q: np.ndarray,
                   slot_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and directions of the slot crossings of one joint angle trajectory.

    Parameters
    ----------
    t : (n,) increasing sample times (s) of a finely sampled trajectory.
    q : (n,) joint angle (rad) at those times; linear in between.
    slot_angle : slot spacing (rad).

    Returns
    -------
    times : (m,) crossing times, increasing; dirs : (m,) +1 or -1.
    """
    k = np.floor(q / slot_angle).astype(np.int64)
    dk = np.diff(k)
    counts = np.abs(dk)
    seg = np.repeat(np.arange(len(dk)), counts)
    # j-th boundary crossed inside its interval: 0, 1, 2, ...
    first = np.cumsum(counts) - counts
    j = np.arange(len(seg)) - np.repeat(first, counts)
    dirs = np.sign(dk[seg])
    boundary = np.where(dirs > 0, k[seg] + j + 1, k[seg] - j)
    q0, q1 = q[seg], q[seg + 1]
    frac = (boundary * slot_angle - q0) / (q1 - q0)
    times = t[seg] + np.clip(frac, 0.0, 1.0) * (t[seg + 1] - t[seg])
    return times, dirs.astype(np.float64)


def read_velocity(times: np.ndarray, dirs: np.ndarray, read_times: np.ndarray,
                  encoder: SlotEncoder) -> np.ndarray:
    """Velocity readings (rad/s) of one joint at ``read_times``, from its slot crossings.

    Parameters
    ----------
    times, dirs : crossings from :func:`slot_crossings`.
    read_times : (n,) instants at which the data card reads the sensor.
    encoder : sensor parameters.

    Returns
    -------
    (n,) readings.
    """
    if len(times) < 2:
        return np.zeros(len(read_times))
    c = np.searchsorted(times, read_times, side="right") - 1
    ok = c >= 1
    cc = np.where(ok, c, 1)
    ticks = np.maximum(np.rint((times[cc] - times[cc - 1]) * encoder.clock_hz), 1.0)
    interval = ticks / encoder.clock_hz
    elapsed = read_times - times[cc]
    reading = dirs[cc] * encoder.slot_angle / np.maximum(interval, elapsed)
    same_way = dirs[cc] == dirs[cc - 1]
    return np.where(ok & same_way & (elapsed <= encoder.timeout), reading, 0.0)


def sense_joint_velocities(t: np.ndarray, q: np.ndarray, read_times: np.ndarray,
                           encoder: SlotEncoder) -> np.ndarray:
    """Readings of all three joints' sensors.

    Parameters
    ----------
    t : (n,) fine time grid; q : (n, 3) joint angles on it.
    read_times : (m,) read instants (inside ``t``'s span).

    Returns
    -------
    (m, 3) angular velocity readings (rad/s).
    """
    out = np.empty((len(read_times), q.shape[1]))
    for j in range(q.shape[1]):  # three joints
        times, dirs = slot_crossings(t, q[:, j], encoder.slot_angle)
        out[:, j] = read_velocity(times, dirs, read_times, encoder)
    return out
