"""Compiled growth of extra-trees with constant leaves: the FQI ensemble's trees (SPEC 4.5).

The generic builder (:mod:`~armrl.trees.builder`) grows any criterion with
any splitter in numpy, one depth at a time.  For ``splitter="random"`` with
``criterion="sse"`` the work per level is three passes over the active
samples (node statistics, one random threshold per node and feature with
its "<" child's sums, the partition into children), and numpy's per-call
overhead on the many small nodes of the deep levels dominates.  Here each
pass is one numba kernel over all nodes of the level; the level loop, the
random draws and the node arrays stay those of the generic builder, so the
tree partitions the samples the same way (``tests/trees/test_extra.py``
checks it node for node; only where two features give the same partition
can rounding pick the other one).
``bench/trees.py`` prints the gain (the 3x bar of the house style).
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.trees.params import TreeParams


@numba.njit(cache=True, nogil=True)
def _node_stats(Ys, seg_start, values, pure):  # pragma: no cover - compiled
    """Per node: mean label (``values``) and whether all its labels are equal (``pure``)."""
    k = Ys.shape[1]
    for s in range(len(seg_start) - 1):
        a, b = seg_start[s], seg_start[s + 1]
        pure[s] = True
        for j in range(k):
            total, lo, hi = 0.0, np.inf, -np.inf
            for p in range(a, b):
                total += Ys[p, j]
                lo = min(lo, Ys[p, j])
                hi = max(hi, Ys[p, j])
            mean = total / (b - a)
            centred = 0.0
            for p in range(a, b):
                centred += Ys[p, j] - mean
            values[s, j] = mean + centred / (b - a)
            if lo != hi:
                pure[s] = False


@numba.njit(cache=True, nogil=True)
def _random_splits(Xs, Ys, seg_start, allowed, u, means, min_leaf, tie_tol,
                   feat, thr, size_lt):  # pragma: no cover - compiled
    """Per node: the best of one uniform threshold per allowed feature (SSE reduction),
    and the size of its "<" child.

    Two passes over a node's rows: the feature ranges (hence the thresholds), then
    every feature's "<" child count and centred label sums.
    """
    d, k = Xs.shape[1], Ys.shape[1]
    lo, hi, t = np.empty(d), np.empty(d), np.empty(d)
    n_left = np.empty(d, dtype=np.int64)
    left, total = np.empty((d, k)), np.empty(k)
    for s in range(len(seg_start) - 1):
        a, b = seg_start[s], seg_start[s + 1]
        if not allowed[s].any():
            continue
        lo[:], hi[:] = np.inf, -np.inf
        for p in range(a, b):
            for f in range(d):
                lo[f] = min(lo[f], Xs[p, f])
                hi[f] = max(hi[f], Xs[p, f])
        for f in range(d):
            t[f] = lo[f] + u[s, f] * (hi[f] - lo[f])
            if not t[f] > lo[f]:
                t[f] = hi[f]
        n_left[:], left[:], total[:] = 0, 0.0, 0.0
        for p in range(a, b):
            for j in range(k):
                total[j] += Ys[p, j] - means[s, j]
            for f in range(d):
                if Xs[p, f] < t[f]:
                    n_left[f] += 1
                    for j in range(k):
                        left[f, j] += Ys[p, j] - means[s, j]
        n, best = b - a, -np.inf
        for f in range(d):
            if not (allowed[s, f] and hi[f] > lo[f]):
                continue
            if n_left[f] < min_leaf or n - n_left[f] < min_leaf:
                continue
            score, n_ge = 0.0, n - n_left[f]
            for j in range(k):
                score += left[f, j] ** 2 / n_left[f] + (total[j] - left[f, j]) ** 2 / n_ge
            margin = tie_tol * abs(best) if np.isfinite(best) else 0.0
            if score > best + margin:
                best = score
                feat[s] = f
                thr[s] = t[f]
                size_lt[s] = n_left[f]


@numba.njit(cache=True, nogil=True)
def _partition(Xs, Ys, seg_start, feat, thr, size_lt):  # pragma: no cover - compiled
    """Rows of split nodes regrouped by child ("<" then ">="), order kept within a child."""
    n_split = (feat >= 0).sum()
    starts = np.zeros(2 * n_split + 1, dtype=np.int64)
    c = 0
    for s in range(len(seg_start) - 1):
        if feat[s] >= 0:
            starts[c + 1] = starts[c] + size_lt[s]
            starts[c + 2] = starts[c] + seg_start[s + 1] - seg_start[s]
            c += 2
    X_out, Y_out = np.empty((starts[c], Xs.shape[1])), np.empty((starts[c], Ys.shape[1]))
    c = 0
    for s in range(len(seg_start) - 1):
        f = feat[s]
        if f < 0:
            continue
        lt, ge = starts[c], starts[c + 1]
        for p in range(seg_start[s], seg_start[s + 1]):
            if Xs[p, f] < thr[s]:
                m, lt = lt, lt + 1
            else:
                m, ge = ge, ge + 1
            for j in range(Xs.shape[1]):
                X_out[m, j] = Xs[p, j]
            for j in range(Ys.shape[1]):
                Y_out[m, j] = Ys[p, j]
        c += 2
    return X_out, Y_out, starts


def grow_extra_sse(X: np.ndarray, Y: np.ndarray, params: TreeParams, rng: np.random.Generator,
                   tie_tol: float, emit) -> None:
    """Grow a random-splitter constant-leaf tree level by level.

    ``emit(feat, thr, lengths, depth, values)`` receives each level's nodes (the
    builder turns them into node arrays); random draws are the generic builder's.
    """
    n, d = X.shape
    max_depth = np.inf if params.max_depth is None else params.max_depth
    draw_features = params.max_features is not None and params.max_features < d
    order = np.argsort(X[:, 0], kind="stable")
    Xs, Ys = X[order], Y[order]  # the active rows, grouped by node
    seg_start = np.array([0, n], dtype=np.int64)
    depth = 0
    while True:
        n_seg = len(seg_start) - 1
        lengths = np.diff(seg_start)
        values = np.empty((n_seg, Y.shape[1]))
        pure = np.empty(n_seg, dtype=bool)
        _node_stats(Ys, seg_start, values, pure)
        ok = (~pure & (lengths >= params.min_samples_split)
              & (lengths >= 2 * params.min_samples_leaf) & (depth < max_depth))
        feat = np.full(n_seg, -1, dtype=np.intp)
        thr = np.full(n_seg, np.nan)
        size_lt = np.zeros(n_seg, dtype=np.int64)
        if ok.any():
            allowed = np.repeat(ok[:, None], d, axis=1)
            if draw_features:
                keys = rng.random((n_seg, d))
                allowed &= np.argsort(np.argsort(keys, axis=1), axis=1) < params.max_features
            u = rng.random((n_seg, d))
            _random_splits(Xs, Ys, seg_start, allowed, u, values,
                           params.min_samples_leaf, tie_tol, feat, thr, size_lt)
        emit(feat, thr, lengths, depth, values)
        if not (feat >= 0).any():
            return
        Xs, Ys, seg_start = _partition(Xs, Ys, seg_start, feat, thr, size_lt)
        depth += 1
