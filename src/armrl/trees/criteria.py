"""Split criteria: per-sample sufficient statistics and the proxy score of a split.

A criterion turns each sample into a column of additive statistics ``phi``
(counts first, then sums, Gram entries, ...).  The splitter takes prefix sums
of ``phi`` along each feature's sorted order, so the statistics of every child
of every candidate threshold cost one subtraction, and calls :meth:`score`
with the children's statistics (higher is better).  A criterion also turns a
node's statistics into its leaf parameters (:meth:`node_values`), read by the
leaf model of the same kind in :mod:`armrl.trees.leaves`.

Statistics are centred per node (labels, and standardised features for linear
leaves, minus the node's mean), which keeps prefix sums small and the
subtractions accurate.  ``log_cdf`` has no sufficient statistics for its
score (eq. 4.9): it fits the children's linear-Gaussian models from the Gram
statistics and then evaluates log f_CDF on every sample of the node, so it is
used with a bounded candidate set by default, and evaluates it only on the few
candidates of each node whose score the Gram statistics predict best
(``TreeParams.screen``, :meth:`LogCDF.score`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise
from typing import ClassVar

import numpy as np

from armrl.errors import ParameterError
from armrl.trees import gram
from armrl.trees.leaves import expected_log_f_cdf, log_f_cdf
from armrl.trees.params import TreeParams

MAX_PAIRS = 1 << 21
"""Sample-candidate pairs evaluated at once by ``log_cdf`` (bounds memory)."""


@dataclass
class Level:
    """Statistics of the active samples at one depth of the growing tree."""

    phi: np.ndarray
    """(m, n) per-sample statistics, filled on the active samples."""
    centre: dict
    """Per-node centring of this level (arrays with one row per node)."""
    tie_scale: np.ndarray | None = None
    """(n_seg,) per node, the unit of the scores' rounding (the margin of ``builder.TIE_TOL``);
    None: each node's best score so far."""


@dataclass
class SplitContext:
    """What a sample-scored criterion needs besides the children's statistics."""

    phi_sorted: np.ndarray
    """(m, A) statistics of the active samples in the feature's sorted order."""
    start: np.ndarray
    """(N,) first position of each candidate's node."""
    end: np.ndarray
    """(N,) one past the last position of each candidate's node."""
    cuts: tuple
    """Positions where the children change: one (N,) array (binary) or two (ternary)."""


class Criterion:
    """Base class: additive statistics, a proxy score, leaf parameters from node statistics."""

    name: ClassVar[str]
    leaf_kind: ClassVar[str]
    sample_scored: ClassVar[bool] = False

    def __init__(self, X: np.ndarray, Y: np.ndarray, params: TreeParams) -> None:
        self.X = X
        self.Y = Y
        self.params = params

    def targets(self) -> np.ndarray:
        """(n, k) labels whose single unique value per node stops the growth."""
        return self.Y

    def leaf_info(self) -> dict:
        """Tree-wide leaf parameters (not per node)."""
        return {}

    def level(self, samples: np.ndarray, seg_start: np.ndarray) -> Level:
        """Statistics of ``samples`` (grouped by node, ``seg_start`` offsets)."""
        raise NotImplementedError

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        """Proxy quality (N,) of splits whose children have statistics ``kids`` (m, N) each."""
        raise NotImplementedError

    def node_values(self, totals: np.ndarray, level: Level) -> dict:
        """Leaf parameters of the level's nodes from their statistics ``totals`` (m, n_seg)."""
        raise NotImplementedError


def _segment_means(values: np.ndarray, seg_start: np.ndarray) -> np.ndarray:
    """Per-segment column means (n_seg, k) of ``values`` (A, k) grouped by segment."""
    sums = np.add.reduceat(values, seg_start[:-1], axis=0)
    return sums / np.diff(seg_start)[:, None]


def _repeat(per_seg: np.ndarray, seg_start: np.ndarray) -> np.ndarray:
    return np.repeat(per_seg, np.diff(seg_start), axis=0)


