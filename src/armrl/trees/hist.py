"""Histogram split search for constant-leaf (SSE) trees (``split_search="hist"``).

Every feature is quantised once, before growth, at its ``max_candidates`` global
quantiles (:func:`~armrl.trees.splitter.bin_edges`, the edges of ``thresholds="bins"``:
at most 256 bins, as LightGBM and scikit-learn's HistGradientBoosting bin).  A node's
split search then sums its rows' centred labels per (feature, bin) in one pass and
scores the cut after every non-empty bin from running sums of those bins, instead of
prefix sums over rows sorted per feature: no sort at any level and no regrouping of
the per-feature orders (the thesis's §4.5.4 question, fewer candidates for a
continuous label).

The candidates are those of ``thresholds="bins"``: a binary cut of the node between
two of its values with a global edge between them; the stored threshold is the
midpoint of the node's two training values around the cut, as the exact builder
stores it.  So the tree is, up to the order of the sums (which can break a tie
between two equally good splits the other way), the exact builder's tree with
``thresholds="bins"`` (``tests/trees/test_hist.py`` checks it node for node).
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.trees.splitter import bin_edges


def feature_codes(X: np.ndarray, max_edges: int) -> np.ndarray:
    """``(n, d)`` bin codes (as float64) of ``X``: code ``i`` holds ``e[i-1] < x <= e[i]``
    for the feature's edges ``e`` (:func:`bin_edges`), so a cut after code ``c`` is the
    partition ``x <= e[c]`` / ``x > e[c]``; at most ``max_edges + 1`` codes a feature."""
    edges = bin_edges(X, max_edges)
    return np.column_stack([np.searchsorted(e, X[:, f], side="left")
                            for f, e in enumerate(edges)]).astype(np.float64)


@numba.njit(cache=True, nogil=True)
def hist_splits(XC, Ys, seg_start, allowed, means, n_codes, min_leaf, tie_tol,
                feat, thr, size_lt):  # pragma: no cover - compiled
    """Per node: the best binary cut between two of its bins (SSE reduction), its
    threshold and the size of its "<" child.

    ``XC`` (rows, 2 d) holds the features then their codes (:func:`feature_codes`).  One
    pass over a node's rows fills its per-(feature, code) counts and centred label sums
    (and the node's sum of squares, the tie margin's scale: ``builder.TIE_TOL``); each
    feature's cuts are scored in code order, the first best kept, a later feature
    replacing it only beyond the margin; a pass over the chosen feature then gives the
    node's values around the cut.
    """
    d, k = XC.shape[1] // 2, Ys.shape[1]
    count = np.zeros((d, n_codes), dtype=np.int64)
    sums = np.zeros((d, n_codes, k))
    lo, hi = np.empty(d, dtype=np.int64), np.empty(d, dtype=np.int64)
    total, left = np.empty(k), np.empty(k)
    for s in range(len(seg_start) - 1):
        a, b = seg_start[s], seg_start[s + 1]
        if not allowed[s].any():
            continue
        count[:], sums[:] = 0, 0.0
        lo[:], hi[:] = n_codes, -1
        sst = node_totals(Ys, a, b, means[s], total)
        for p in range(a, b):
            for f in range(d):
                c = int(XC[p, d + f])
                count[f, c] += 1
                lo[f], hi[f] = min(lo[f], c), max(hi[f], c)
                for j in range(k):
                    sums[f, c, j] += Ys[p, j] - means[s, j]
        n, best = b - a, -np.inf
        for f in range(d):
            if not allowed[s, f]:
                continue
            n_left, f_best, f_cut, f_size = 0, -np.inf, -1, 0
            left[:] = 0.0
            for c in range(lo[f], hi[f]):  # the cut after code c (hi: nothing to its right)
                if count[f, c] == 0:
                    continue
                n_left += count[f, c]
                for j in range(k):
                    left[j] += sums[f, c, j]
                if n_left < min_leaf:
                    continue
                if n - n_left < min_leaf:
                    break
                score = 0.0
                for j in range(k):
                    score += left[j] ** 2 / n_left + (total[j] - left[j]) ** 2 / (n - n_left)
                if score > f_best:
                    f_best, f_cut, f_size = score, c, n_left
            margin = tie_tol * max(abs(best), sst) if np.isfinite(best) else 0.0
            if f_cut >= 0 and f_best > best + margin:
                best, feat[s], size_lt[s], thr[s] = f_best, f, f_size, f_cut
        if feat[s] >= 0:
            thr[s] = _threshold(XC, a, b, feat[s], int(thr[s]))


@numba.njit(cache=True, nogil=True)
def node_totals(Ys, a, b, mean, total):  # pragma: no cover - compiled
    """``total`` = the sums of rows ``a:b``'s labels centred at ``mean``; returns their
    sum of squares (the scale of the tie margin, ``builder.TIE_TOL``)."""
    total[:] = 0.0
    sst = 0.0
    for p in range(a, b):
        for j in range(Ys.shape[1]):
            total[j] += Ys[p, j] - mean[j]
            sst += (Ys[p, j] - mean[j]) ** 2
    return sst


@numba.njit(cache=True, nogil=True)
def _threshold(XC, a, b, f, cut):  # pragma: no cover - compiled
    """The midpoint of a node's largest value at codes <= ``cut`` and its smallest above
    (``splitter.midpoint``: ``above`` where rounding puts the midpoint outside)."""
    d = XC.shape[1] // 2
    below, above = -np.inf, np.inf
    for p in range(a, b):
        if XC[p, d + f] <= cut:
            below = max(below, XC[p, f])
        else:
            above = min(above, XC[p, f])
    t = below / 2 + above / 2
    return t if below < t <= above else above
