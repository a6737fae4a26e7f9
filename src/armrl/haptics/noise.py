"""Smooth Gaussian noise: white noise through a cascade of first-order low-pass filters.

Harris & Wolpert (1998) pass their motor noise through a second-order
muscle-like filter (time constants 30 and 40 ms); the same cascade with
other time constants gives the slow wobble of the pen against the device's
walls.  The output is stationary (a burn-in is discarded) with unit
standard deviation, and continuous with a continuous first derivative.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def smooth_noise(n: int, dt: float, taus: tuple[float, ...],
                 rng: np.random.Generator) -> np.ndarray:
    """``n`` samples, ``dt`` s apart, of unit-variance low-pass Gaussian noise.

    Parameters
    ----------
    n : number of samples; dt : sample spacing (s).
    taus : time constants (s) of the cascaded first-order filters.
    rng : source of randomness.

    Returns
    -------
    (n,) noise with stationary standard deviation 1.
    """
    burn = int(np.ceil(5.0 * sum(taus) / dt))
    return _cascade(rng.standard_normal(n + burn), dt, taus)[burn:] / _stationary_sd(
        dt, tuple(taus))


def _cascade(y: np.ndarray, dt: float, taus) -> np.ndarray:
    """``y`` through the cascaded first-order low-pass filters."""
    # imported here: scipy.signal takes over a second to import, and every armrl command
    # imports this module (the command line is generated from the stage registry)
    from scipy.signal import lfilter

    for tau in taus:
        alpha = np.exp(-dt / tau)
        y = lfilter([1.0 - alpha], [1.0, -alpha], y)
    return y


@lru_cache(maxsize=32)
def _stationary_sd(dt: float, taus: tuple[float, ...]) -> float:
    """Standard deviation of the cascade's output for unit white input (its impulse response)."""
    h = np.zeros(int(np.ceil(40.0 * sum(taus) / dt)) + 1)
    h[0] = 1.0
    h = _cascade(h, dt, taus)
    return float(np.sqrt(np.sum(h * h)))
