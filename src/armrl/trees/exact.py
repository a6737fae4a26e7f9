"""The exact split search of an SSE tree, compiled (the generic builder's numbers).

The generic builder (:mod:`~armrl.trees.builder`) searches a level's splits feature by
feature in numpy: the feature's values and the centred labels gathered in its sorted
order, a prefix sum over the whole level, every cut between two distinct values of a node
with ``min_samples_leaf`` rows on each side, its SSE reduction from differences of that
prefix, the first best per node, a later feature replacing it only beyond the tie margin
(``builder.TIE_TOL``); then every feature's order regrouped by child with a stable sort.
For ``criterion="sse"`` with every threshold a candidate, binary or ternary (the FQI
trees, the thesis's Q-trees), :func:`sse_splits` does that search in one compiled pass per
feature, with the same sums in the same order: the same scores, thresholds and trees bit
for bit (``tests/trees/test_exact.py`` compares them with the numpy search).  For every
criterion, :func:`route` sends a level's samples to their children and :func:`regroup`
regroups the orders, each in one counting pass.
``python bench/trees.py --only sklearn`` prints the fit against scikit-learn's.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def sse_splits(XT, orders, phi, seg_start, ok, min_leaf, tie_tol, scale, ternary, feat, thr,
               tern):  # pragma: no cover - compiled
    """Per node of a level: the best cut (``feat`` -1: none), its threshold and whether it
    is ternary.

    ``XT`` (d, n) the features; ``orders`` (d, A) the level's samples grouped by node and
    sorted by each feature within a node; ``phi`` (1 + k, n) a sample's count and centred
    labels (``SSE.level``); ``ok`` (nodes, d) which node may split on which feature;
    ``scale`` the nodes' sums of squares (the tie margin's); ``ternary``: the runs of
    equal values are candidates too (after each feature's binary cuts, as the numpy
    search yields them)."""
    d, m = XT.shape[0], phi.shape[0]
    n_seg, A = len(seg_start) - 1, seg_start[-1]
    prefix = np.zeros((m, A + 1))
    best = np.full(n_seg, -np.inf)
    for f in range(d):
        if not ok[:, f].any():
            continue
        order, col = orders[f], XT[f]
        for j in range(m):  # np.cumsum along the level, in the feature's order
            running = 0.0
            for p in range(A):
                running += phi[j, order[p]]
                prefix[j, p + 1] = running
        for s in range(n_seg):
            a, b = seg_start[s], seg_start[s + 1]
            if not ok[s, f]:
                continue
            top, cut = -np.inf, -1
            for c in range(a + min_leaf, b - min_leaf + 1):
                if col[order[c]] > col[order[c - 1]]:
                    score = _sse_reduction(prefix, (a, c, b))
                    if score > top:
                        top, cut = score, c
            if _replaces(top, best, s, tie_tol, scale) and cut >= 0:
                best[s], feat[s], tern[s] = top, f, False
                below, above = col[order[cut - 1]], col[order[cut]]
                t = below / 2 + above / 2
                thr[s] = t if below < t <= above else above
            if not ternary:
                continue
            top, first = -np.inf, -1
            start = a  # the runs of equal values; "<", "=" and ">" each >= min_leaf rows
            while start < b:
                after = start + 1
                while after < b and col[order[after]] == col[order[start]]:
                    after += 1
                if start - a >= min_leaf and after - start >= min_leaf and \
                        b - after >= min_leaf:
                    score = _sse_reduction(prefix, (a, start, after, b))
                    if score > top:
                        top, first = score, start
                start = after
            if _replaces(top, best, s, tie_tol, scale) and first >= 0:
                best[s], feat[s], tern[s] = top, f, True
                thr[s] = col[order[first]]


@numba.njit(cache=True, nogil=True)
def _replaces(top, best, s, tie_tol, scale):  # pragma: no cover - compiled
    """Whether a node's best candidate of one feature and shape, ``top``, replaces its
    best so far (``builder.TIE_TOL``'s margin)."""
    margin = tie_tol * max(abs(best[s]), scale[s]) if np.isfinite(best[s]) else 0.0
    return top > best[s] + margin


@numba.njit(cache=True, nogil=True)
def _sse_reduction(prefix, cuts):  # pragma: no cover - compiled
    """``SSE.score`` of the children between the positions ``cuts`` (the node's start,
    its cuts, its end): per child, its centred sums squared and summed in label order over
    its count, in child order."""
    total = 0.0
    for q in range(len(cuts) - 1):
        lo, hi = cuts[q], cuts[q + 1]
        sq = (prefix[1, hi] - prefix[1, lo]) ** 2
        for j in range(2, prefix.shape[0]):
            sq += (prefix[j, hi] - prefix[j, lo]) ** 2
        total = total + sq / max(prefix[0, hi] - prefix[0, lo], 1.0)
    return total


@numba.njit(cache=True, nogil=True)
def route(XT, samples, seg_start, feat, thr, tern, first_child, n_new):  # pragma: no cover
    """Each sample's child (-1: its node is a leaf), (n,), and the children's offsets
    (n_new + 1,): node ``s``'s children are ``first_child[s]`` + slot 0 ("<" its
    threshold), 1 ("=", ternary) or the last (">", or a binary node's ">=")."""
    new_seg = np.full(XT.shape[1], -1, np.int64)
    counts = np.zeros(n_new + 1, np.int64)
    for s in range(len(seg_start) - 1):
        f = feat[s]
        if f < 0:
            continue
        t = thr[s]
        for p in range(seg_start[s], seg_start[s + 1]):
            x = XT[f, samples[p]]
            g = first_child[s] + (0 if x < t else 1 if tern[s] and x == t else
                                  2 if tern[s] else 1)
            new_seg[samples[p]] = g
            counts[g + 1] += 1
    for g in range(n_new):
        counts[g + 1] += counts[g]
    return new_seg, counts


@numba.njit(cache=True, nogil=True)
def regroup(orders, new_seg, n_new):  # pragma: no cover - compiled
    """Each row of ``orders`` without the samples whose ``new_seg`` is -1, grouped by
    ``new_seg`` (0 .. n_new - 1) and in their order within a group: a stable sort by
    ``new_seg``, by counting."""
    counts = np.zeros(n_new + 1, np.int64)
    for o in orders[0]:
        if new_seg[o] >= 0:
            counts[new_seg[o] + 1] += 1
    for g in range(n_new):
        counts[g + 1] += counts[g]
    out = np.empty((orders.shape[0], counts[n_new]), orders.dtype)
    for r in range(orders.shape[0]):
        place = counts[:n_new].copy()
        for o in orders[r]:
            g = new_seg[o]
            if g >= 0:
                out[r, place[g]] = o
                place[g] += 1
    return out
