"""Compiled growth of constant-leaf trees: extra-trees (the FQI ensemble's trees,
docs/design.md §9.3) and histogram split search (:mod:`~armrl.trees.hist`).

The generic builder (:mod:`~armrl.trees.builder`) grows any criterion with
any splitter in numpy, one depth at a time.  For ``splitter="random"`` with
``criterion="sse"`` the work per level is three passes over the active
samples (node statistics, one random threshold per node and feature with
its "<" child's sums, the partition into children), and numpy's per-call
overhead on the many small nodes of the deep levels dominates.  Here the
whole level loop is compiled (numba draws from the same ``numpy.random.
Generator``, in the generic builder's order, so the stream is the same):
the tree partitions the samples the same way (``tests/trees/test_extra.py``
checks it node for node; only where two features give the same partition
can rounding pick the other one).
``bench/trees.py`` prints the gain (the 3x bar of the house style).  The same level
loop grows a histogram tree: only the per-node split search differs.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.errors import InputDataError
from armrl.trees.hist import feature_codes, hist_splits, node_totals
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
    every feature's "<" child count and centred label sums (and the node's sum of squares,
    the scale of the tie margin: ``builder.TIE_TOL`` states the rule).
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
        n_left[:], left[:] = 0, 0.0
        sst = node_totals(Ys, a, b, means[s], total)
        for p in range(a, b):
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
            margin = tie_tol * max(abs(best), sst) if np.isfinite(best) else 0.0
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


@numba.njit(cache=True, nogil=True)
def _grow(X, Y, rng, min_split, min_leaf, max_depth, max_features, tie_tol,
          n_codes, order):  # pragma: no cover - compiled
    """The level loop: node arrays numbered breadth first, as the generic builder's.

    ``n_codes`` 0: random splits on the features ``X``; else histogram splits
    (:func:`~armrl.trees.hist.hist_splits`), ``X`` the features then their codes.
    ``order``: the rows sorted (stably) by the first feature, the root's row order."""
    n, d = X.shape[0], X.shape[1] // 2 if n_codes else X.shape[1]
    k = Y.shape[1]
    cap = 2 * n  # a binary split needs two samples: at most 2n - 1 nodes
    lt, gt = np.full(cap, -1, dtype=np.int64), np.full(cap, -1, dtype=np.int64)
    feature, threshold = np.full(cap, -2, dtype=np.int64), np.full(cap, np.nan)
    size, depth_of = np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64)
    value = np.empty((cap, k))
    Xs, Ys = X[order], Y[order]  # the active rows, grouped by node
    seg_start = np.array([0, n], dtype=np.int64)
    first, depth = 0, 0
    while True:
        n_seg = len(seg_start) - 1
        lengths = seg_start[1:] - seg_start[:-1]
        values = value[first:first + n_seg]
        pure = np.empty(n_seg, dtype=np.bool_)
        _node_stats(Ys, seg_start, values, pure)
        ok = ~pure & (lengths >= min_split) & (lengths >= 2 * min_leaf) & (depth < max_depth)
        feat, thr = np.full(n_seg, -1, dtype=np.int64), np.full(n_seg, np.nan)
        size_lt = np.zeros(n_seg, dtype=np.int64)
        if ok.any():
            allowed = np.empty((n_seg, d), dtype=np.bool_)
            for s in range(n_seg):
                allowed[s] = ok[s]
            if max_features < d:  # the features with the max_features smallest keys
                keys = rng.random((n_seg, d))
                for s in range(n_seg):
                    rank = np.argsort(np.argsort(keys[s]))
                    allowed[s] &= rank < max_features
            if n_codes:
                hist_splits(Xs, Ys, seg_start, allowed, values, n_codes, min_leaf, tie_tol,
                            feat, thr, size_lt)
            else:
                u = rng.random((n_seg, d))
                _random_splits(Xs, Ys, seg_start, allowed, u, values, min_leaf, tie_tol,
                               feat, thr, size_lt)
        child = first + n_seg
        for s in range(n_seg):
            node = first + s
            size[node], depth_of[node] = lengths[s], depth
            if feat[s] >= 0:
                feature[node], threshold[node] = feat[s], thr[s]
                lt[node], gt[node] = child, child + 1
                child += 2
        if child == first + n_seg:
            return (lt[:child], gt[:child], feature[:child], threshold[:child], size[:child],
                    depth_of[:child], value[:child])
        Xs, Ys, seg_start = _partition(Xs, Ys, seg_start, feat, thr, size_lt)
        first, depth = first + n_seg, depth + 1


def grow_compiled_sse(X: np.ndarray, Y: np.ndarray, params: TreeParams,
                      rng: np.random.Generator, tie_tol: float,
                      codes: np.ndarray | None = None,
                      order: np.ndarray | None = None) -> dict:
    """Node arrays of a constant-leaf tree (:class:`~armrl.trees.Tree` fields) with random
    splits (``splitter="random"``) or histogram splits (``split_search="hist"``); ``rng``
    is drawn from exactly as the generic builder draws.  ``order``: ``X``'s rows sorted
    stably by its first feature (computed here if not given)."""
    big = np.iinfo(np.int64).max
    max_depth = big if params.max_depth is None else params.max_depth
    max_features = big if params.max_features is None else params.max_features
    X = np.ascontiguousarray(X, dtype=np.float64)
    n_codes = 0
    if params.split_search == "hist":
        codes = feature_codes(X, params.max_candidates) if codes is None else codes
        if codes.shape != X.shape:
            raise InputDataError(f"codes must have X's shape {X.shape}, got {codes.shape}")
        X, n_codes = np.ascontiguousarray(np.hstack([X, codes])), int(codes.max()) + 1
    order = np.argsort(X[:, 0], kind="stable") if order is None else order
    if order.shape != (len(X),):
        raise InputDataError(f"order must have one entry per row of X, got {order.shape}")
    lt, gt, feature, threshold, size, depth, value = _grow(
        X, np.ascontiguousarray(Y, dtype=np.float64), rng, params.min_samples_split,
        params.min_samples_leaf, max_depth, max_features, tie_tol, n_codes,
        np.ascontiguousarray(order, dtype=np.int64))
    return {"children_lt": lt, "children_eq": gt.copy(), "children_gt": gt, "feature": feature,
            "threshold": threshold, "n_node_samples": size, "node_depth": depth,
            "node_values": {"value": value}}