class SSE(Criterion):
    """Sum of squared errors around the child means; constant leaves (FQI Q-trees)."""

    name = "sse"
    leaf_kind = "constant"

    def level(self, samples: np.ndarray, seg_start: np.ndarray) -> Level:
        k = self.Y.shape[1]
        y = self.Y[samples]
        mean = _segment_means(y, seg_start)
        phi = getattr(self, "_phi", None)
        if phi is None:
            phi = self._phi = np.ones((1 + k, len(self.Y)))
        centred = y - _repeat(mean, seg_start)
        phi[1:, samples] = centred.T
        # The node's sum of squares, the largest score of any split of it: scores are rounded
        # on this scale, and a zero-gain split (tied labels) scores rounding noise near 0.
        sst = np.add.reduceat(np.sum(centred**2, axis=1), seg_start[:-1])
        return Level(phi, {"mean": mean}, sst)

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        # SSE reduction = sum over children of (sum of centred y)^2 / n.
        total = 0.0
        for kid in kids:
            total = total + np.sum(kid[1:] ** 2, axis=0) / np.maximum(kid[0], 1.0)
        return total

    def node_values(self, totals: np.ndarray, level: Level) -> dict:
        return {"value": level.centre["mean"] + (totals[1:] / totals[0]).T}


class _ClassCounts(Criterion):
    """Class counts per child; class-probability leaves."""

    leaf_kind = "class"

    def __init__(self, X: np.ndarray, Y: np.ndarray, params: TreeParams) -> None:
        super().__init__(X, Y, params)
        self.classes, codes = np.unique(Y[:, 0], return_inverse=True)
        self.codes = codes.reshape(-1, 1)
        onehot = np.zeros((1 + len(self.classes), len(codes)))
        onehot[0] = 1.0
        onehot[1 + codes, np.arange(len(codes))] = 1.0
        self._phi = onehot

    def targets(self) -> np.ndarray:
        return self.codes

    def leaf_info(self) -> dict:
        return {"classes": self.classes}

    def level(self, samples: np.ndarray, seg_start: np.ndarray) -> Level:
        return Level(self._phi, {})

    def node_values(self, totals: np.ndarray, level: Level) -> dict:
        return {"proba": (totals[1:] / totals[0]).T}


class Gini(_ClassCounts):
    """Gini impurity weighted by child size (minimised)."""

    name = "gini"

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        total = 0.0
        for kid in kids:
            n = np.maximum(kid[0], 1.0)
            total = total - (kid[0] - np.sum(kid[1:] ** 2, axis=0) / n)
        return total


class Entropy(_ClassCounts):
    """Shannon entropy weighted by child size (minimised)."""

    name = "entropy"

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        total = 0.0
        for kid in kids:
            n = np.maximum(kid[0], 1.0)
            counts = kid[1:]
            logs = np.log(np.where(counts > 0, counts, 1.0) / n)
            total = total + np.sum(counts * logs, axis=0)
        return total


