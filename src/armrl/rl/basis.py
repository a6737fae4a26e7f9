"""Tabular (one-hot grid) state basis phi(s) of the thesis's linear policies (docs/design.md §8)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.errors import ParameterError


@dataclass(frozen=True)
class TabularBasis:
    """One-hot indicator of the grid cell a state falls in.

    The box ``[low, high]`` is cut into ``bins[j]`` equal bins along state
    dimension j; states outside the box fall in the edge bins.  The feature
    vector has ``prod(bins)`` entries, exactly one of them 1.

    Parameters
    ----------
    low, high : (d_s,) corners of the grid.
    bins : (d_s,) number of bins per state dimension.

    Examples
    --------
    >>> basis = TabularBasis(low=(0.0, 0.0), high=(1.0, 1.0), bins=(2, 3))
    >>> basis.index(np.array([[0.1, 0.9], [0.6, 0.0]])).tolist()
    [2, 3]
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    bins: tuple[int, ...]

    def __post_init__(self) -> None:
        low, high, bins = (tuple(map(float, self.low)), tuple(map(float, self.high)),
                           tuple(map(int, self.bins)))
        if not len(low) == len(high) == len(bins):
            raise ParameterError("basis: low, high and bins need one entry per state dimension")
        if any(b < 1 for b in bins) or any(lo >= hi for lo, hi in zip(low, high, strict=True)):
            raise ParameterError(f"basis: need bins >= 1 and low < high, got {self}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "bins", bins)
        # derived once: the index is on the learners' hot path
        object.__setattr__(self, "_low", np.asarray(low))
        object.__setattr__(self, "_scale", np.asarray(bins) / (np.asarray(high) - np.asarray(low)))
        object.__setattr__(self, "_top", np.asarray(bins, dtype=np.float64) - 1.0)
        strides = np.cumprod((1, *bins[:0:-1]))[::-1].astype(np.int64)
        object.__setattr__(self, "_strides", strides)

    @property
    def n_features(self) -> int:
        """Length of phi(s): the number of grid cells."""
        return int(np.prod(self.bins))

    def index(self, s: np.ndarray) -> np.ndarray:
        """``(n,)`` int cell index of each state row of ``s`` ``(n, d_s)``."""
        cell = (np.asarray(s, dtype=np.float64) - self._low) * self._scale
        np.fmax(cell, 0.0, out=cell)  # fmax/fmin map NaN to the first cell instead of failing
        np.fmin(cell, self._top, out=cell)
        return cell.astype(np.int64) @ self._strides

    def features(self, s: np.ndarray) -> np.ndarray:
        """``(n, n_features)`` one-hot phi(s)."""
        idx = self.index(s)
        phi = np.zeros((len(idx), self.n_features))
        phi[np.arange(len(idx)), idx] = 1.0
        return phi

    def centers(self) -> np.ndarray:
        """``(n_features, d_s)`` the centre state of every cell, in index order."""
        axes = [lo + (np.arange(b) + 0.5) * (hi - lo) / b
                for lo, hi, b in zip(self.low, self.high, self.bins, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(self.bins))

    def to_data(self) -> dict:
        """Plain data for an artifact."""
        return {"low": list(self.low), "high": list(self.high), "bins": list(self.bins)}

    @classmethod
    def from_data(cls, data: dict) -> TabularBasis:
        """Inverse of :meth:`to_data`."""
        return cls(tuple(data["low"]), tuple(data["high"]), tuple(data["bins"]))


def cell_means(cells: np.ndarray, values: np.ndarray, n_cells: int,
               empty: float = 0.0) -> np.ndarray:
    """The mean of ``values`` in each cell: least squares on one-hot features.

    With one-hot features phi (a tabular basis, a tree's leaves, a table of
    (cell, action) pairs) the least-squares weight of a cell is the mean of
    the values of its rows (Alg. 6.5's LINEARIZE-POLICY, D-CSIRL's tabular
    reward, the mean action per leaf).

    Parameters
    ----------
    cells : (n,) int cell of each row, in ``[0, n_cells)``.
    values : (n,) or (n, d) the values to average.
    n_cells : number of cells.
    empty : the value of a cell no row falls in (0: the minimum-norm least-squares
        weight; NaN: "unknown").

    Returns
    -------
    (n_cells,) or (n_cells, d), as ``values``.

    Examples
    --------
    >>> cell_means(np.array([0, 0, 2]), np.array([1.0, 3.0, 5.0]), 3).tolist()
    [2.0, 0.0, 5.0]
    """
    values = np.asarray(values, dtype=float)
    columns = values[:, None] if values.ndim == 1 else values
    count = np.bincount(cells, minlength=n_cells)[:, None]
    total = np.stack([np.bincount(cells, weights=columns[:, j], minlength=n_cells)
                      for j in range(columns.shape[1])], axis=1)
    means = np.divide(total, count, out=np.full(total.shape, float(empty)), where=count > 0)
    return means.reshape(n_cells, *values.shape[1:])
