"""A minimal Gymnasium-compatible ``Box`` space (gymnasium itself stays optional), and the
words for where a reset draws its start."""

from __future__ import annotations

import numpy as np

from armrl.errors import ParameterError

STARTS = ("eval", "sampling", "zero")
"""Where a reset draws its start state: the vocabulary of :class:`armrl.envs.ArmrlEnv`'s
notes."""


class Box:
    """A box ``[low, high]`` in R^d (float64), like ``gymnasium.spaces.Box``.

    Parameters
    ----------
    low, high : (d,) bounds of equal shape, ``low <= high`` (infinite bounds are allowed,
        NaN is not).

    Raises
    ------
    ParameterError
        If the shapes differ, a bound is NaN or ``low > high`` somewhere.
    """

    def __init__(self, low, high) -> None:
        self.low = np.asarray(low, dtype=np.float64).ravel()
        self.high = np.asarray(high, dtype=np.float64).ravel()
        if (self.low.shape != self.high.shape or np.isnan(self.low).any()
                or np.isnan(self.high).any() or np.any(self.low > self.high)):
            raise ParameterError(f"Box: low {self.low.tolist()} and high {self.high.tolist()} "
                                 "must have the same shape, no NaN and low <= high")
        self.shape = self.low.shape
        self.dtype = np.dtype(np.float64)

    def sample(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform draw(s): shape ``(d,)`` or ``(n, d)``."""
        size = self.shape if n is None else (n, *self.shape)
        return rng.uniform(self.low, self.high, size=size)

    def contains(self, x) -> bool:
        """True if ``x`` (or every row of it) lies in the box."""
        x = np.asarray(x, dtype=np.float64)
        return bool(x.shape[-1:] == self.shape and np.all((x >= self.low) & (x <= self.high)))

    def clip(self, x: np.ndarray) -> np.ndarray:
        """``x`` clipped into the box."""
        return np.clip(x, self.low, self.high)

    def __repr__(self) -> str:
        return f"Box({self.low.tolist()}, {self.high.tolist()})"

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Box) and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    __hash__ = None  # mutable arrays inside