class _LinearStats(Criterion):
    """Gram statistics of ``z = [1, x]`` (standardised, node-centred x) and centred y."""

    def __init__(self, X: np.ndarray, Y: np.ndarray, params: TreeParams) -> None:
        super().__init__(X, Y, params)
        self.x_mean = X.mean(axis=0)
        std = X.std(axis=0)
        self.x_scale = np.where(std > 0, std, 1.0)
        self.Xs = (X - self.x_mean) / self.x_scale
        self.p = X.shape[1] + 1
        self.k = Y.shape[1]
        self.vi, self.vj = gram.vech_pairs(self.p)
        self.q = len(self.vi)
        self._phi = np.zeros((self.q + self.p * self.k + self.k, len(X)))

    def level(self, samples: np.ndarray, seg_start: np.ndarray) -> Level:
        xs = self.Xs[samples]
        y = self.Y[samples]
        x_mean = _segment_means(xs, seg_start)
        y_mean = _segment_means(y, seg_start)
        z = np.empty((len(samples), self.p))
        z[:, 0] = 1.0
        z[:, 1:] = xs - _repeat(x_mean, seg_start)
        yc = y - _repeat(y_mean, seg_start)
        phi = self._phi
        phi[: self.q, samples] = (z[:, self.vi] * z[:, self.vj]).T
        zy = z[:, :, None] * yc[:, None, :]
        phi[self.q : self.q + self.p * self.k, samples] = zy.reshape(len(samples), -1).T
        phi[self.q + self.p * self.k :, samples] = (yc**2).T
        return Level(phi, {"x_mean": x_mean, "y_mean": y_mean})

    def unpack(self, stats: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gram (p, p, N), Z^T y (p, k, N) and y^T y (k, N) from statistics (m, N)."""
        g = gram.unvech(stats[: self.q], self.p)
        zty = stats[self.q : self.q + self.p * self.k].reshape(self.p, self.k, -1)
        yty = stats[self.q + self.p * self.k :]
        return g, zty, yty

    def raw_coefficients(self, beta: np.ndarray, level: Level) -> dict:
        """Coefficients (n_seg, d, k) and intercepts (n_seg, k) in the raw feature units.

        ``beta`` (p, k, n_seg) are the coefficients of the node-centred ``z``.
        """
        beta = beta.transpose(2, 0, 1)
        coef = beta[:, 1:, :] / self.x_scale[None, :, None]
        shift = self.x_mean / self.x_scale + level.centre["x_mean"]
        intercept = level.centre["y_mean"] + beta[:, 0, :]
        intercept = intercept - np.einsum("nd,ndk->nk", shift, beta[:, 1:, :])
        return {"coef": coef, "intercept": intercept}


class R2(_LinearStats):
    """r^2_split of eq. 4.4; linear leaves (reward trees)."""

    name = "r2"
    leaf_kind = "linear"

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        model = 0.0
        around_mean = 0.0
        for kid in kids:
            g, zty, yty = self.unpack(kid)
            model = model + gram.residual_sse(g, zty, yty).sum(axis=0)
            n = np.maximum(kid[0], 1.0)
            around_mean = around_mean + np.sum(yty - zty[0] ** 2 / n, axis=0)
        around_mean = np.maximum(around_mean, 0.0)
        safe = np.where(around_mean > 0, around_mean, 1.0)
        return np.where(around_mean > 0, 1.0 - model / safe, 1.0)

    def node_values(self, totals: np.ndarray, level: Level) -> dict:
        beta, _ = gram.solve(*self.unpack(totals))
        return self.raw_coefficients(beta, level)


class LinearSSE(R2):
    """Sum of the children's linear least-squares residuals (M5 / linear-tree's criterion).

    Not in the thesis; same linear leaves as ``r2``, ranked by absolute fit.
    """

    name = "linear_sse"

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        return -sum(gram.residual_sse(*self.unpack(kid)).sum(axis=0) for kid in kids)


class LogCDF(_LinearStats):
    """Sum of log f_CDF over the children's samples, eq. 4.9; linear-Gaussian leaves.

    Each child is a linear-Gaussian model: mean by least squares on the inputs,
    standard deviation per output from the residuals (maximum likelihood,
    ``sqrt(SSE / n)``), floored at ``sigma_floor * delta``.
    """

    name = "log_cdf"
    leaf_kind = "linear_gaussian"
    sample_scored = True

    def __init__(self, X: np.ndarray, Y: np.ndarray, params: TreeParams) -> None:
        super().__init__(X, Y, params)
        self.delta = default_delta(Y, params)
        self.sigma_min = params.sigma_floor * self.delta

    def leaf_info(self) -> dict:
        return {"delta": self.delta}

    def fit(self, stats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients (p, k, N) in centred coordinates and floored sigmas (k, N)."""
        beta, sse = gram.solve(*self.unpack(stats))
        sigma = np.sqrt(sse / np.maximum(stats[0], 1.0))
        return beta, np.maximum(sigma, self.sigma_min[:, None])

    def score(self, kids: list[np.ndarray], ctx: SplitContext) -> np.ndarray:
        """Eq. 4.9 of each candidate; with ``params.screen`` = K > 0 only on the K
        candidates of each node (of this feature and split shape) that :meth:`predicted`
        ranks first, the others -inf (never chosen).  The default K = 64 grew the tree of
        every candidate on 27 of 28 demonstration sets (held-out log-likelihood +0.01% +-
        0.05% of its), 2-4x faster (bench/screen.py, docs/design.md §6.2)."""
        fits = [self.fit(kid) for kid in kids]
        k = self.params.screen
        keep = None if k == 0 or len(ctx.start) <= k else top_per_node(
            self.predicted(kids, fits), ctx.start, k)
        if keep is None:
            return self._log_likelihood(fits, ctx)
        out = np.full(len(ctx.start), -np.inf)
        out[keep] = self._log_likelihood(
            [(beta[..., keep], sigma[:, keep]) for beta, sigma in fits],
            SplitContext(ctx.phi_sorted, ctx.start[keep], ctx.end[keep],
                         tuple(c[keep] for c in ctx.cuts)))
        return out

    def predicted(self, kids: list[np.ndarray], fits: list[tuple]) -> np.ndarray:
        """Eq. 4.9 predicted from the children's statistics alone (N,): each child's count
        times the mean log f_CDF of Gaussian residuals of its own sigma,
        :func:`~armrl.trees.leaves.expected_log_f_cdf` (exact in expectation when the
        child's residuals are Gaussian)."""
        return sum((kid[0] * expected_log_f_cdf(self.delta[:, None] / sigma)).sum(axis=0)
                   for kid, (_, sigma) in zip(kids, fits, strict=True))

    def _log_likelihood(self, fits: list[tuple], ctx: SplitContext) -> np.ndarray:
        """Eq. 4.9, log f_CDF summed over every sample of each candidate's children (N,)."""
        z = ctx.phi_sorted[: self.p]  # vech entries (0, j) are z_j since z_0 = 1
        y = ctx.phi_sorted[self.q : self.q + self.k]  # z_0 * y
        edges = (ctx.start, *ctx.cuts, ctx.end)
        out = np.zeros(len(ctx.start))
        bounds = _chunks(ctx.end - ctx.start, MAX_PAIRS)
        for lo, hi in pairwise(bounds):
            for (a, b), (beta, sigma) in zip(pairwise(edges), fits, strict=True):
                out[lo:hi] += self._child_loglik(
                    beta[..., lo:hi], sigma[:, lo:hi], z, y, a[lo:hi], b[lo:hi]
                )
        return out

    def _child_loglik(self, beta, sigma, z, y, a, b) -> np.ndarray:
        """Sum of log f_CDF over positions [a, b) of each candidate's child (N,)."""
        lengths = b - a
        first = np.cumsum(lengths) - lengths
        pos = np.arange(lengths.sum()) + np.repeat(a - first, lengths)
        zs = [np.take(z[j], pos) for j in range(1, self.p)]
        total = np.zeros(len(pos))
        for o in range(self.k):  # one model per run of positions: repeat, no gather
            mean = np.repeat(beta[0, o], lengths)
            for j, zj in enumerate(zs, start=1):
                mean += zj * np.repeat(beta[j, o], lengths)
            res = np.take(y[o], pos) - mean
            total += log_f_cdf(res, np.repeat(sigma[o], lengths), self.delta[o])
        out = np.zeros(len(a))
        nonempty = lengths > 0
        out[nonempty] = np.add.reduceat(total, first[nonempty]) if len(total) else 0.0
        return out

    def node_values(self, totals: np.ndarray, level: Level) -> dict:
        beta, sigma = self.fit(totals)
        return {**self.raw_coefficients(beta, level), "sigma": sigma.T}


