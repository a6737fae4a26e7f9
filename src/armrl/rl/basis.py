"""State bases phi(s) of the linear policies and the COPDAC-Q learner (docs/design.md §8.5).

Every basis is sparse: a state activates ``n_active`` of the ``n_features``
features, each with a weight, and

    phi(s) = sum_i weight_i(s) e_{idx_i(s)}        (idx, weight) = basis.active(s)

The thesis's basis is the one-hot grid (:class:`TabularBasis`: one cell,
weight 1); beyond the thesis, :class:`TileBasis` is tile coding (one tile of
each of T offset grids, weight 1; Sutton & Barto 2018 §9.5.4),
:class:`GroupTileBasis` tile coding over groups of the state's dimensions (each
group tiled on its own, the features of all groups side by side), and
:class:`LinearBasis` features linear in the normalised state.  A basis kind is
one class plus one line of :data:`BASES`.

On tiles the learners' hot path (20 to 200 states a call, every environment
step) runs in compiled loops, where numpy paid its per-call overhead on every
(n, T, d_s) operation: the tile index (``TileBasis.active``) and theta^T phi(s)
at states (``TileBasis.values``, what :func:`linear_values` calls).  Each beats
the best numpy version found by >= 3x (``bench/learn.py`` prints both; the numpy
versions they replaced are ``tests/rl/rl_reference.py``).  The kernels write into
arrays they are given and return nothing: a returned array costs a microsecond
of boxing per call.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numba
import numpy as np

from armrl.errors import ParameterError
from armrl.params import check_memory


class Basis(Protocol):
    """What the learner, the linear policies and Alg. 6.5 need of a state basis."""

    kind: str  # its name in BASES, saved with it

    @property
    def n_features(self) -> int:
        """Length F of phi(s)."""

    @property
    def n_active(self) -> int:
        """Features every state activates."""

    @property
    def clamp_divisor(self) -> int | None:
        """theta is clamped to the action bounds divided by this (``n_active`` on the
        binary grids, so that mu(s), a sum of weight-1 entries, stays inside them); None:
        never clamped on this basis (the linear basis)."""

    def active(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``idx`` (n, n_active) int64 in ``[0, F)`` and ``weight`` (n, n_active) float64."""

    def features(self, s: np.ndarray) -> np.ndarray:
        """Dense ``(n, F)`` phi(s), for small uses."""

    def centers(self) -> np.ndarray:
        """``(m, d_s)`` states on which every distinct phi(s) of the box occurs once."""

    def to_data(self) -> dict:
        """Plain data with key ``"kind"``."""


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

    kind = "tabular"
    n_active = 1
    clamp_divisor = 1

    def __post_init__(self) -> None:
        low, high, bins = _checked_box(self.low, self.high, self.bins)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "bins", bins)
        # derived once: the index is on the learners' hot path
        object.__setattr__(self, "_low", np.asarray(low))
        object.__setattr__(self, "_scale", np.asarray(bins) / (np.asarray(high) - np.asarray(low)))
        object.__setattr__(self, "_top", np.asarray(bins, dtype=np.float64) - 1.0)
        strides = np.cumprod((1, *bins[:0:-1]))[::-1].astype(np.int64)
        object.__setattr__(self, "_strides", strides)
        # the tile kernels' tables (one tiling, not displaced): the compiled episodes' index
        d = len(bins)
        object.__setattr__(self, "_grid", (self._low, self._scale, np.zeros((d, 1)),
                                           self._top[:, None].copy(), strides,
                                           np.zeros(1, np.int64)))

    @property
    def n_features(self) -> int:
        """Length of phi(s): the number of grid cells."""
        return math.prod(self.bins)  # Python ints: exact however large the grid

    def index(self, s: np.ndarray) -> np.ndarray:
        """``(n,)`` int cell index of each state row of ``s`` ``(n, d_s)``."""
        cell = (np.asarray(s, dtype=np.float64) - self._low) * self._scale
        np.fmax(cell, 0.0, out=cell)  # fmax/fmin map NaN to the first cell instead of failing
        np.fmin(cell, self._top, out=cell)
        return cell.astype(np.int64) @ self._strides

    def active(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The one cell of each state, weight 1: ``(n, 1)`` each."""
        idx = self.index(s)[:, None]
        return idx, np.ones(idx.shape)

    def features(self, s: np.ndarray) -> np.ndarray:
        """``(n, n_features)`` one-hot phi(s)."""
        return _dense(self, s)

    def centers(self) -> np.ndarray:
        """``(n_features, d_s)`` the centre state of every cell, in index order."""
        axes = [lo + (np.arange(b) + 0.5) * (hi - lo) / b
                for lo, hi, b in zip(self.low, self.high, self.bins, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(self.bins))

    def to_data(self) -> dict:
        """Plain data for an artifact."""
        return {"kind": self.kind, "low": list(self.low), "high": list(self.high),
                "bins": list(self.bins)}

    @classmethod
    def from_data(cls, data: dict) -> TabularBasis:
        """Inverse of :meth:`to_data` (``"kind"`` is optional: older artifacts lack it)."""
        return cls(tuple(data["low"]), tuple(data["high"]), tuple(data["bins"]))


def _checked_box(low, high, bins) -> tuple[tuple[float, ...], tuple[float, ...], tuple[int, ...]]:
    """``low``, ``high``, ``bins`` as tuples, or a one-line ParameterError naming the field."""
    low, high = tuple(map(float, low)), tuple(map(float, high))
    bins = tuple(int(b) for b in np.atleast_1d(bins))
    if len(high) != len(low):
        raise ParameterError(f"basis high: need one entry per state dimension ({len(low)}), "
                             f"got {list(high)}")
    if len(bins) != len(low):
        raise ParameterError(f"basis bins: need one entry per state dimension ({len(low)}), "
                             f"got {list(bins)}")
    if any(b < 1 for b in bins):
        raise ParameterError(f"basis bins: need >= 1 per dimension, got {list(bins)}")
    if any(not lo < hi for lo, hi in zip(low, high, strict=True)):
        raise ParameterError(f"basis low: need low < high per dimension, got low {list(low)}, "
                             f"high {list(high)}")
    return low, high, bins


def _dense(basis: Basis, s: np.ndarray) -> np.ndarray:
    """Dense phi(s) ``(n, F)`` from ``basis.active``."""
    idx, weight = basis.active(s)
    phi = np.zeros((len(idx), basis.n_features))
    np.add.at(phi, (np.arange(len(idx))[:, None], idx), weight)
    return phi


def linear_values(basis: Basis, table: np.ndarray, s: np.ndarray,
                  offset: np.ndarray | int = 0) -> np.ndarray:
    """``sum_i weight_i(s) table[offset + idx_i(s)]`` per state: theta^T phi(s) of a linear map.

    ``table`` (rows, ...) holds the weights of one or several maps one after the other
    (a learner's or a policy's F rows start at ``offset``, one per state row, or one for
    all).  One cell of weight 1 is a row look-up: the tabular hot path, exactly as before.
    Tiles have their compiled path (:meth:`TileBasis.values`); any other basis its active
    features' rows, weighted and summed.
    """
    if isinstance(basis, TabularBasis):
        return table.take(offset + basis.index(s), axis=0)
    if isinstance(basis, (TileBasis, GroupTileBasis)):
        return basis.values(table, s, offset)
    idx, weight = basis.active(s)
    rows = table.take(np.asarray(offset)[..., None] + idx, axis=0)  # (n, n_active, ...)
    return np.einsum("ij,ij...->i...", weight, rows)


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


@dataclass(frozen=True)
class TileBasis:
    """Tile coding: ``tilings`` offset grids over the box, one active tile in each.

    Each tiling is a grid of tiles of the width of ``bins[k]`` equal bins of
    ``[low[k], high[k]]``, with ``bins[k] + 1`` tiles along dimension k so that the
    displaced grid still covers the box.  Tiling t is displaced by the asymmetric
    offset ``frac(t (2k + 1) / T)`` of a tile width along dimension k (Sutton &
    Barto 2018 §9.5.4: displacement vector (1, 3, 5, ...)), toward ``low``: its
    tile edges lie at ``low + (j - frac(t (2k + 1) / T)) * width``.  A state
    activates exactly one tile per tiling, with weight 1 (binary features, so
    that COPDAC-Q's step sizes divided by T move mu(s) as far as the tabular
    basis's do, docs/design.md §8.5).  States outside the box (and NaN) fall in
    the edge tiles the box's own edge states use.

    Feature index: ``t * prod(bins + 1) + ravel(tile)`` (row-major over dimensions).

    Parameters
    ----------
    low, high : (d_s,) corners of the box.
    bins : (d_s,) tile widths per dimension: ``(high - low) / bins``.
    tilings : T, the number of offset grids.

    Examples
    --------
    >>> basis = TileBasis(low=(0.0, 0.0), high=(1.0, 1.0), bins=(2, 2), tilings=2)
    >>> basis.active(np.array([[0.3, 0.8]]))[0].tolist()
    [[1, 14]]
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    bins: tuple[int, ...]
    tilings: int = 8

    kind = "tiles"

    def __post_init__(self) -> None:
        if int(self.tilings) < 1:
            raise ParameterError(f"basis tilings: need >= 1, got {self.tilings}")
        low, high, bins = _checked_box(self.low, self.high, self.bins)
        T = int(self.tilings)
        # its tables are a few (T, d_s) arrays: refused before they are, not by the kernel
        check_memory(8.0 * 8 * T * len(bins), f"--tilings {T} (the tile basis's tables)")
        for name, value in (("low", low), ("high", high), ("bins", bins), ("tilings", T)):
            object.__setattr__(self, name, value)
        nb = np.asarray(bins)
        k = np.arange(len(bins))
        # frac(t (2k + 1) / T), exact: the offsets are multiples of 1 / T
        offset = (np.arange(T)[:, None] * (2 * k + 1) % T) / T  # (T, d_s)
        object.__setattr__(self, "_offset", offset)
        object.__setattr__(self, "_low", np.asarray(low))
        object.__setattr__(self, "_scale", nb / (np.asarray(high) - np.asarray(low)))
        # the kernel's tables are (d_s, T), tilings innermost: the offsets again, and the
        # last tile a box state reaches (the extra tile only where the grid is displaced)
        object.__setattr__(self, "_shift", np.ascontiguousarray(offset.T))
        object.__setattr__(self, "_top", np.where(offset > 0, nb, nb - 1).T.astype(np.float64))
        strides = np.cumprod((1, *(nb[:0:-1] + 1)))[::-1].astype(np.int64)
        object.__setattr__(self, "_strides", strides)
        object.__setattr__(self, "_first", np.arange(T, dtype=np.int64) * int(np.prod(nb + 1)))
        # what the tile kernels take, in their order
        object.__setattr__(self, "_grid", (self._low, self._scale, self._shift, self._top,
                                           self._strides, self._first))

    @property
    def n_features(self) -> int:
        """T * prod(bins + 1) tiles."""
        return self.tilings * math.prod(b + 1 for b in self.bins)

    @property
    def n_active(self) -> int:
        """One tile per tiling."""
        return self.tilings

    @property
    def clamp_divisor(self) -> int:
        """``n_active``: mu(s), a sum of T weight-1 entries, stays inside the bounds."""
        return self.tilings

    def active(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tile of each tiling ``(n, T)`` (tiling order), weight 1 each."""
        s = np.asarray(s, dtype=np.float64)
        idx, weight = np.empty((len(s), self.tilings), np.int64), np.empty((len(s), self.tilings))
        _tile_index(s, *self._grid, idx, weight)
        return idx, weight

    def values(self, table: np.ndarray, s: np.ndarray, offset: np.ndarray | int = 0
               ) -> np.ndarray:
        """:func:`linear_values` on tiles: the rows of each state's T tiles summed in
        tiling order (the generic einsum sums in the order of its SIMD lanes: the last
        ulp may differ), compiled, without the active features in between."""
        s, table = np.asarray(s, dtype=np.float64), np.asarray(table, dtype=np.float64)
        out = np.empty((len(s), *table.shape[1:]))
        _tile_values(s, *self._grid, table.reshape(len(table), -1),
                     np.asarray(offset, dtype=np.int64).reshape(-1), out.reshape(len(s), -1))
        return out

    def features(self, s: np.ndarray) -> np.ndarray:
        """``(n, n_features)`` binary phi(s), T ones per row."""
        return _dense(self, s)

    def centers(self) -> np.ndarray:
        """``(prod(bins * T), d_s)`` the centres of the common refinement of the tilings:
        cells ``width / T`` wide (every tile edge lies on that lattice), each inside one
        tile of every tiling."""
        fine = TabularBasis(self.low, self.high, tuple(b * self.tilings for b in self.bins))
        return fine.centers()

    def to_data(self) -> dict:
        """Plain data for an artifact."""
        return {"kind": self.kind, "low": list(self.low), "high": list(self.high),
                "bins": list(self.bins), "tilings": self.tilings}

    @classmethod
    def from_data(cls, data: dict) -> TileBasis:
        """Inverse of :meth:`to_data`."""
        return cls(tuple(data["low"]), tuple(data["high"]), tuple(data["bins"]),
                   int(data["tilings"]))


@dataclass(frozen=True)
class GroupTileBasis:
    """Tile coding over groups of the state's dimensions: each group (a position and its
    velocity, say) has its own ``tilings`` offset grids over its dimensions alone
    (:class:`TileBasis`), and a state activates one tile per tiling of every group, weight
    1; the groups' features lie side by side (Sutton & Barto 2018 §9.5.4: tilings over
    subsets of the dimensions).  Memory and time per step grow with the number of groups,
    not as ``bins ** d_s``: the reach task in space, three groups (x, xdot), (y, ydot),
    (z, zdot) of 8 x 8 tiles and 8 tilings, has 1,944 features where one grid over its
    six dimensions would have 8 * 9 ** 6 = 4.3 million (docs/learner.md).

    theta is clamped per group (``clamp_divisor`` = ``tilings``): each group's part of
    mu(s) may span the action bounds, as one tiling set's does on :class:`TileBasis`
    (clamped by ``tilings`` * groups, each axis of the reach task in space could push at
    most a third of the bounds); the environment clips the sum.

    Parameters
    ----------
    low, high : (d_s,) corners of the box; bins : (d_s,) tile widths per dimension.
    tilings : T, offset grids per group.
    groups : the groups, tuples of dimension indices, every dimension in exactly one;
        empty: each dimension alone (a one-dimensional tile coding per dimension).
        The environment declares its own (:attr:`armrl.envs.core.ArmrlEnv.state_groups`).
    action_groups : for each action, the one group whose tiles it reads (the reach task:
        each axis's force its own axis's); empty: every action reads every group.  The
        learner keeps theta at 0 elsewhere (:meth:`action_mask`).  The environment
        declares it (:attr:`armrl.envs.core.ArmrlEnv.action_groups`).

    Examples
    --------
    >>> basis = GroupTileBasis((0, 0, 0), (1, 1, 1), (2, 2, 2), tilings=1, groups=((0, 2), (1,)))
    >>> basis.active(np.array([[0.3, 0.8, 0.6]]))[0].tolist()
    [[1, 10]]
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    bins: tuple[int, ...]
    tilings: int = 8
    groups: tuple[tuple[int, ...], ...] = ()
    action_groups: tuple[int, ...] = ()

    kind = "group_tiles"

    def __post_init__(self) -> None:
        low, high, bins = _checked_box(self.low, self.high, self.bins)
        d = len(bins)
        groups = tuple(tuple(int(i) for i in g) for g in self.groups) or tuple(
            (i,) for i in range(d))
        flat = sorted(i for g in groups for i in g)
        if flat != list(range(d)) or not all(groups):
            raise ParameterError(f"basis groups: every state dimension 0..{d - 1} in exactly "
                                 f"one group, got {[list(g) for g in groups]}")
        parts = tuple(TileBasis(tuple(low[i] for i in g), tuple(high[i] for i in g),
                                tuple(bins[i] for i in g), self.tilings) for g in groups)
        action_groups = tuple(int(g) for g in self.action_groups)
        if not all(0 <= g < len(groups) for g in action_groups):
            raise ParameterError(f"basis action_groups: each a group 0..{len(groups) - 1}, "
                                 f"got {list(action_groups)}")
        for name, value in (("low", low), ("high", high), ("bins", bins),
                            ("tilings", int(self.tilings)), ("groups", groups),
                            ("action_groups", action_groups)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_parts", parts)
        object.__setattr__(self, "_columns", tuple(np.array(g) for g in groups))
        object.__setattr__(self, "_first", np.cumsum([0, *(p.n_features for p in parts)]))

    @property
    def n_features(self) -> int:
        """The groups' tiles: sum over groups of T * prod(bins + 1)."""
        return int(self._first[-1])

    @property
    def n_active(self) -> int:
        """One tile per tiling of every group."""
        return self.tilings * len(self.groups)

    @property
    def clamp_divisor(self) -> int:
        """``tilings``: each group's part of mu(s) stays inside the bounds."""
        return self.tilings

    def active(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each group's tiles ``(n, T)`` side by side (group order), weight 1 each."""
        s = np.asarray(s, dtype=np.float64)
        idx = np.concatenate([part.active(s[:, cols])[0] + first for part, cols, first in
                              zip(self._parts, self._columns, self._first, strict=False)],
                             axis=1)
        return idx, np.ones(idx.shape)

    def values(self, table: np.ndarray, s: np.ndarray, offset: np.ndarray | int = 0
               ) -> np.ndarray:
        """:func:`linear_values`: each group's compiled tile sum
        (:meth:`TileBasis.values`), added in group order."""
        s, offset = np.asarray(s, dtype=np.float64), np.asarray(offset, dtype=np.int64)
        out = None
        for part, cols, first in zip(self._parts, self._columns, self._first, strict=False):
            value = part.values(table, s[:, cols], offset + first)
            out = value if out is None else out + value
        return out

    def features(self, s: np.ndarray) -> np.ndarray:
        """``(n, n_features)`` binary phi(s), T ones per group and row."""
        return _dense(self, s)

    def fit_actions(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Alg. 6.5 on this basis, ``(F, d_a)``: each action's least squares
        (:func:`ridge_fit`) on the tiles it reads, 0 elsewhere (as the learner keeps its
        theta); without ``action_groups``, one fit on every feature."""
        actions = np.asarray(actions, dtype=np.float64)
        if not self.action_groups:
            return ridge_fit(self, states, actions)
        theta = np.zeros((self.n_features, actions.shape[1]))
        states = np.asarray(states, dtype=np.float64)
        for k, g in enumerate(self.action_groups):
            theta[self._first[g]:self._first[g + 1], k] = ridge_fit(
                self._parts[g], states[:, self._columns[g]], actions[:, k])
        return theta

    def action_mask(self, d_a: int) -> np.ndarray | None:
        """``(F, d_a)`` True where action k reads feature f (its group's tiles), or None:
        every action reads every feature (no ``action_groups``)."""
        if not self.action_groups:
            return None
        if len(self.action_groups) != d_a:
            raise ParameterError(f"basis action_groups: one per action ({d_a}), got "
                                 f"{list(self.action_groups)}")
        mask = np.zeros((self.n_features, d_a), dtype=bool)
        for k, g in enumerate(self.action_groups):
            mask[self._first[g]:self._first[g + 1], k] = True
        return mask

    def centers(self) -> np.ndarray:
        """:func:`spread_states` over the box, 32 per feature: where a policy is
        least-squares fitted onto the basis (Alg. 6.5); a tile no state hits gets weight 0
        from :func:`ridge_fit`'s penalty."""
        return spread_states(self.low, self.high, 32 * self.n_features)

    def to_data(self) -> dict:
        """Plain data for an artifact."""
        return {"kind": self.kind, "low": list(self.low), "high": list(self.high),
                "bins": list(self.bins), "tilings": self.tilings,
                "groups": [list(g) for g in self.groups],
                "action_groups": list(self.action_groups)}

    @classmethod
    def from_data(cls, data: dict) -> GroupTileBasis:
        """Inverse of :meth:`to_data`."""
        return cls(tuple(data["low"]), tuple(data["high"]), tuple(data["bins"]),
                   int(data["tilings"]), tuple(tuple(g) for g in data["groups"]),
                   tuple(data["action_groups"]))


def spread_states(low: tuple[float, ...], high: tuple[float, ...], n: int) -> np.ndarray:
    """``(n, d_s)`` states uniform over the box, from a fixed seed (the same every call)."""
    return np.random.default_rng(0).uniform(low, high, (n, len(low)))


@numba.njit(cache=True, nogil=True, inline="always")
def _tiles_of(s, i, low, scale, shift, top, strides, first, tile, r):  # pragma: no cover
    """The tile of each tiling of state ``s[i]`` into ``tile[r]`` (T,): in tile widths of
    tiling t, ``(s - low) * scale + offset[t]`` clipped to ``[0, top[t]]`` (NaN to 0, as
    np.fmax does), truncated, raveled: the numpy version's arithmetic, the same indices.
    (Explicit loops over whole arrays: slices and slice assignments cost 3x.)"""
    T = len(first)
    for t in range(T):
        tile[r, t] = first[t]
    for k in range(s.shape[1]):
        u0 = (s[i, k] - low[k]) * scale[k]
        for t in range(T):  # tilings innermost: 2.5x faster than dimensions innermost
            u = u0 + shift[k, t]
            u = u if u > 0.0 else 0.0  # NaN too
            u = u if u < top[k, t] else top[k, t]
            tile[r, t] += np.int64(u) * strides[k]


@numba.njit(cache=True, nogil=True)
def _tile_index(s, low, scale, shift, top, strides, first, idx, weight):  # pragma: no cover
    """TileBasis.active's loop (bench/learn.py: 7x the numpy version on 20 and on 200
    states, 8.8 us against 59 on 20)."""
    for i in range(len(s)):
        _tiles_of(s, i, low, scale, shift, top, strides, first, idx, i)
        for t in range(len(first)):
            weight[i, t] = 1.0


@numba.njit(cache=True, nogil=True)
def _tile_values(s, low, scale, shift, top, strides, first_tile, table, first, out
                 ):  # pragma: no cover
    """TileBasis.values's loop: ``out[i] = sum_t table[first[i] + tile_t(s[i])]`` (first:
    one offset, or one per state).  bench/learn.py: 4x / 6x the best numpy version (the
    numpy tile index, then take and sum) on 20 / 200 states, 36 us against 218 on 200."""
    if len(first) != 1 and len(first) != len(s):
        raise ValueError("linear_values: need one offset, or one per state")
    tile = np.empty((1, len(first_tile)), np.int64)
    for i in range(len(s)):
        _tile_value(s, i, low, scale, shift, top, strides, first_tile, table,
                    first[0] if len(first) == 1 else first[i], tile, out[i])


@numba.njit(cache=True, nogil=True)
def _tile_value(s, i, low, scale, shift, top, strides, first_tile, table, base, tile, out
                ):  # pragma: no cover - compiled
    """``out = sum_t table[base + tile_t(s[i])]`` in tiling order (``tile``: (1, T) room
    for the indices), one state's theta^T phi(s)."""
    _tiles_of(s, i, low, scale, shift, top, strides, first_tile, tile, 0)
    for t in range(tile.shape[1]):
        if not 0 <= base + tile[0, t] < len(table):
            raise IndexError("linear_values: a tile's row outside the table")
    for k in range(table.shape[1]):
        total = table[base + tile[0, 0], k]
        for t in range(1, tile.shape[1]):
            total += table[base + tile[0, t], k]
        out[k] = total


@dataclass(frozen=True)
class LinearBasis:
    """Features linear in the normalised state: phi(s) = [1, z(s)], ``z`` each state
    dimension mapped from the box ``[low, high]`` to ``[-1, 1]`` and clipped there (NaN
    to 0).  Every feature is active; ``d_s + 1`` of them, so memory and time per step grow
    linearly in the dimension, where the grids grow as ``bins ** d_s`` (Mania et al. 2018
    found linear policies on normalised observations enough for the MuJoCo locomotion
    tasks).  A state basis beyond the thesis (docs/learner.md).

    theta is not clamped on this basis (``clamp_divisor`` None): a clamp that keeps mu(s)
    inside the action bounds limits every dimension's gain (InvertedPendulum-v5's kept
    policy: 26.6 clamped to the bounds / n_active, 225.5 to the bounds weight by weight,
    1000 unclamped; docs/learner.md); the environment clips the action.
    """

    clamp_divisor = None

    low: tuple[float, ...]
    high: tuple[float, ...]

    kind = "linear"

    def __post_init__(self) -> None:
        low, high, _ = _checked_box(self.low, self.high, (1,) * len(tuple(self.low)))
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "_mid", (np.asarray(high) + np.asarray(low)) / 2)
        object.__setattr__(self, "_half", (np.asarray(high) - np.asarray(low)) / 2)

    @property
    def n_features(self) -> int:
        """``d_s + 1``: a constant and one per state dimension."""
        return len(self.low) + 1

    @property
    def n_active(self) -> int:
        """Every feature."""
        return len(self.low) + 1

    def active(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices ``0..d_s`` of every row, weights ``[1, z(s)]``.  (A learner's every step:
        written into two arrays, without temporaries.)"""
        s = np.asarray(s, dtype=np.float64)
        weight = np.empty((len(s), self.n_features))
        weight[:, 0] = 1.0
        z = weight[:, 1:]
        np.subtract(s, self._mid, out=z)
        np.divide(z, self._half, out=z)
        np.clip(z, -1.0, 1.0, out=z)
        unknown = np.isnan(weight)
        if unknown.any():
            weight[unknown] = 0.0
        idx = np.empty(weight.shape, dtype=np.int64)
        idx[:] = np.arange(self.n_features)
        return idx, weight

    def features(self, s: np.ndarray) -> np.ndarray:
        """``(n, d_s + 1)`` dense phi(s) (the weights: every feature is active)."""
        return self.active(s)[1]

    def centers(self) -> np.ndarray:
        """``(32 (d_s + 1), d_s)`` states spread over the box (a fixed-seed uniform draw):
        where a policy is least-squares fitted onto the basis (Alg. 6.5)."""
        return spread_states(self.low, self.high, 32 * self.n_features)

    def to_data(self) -> dict:
        """Plain data for an artifact."""
        return {"kind": self.kind, "low": list(self.low), "high": list(self.high)}

    @classmethod
    def from_data(cls, data: dict) -> LinearBasis:
        """Inverse of :meth:`to_data`."""
        return cls(tuple(data["low"]), tuple(data["high"]))


def grid_tables(basis: Basis) -> tuple | None:
    """The tables the compiled tile kernels take (:func:`_tile_index`) for a grid basis:
    tiles, or the one-hot grid as one tiling without offset (the same cells as
    :meth:`TabularBasis.index`); None for any other basis."""
    return basis._grid if isinstance(basis, (TabularBasis, TileBasis)) else None


# every basis kind, by the name saved with it (DPGParams.basis chooses one)
BASES: dict[str, type] = {"tabular": TabularBasis, "tiles": TileBasis, "linear": LinearBasis,
                          "group_tiles": GroupTileBasis}
BOX = ("low", "high", "bins", "groups", "action_groups")
"""The fields a basis is built from that come with the domain (its box, its bins per
dimension and, for the group tiles, its groups of dimensions and the group each action
reads), not from a setting."""


def settings_of(kind: str) -> dict[str, Any]:
    """A basis kind's own settings beyond :data:`BOX`, with their defaults: the fields its
    class declares (``tiles``: ``tilings``, 8; ``tabular``: none).  Declared once, there;
    :meth:`armrl.rl.params.DPGParams.resolve`, :func:`make_basis`, FQI's pi_linear basis
    and the model world's FQI read them from here."""
    return {f.name: f.default for f in dataclasses.fields(BASES[kind]) if f.name not in BOX}


SETTINGS = tuple(sorted({name for kind in BASES for name in settings_of(kind)}))
"""Every basis kind's settings: each is a field of ``DPGParams`` and ``FQIParams`` (its
option; a test checks it)."""


def make_basis(cfg: dict[str, Any]) -> Basis:
    """The basis of resolved settings (:meth:`armrl.rl.params.DPGParams.resolve`): its kind,
    ``basis_low`` / ``basis_high``, ``bins`` and the kind's own settings."""
    cls = BASES[cfg["basis"]]
    box = {"low": cfg["basis_low"], "high": cfg["basis_high"], "bins": cfg["bins"],
           "groups": cfg.get("basis_groups", ()),
           "action_groups": cfg.get("basis_action_groups", ())}
    fields = {f.name for f in dataclasses.fields(cls)}  # (the linear basis has no bins)
    return cls(**{k: v for k, v in box.items() if k in fields},
               **{name: cfg[name] for name in settings_of(cfg["basis"])})


def basis_from_data(data: dict) -> Basis:
    """The basis saved by ``to_data`` (no ``"kind"``: a tabular basis saved before kinds)."""
    kind = data.get("kind", "tabular")
    if kind not in BASES:
        raise ParameterError(f"basis kind: expected one of {list(BASES)}, got {kind!r}")
    return BASES[kind].from_data(data)


RIDGE = 1e-6  # ridge_fit's penalty, per state a feature sees on average


def ridge_fit(basis: Basis, states: np.ndarray, values: np.ndarray,
              ridge: float = RIDGE) -> np.ndarray:
    """Least squares from phi(states) to ``values`` with a small ridge penalty, ``(F, ...)``.

    Solves ``(Phi^T Phi + lambda I) theta = Phi^T values`` on the (F, F) normal
    equations, built by scatter from the active features.  ``lambda = ridge`` x the mean
    diagonal of ``Phi^T Phi`` (the mean number of states per feature): small enough to
    leave the fit unchanged where the data decide it, and it picks the smallest weights
    where they do not (a feature no state activates gets 0; tile coding's weights are
    only defined up to constants traded between tilings).  Memory F^2 (1352 features:
    15 MB).
    """
    if not ridge > 0.0:  # NaN too; 0 would leave the unseen tiles' weights undetermined
        raise ParameterError(f"ridge: need a penalty > 0, got {ridge}")
    values = np.asarray(values, dtype=np.float64)
    columns = values[:, None] if values.ndim == 1 else values
    idx, weight = basis.active(states)
    F = basis.n_features
    pair = (idx[:, :, None] * F + idx[:, None, :]).ravel()
    gram = np.bincount(pair, weights=(weight[:, :, None] * weight[:, None, :]).ravel(),
                       minlength=F * F).reshape(F, F)
    flat, w = idx.ravel(), weight.ravel()
    rhs = np.stack([np.bincount(flat, weights=w * np.repeat(columns[:, j], idx.shape[1]),
                                minlength=F) for j in range(columns.shape[1])], axis=1)
    lam = ridge * max(float(np.trace(gram)) / F, 1.0)
    gram[np.diag_indices(F)] += lam
    theta = np.linalg.solve(gram, rhs)
    return theta.reshape(F, *values.shape[1:])