def top_per_node(values: np.ndarray, node: np.ndarray, k: int) -> np.ndarray | None:
    """Sorted indices of the ``k`` largest ``values`` of each node (ties: the first),
    ``node`` non-decreasing; None when that is every index (``k`` 0: no limit)."""
    if k == 0 or len(node) <= k:
        return None
    order = np.lexsort((-values, node))
    first = np.flatnonzero(np.r_[True, node[order][1:] != node[order][:-1]])
    rank = np.arange(len(order)) - np.repeat(first, np.diff(np.r_[first, len(order)]))
    if rank.max() < k:
        return None
    return np.sort(order[rank < k])


def _chunks(lengths: np.ndarray, budget: int) -> np.ndarray:
    """Boundaries splitting consecutive items into runs of at most ``budget`` total length."""
    ends = np.cumsum(lengths)
    cuts = [0]
    while cuts[-1] < len(lengths):
        done = ends[cuts[-1] - 1] if cuts[-1] > 0 else 0
        nxt = int(np.searchsorted(ends, done + budget, side="right"))
        cuts.append(max(nxt, cuts[-1] + 1))
    return np.asarray(cuts)


def default_delta(Y: np.ndarray, params: TreeParams) -> np.ndarray:
    """Per-output f_CDF half-width (k,): ``params.delta`` or ``delta_scale * std(Y_j)``."""
    k = Y.shape[1]
    if params.delta is not None:
        values = np.atleast_1d(np.asarray(params.delta, dtype=float))
        if values.size not in (1, k):
            raise ParameterError(f"TreeParams.delta has {values.size} values for {k} outputs")
        return np.broadcast_to(values, (k,)).copy()
    std = Y.std(axis=0)
    return params.delta_scale * np.where(std > 0, std, 1.0)


CRITERIA: dict[str, type[Criterion]] = {
    c.name: c for c in (SSE, R2, LinearSSE, LogCDF, Gini, Entropy)
}
