"""Walking rows down a fitted tree: the hot loop of every prediction.

A reward tree is queried once per environment step for all lockstep learners
(a few rows, depth 20).  Vectorised numpy pays its per-call overhead at every
level (about 90 us for 20 rows at depth 20); this compiled walk costs about
2.4 us (``bench/learn.py`` prints both).  numba earns its place here (>= 3x over numpy).

:func:`predict_split` is the whole prediction of a tree in one compiled call, for the
hot loops (a reward query per environment step): rows given as two blocks ``[S | A]``
(states and actions, not joined), the finiteness check, the walk, and a linear leaf's
value (one output, at most 4 inputs) in numpy's einsum order.  Against the best numpy
version (``np.column_stack`` + the finiteness check + the walk + ``LinearLeaf.predict``'s
gather and einsum: ``bench/learn.py`` prints both as "reward query"), 20 rows on the
depth-16 CT-CSIRL tree: 7.9 us against 51 us (x6.5), 13.5 against 74 on a busier machine
(x5.4); the compiled walk alone was 5-12 us of the numpy version's time.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from armrl.trees.threads import over_rows

MAX_EINSUM_INPUTS = 4
"""Linear leaves with at most this many inputs get their value compiled (see
:func:`_einsum_dot`); wider ones go through numpy's einsum."""


# The walk branches once per level on one assignment of ``node`` (x < t: children_lt,
# x == t: children_eq, else, NaN included: children_gt).  Written with a helper that
# returns the child (from three branches, or as one conditional expression), the same
# walk was 5x slower: 8.3 us against 1.65 for 20 rows of a random depth-7 tree, timed
# side by side in a compiled loop; on bench/learn.py's depth-16 CT-CSIRL tree a reward
# query of 20 rows went from 15.1 us to 2.5 us.


@numba.njit(cache=True, nogil=True)
def _walk_rows(feature, threshold, lt, eq, gt, S, A, start, out):  # pragma: no cover
    """``out`` = the leaf of each row of ``[S | A]``, from the nodes ``start`` (empty:
    the root)."""
    ds = S.shape[1]
    for i in range(S.shape[0]):
        node = start[i] if len(start) else 0
        while feature[node] >= 0:
            f, t = feature[node], threshold[node]
            x = S[i, f] if f < ds else A[i, f - ds]
            if x < t:
                node = lt[node]
            elif x == t:
                node = eq[node]
            else:
                node = gt[node]
        out[i] = node


@numba.njit(cache=True, nogil=True)
def _walk(feature, threshold, lt, eq, gt, X, start, out):  # pragma: no cover - compiled
    _walk_rows(feature, threshold, lt, eq, gt, X, X[:, :0], start, out)
    return out


def walk(feature: np.ndarray, threshold: np.ndarray, children_lt: np.ndarray,
         children_eq: np.ndarray, children_gt: np.ndarray, X: np.ndarray,
         nodes: np.ndarray | None = None) -> np.ndarray:
    """Leaf reached by each row of ``X`` (n, d) from ``nodes`` (default the root): x < t goes
    to ``children_lt``, x == t to ``children_eq``, x > t (and NaN) to ``children_gt``."""
    start = np.zeros(len(X), dtype=np.int64) if nodes is None else np.asarray(nodes, np.int64)
    out = np.empty(len(X), dtype=np.int64)
    return _walk(feature, threshold, children_lt, children_eq, children_gt,
                 np.ascontiguousarray(X, dtype=np.float64), start, out)


@numba.njit(cache=True, nogil=True)
def _first_nonfinite(S, A):  # pragma: no cover - compiled
    """The first row of ``[S | A]`` holding a NaN or an infinity, or -1."""
    for i in range(S.shape[0]):
        for j in range(S.shape[1]):
            if not np.isfinite(S[i, j]):
                return i
        for j in range(A.shape[1]):
            if not np.isfinite(A[i, j]):
                return i
    return -1


@numba.njit(cache=True, nogil=True)
def _walk_split(feature, threshold, lt, eq, gt, S, A, nodes):  # pragma: no cover
    """``nodes`` = the leaf of each row of ``[S | A]`` (as :func:`_walk`); returns -1, or
    (nothing written) the first row that is not finite."""
    bad = _first_nonfinite(S, A)
    if bad >= 0:
        return bad
    _walk_rows(feature, threshold, lt, eq, gt, S, A, np.empty(0, np.int64), nodes)
    return -1


@numba.njit(cache=True, nogil=True)
def _linear_at(S, A, nodes, coef, intercept, out):  # pragma: no cover - compiled
    """``out`` = ``LinearLeaf.predict`` of the rows of ``[S | A]`` at the leaves ``nodes``,
    one output, d <= 4 inputs, bit for bit: einsum ("nd,ndk->nk") sums the d products
    of a row in SIMD lanes, zero padded, as (p0 + p2) + (p1 + p3) on x86's 2, 4 or 8
    lanes alike, adds that to its zero-filled output, and the intercept is added after
    (:func:`einsum_order_holds` checks the order once against this numpy)."""
    ds = S.shape[1]
    d = ds + A.shape[1]
    for i in range(S.shape[0]):
        node = nodes[i]
        p0 = p1 = p2 = p3 = 0.0
        for j in range(d):
            p = (S[i, j] if j < ds else A[i, j - ds]) * coef[node, j, 0]
            if j == 0:
                p0 = p
            elif j == 1:
                p1 = p
            elif j == 2:
                p2 = p
            else:
                p3 = p
        if d == 1:
            acc = p0
        elif d == 2:
            acc = p0 + p1
        elif d == 3:
            acc = (p0 + p2) + p1
        else:
            acc = (p0 + p2) + (p1 + p3)
        out[i] = (acc + 0.0) + intercept[node, 0]


@numba.njit(cache=True, nogil=True)
def _predict_linear(feature, threshold, lt, eq, gt, coef, intercept, S, A, out
                    ):  # pragma: no cover - compiled
    """``out`` = one-output linear-leaf predictions at the rows of ``[S | A]``; returns
    -1, or (nothing written) the first row that is not finite."""
    nodes = np.empty(S.shape[0], dtype=np.int64)
    bad = _walk_split(feature, threshold, lt, eq, gt, S, A, nodes)
    if bad < 0:
        _linear_at(S, A, nodes, coef, intercept, out)
    return bad


@functools.cache
def einsum_order_holds(d: int) -> bool:
    """Whether :func:`_einsum_dot` equals ``LinearLeaf.predict`` bit for bit on ``d``
    inputs with this numpy on this machine (checked once per ``d``, on 4096 random rows
    of widely spread magnitudes, in batches of 1, 20 and 4096 rows, coefficients in C and
    Fortran order).  A summation order that differs (another SIMD reduction, fused
    multiply-adds) shows in about one row in five; where it does, predictions keep
    numpy's einsum."""
    from armrl.trees.leaves import LinearLeaf

    if not 1 <= d <= MAX_EINSUM_INPUTS:
        return False
    rng = np.random.default_rng(20240601)
    n = 4096
    X = rng.standard_normal((n, d)) * 10.0 ** rng.integers(-6, 7, (n, d))
    coef = rng.standard_normal((n, d, 1)) * 10.0 ** rng.integers(-6, 7, (n, d, 1))
    intercept = rng.standard_normal((n, 1)) * 10.0 ** rng.integers(-6, 7, (n, 1))
    nodes = rng.permutation(n)
    got = np.empty(n)
    _linear_at(X, X[:, :0], nodes, coef, intercept, got)
    for c in (coef, np.asfortranarray(coef)):
        values = {"coef": c, "intercept": intercept}
        for rows in (slice(0, 1), slice(0, 20), slice(0, n)):
            want = LinearLeaf.predict(values, {}, nodes[rows], X[rows])[:, 0]
            if not np.array_equal(got[rows].view(np.int64), want.view(np.int64)):
                return False
    return True


def predict_split(feature: np.ndarray, threshold: np.ndarray, children_lt: np.ndarray,
                  children_eq: np.ndarray, children_gt: np.ndarray, coef: np.ndarray,
                  intercept: np.ndarray, S: np.ndarray, A: np.ndarray) -> np.ndarray | None:
    """One-output linear-leaf predictions ``(n,)`` at the rows of ``[S | A]`` (float64,
    2-D, as many rows, widths summing to at most 4 inputs: not checked), or None if a row
    is not finite."""
    out = np.empty(len(S))
    if _predict_linear(feature, threshold, children_lt, children_eq, children_gt, coef,
                       intercept, S, A, out) >= 0:
        return None
    return out


def walk_split(feature: np.ndarray, threshold: np.ndarray, children_lt: np.ndarray,
               children_eq: np.ndarray, children_gt: np.ndarray, S: np.ndarray,
               A: np.ndarray) -> np.ndarray | None:
    """The leaf of each row of ``[S | A]`` (float64, 2-D, as many rows: not checked), or
    None if a row is not finite."""
    nodes = np.empty(len(S), dtype=np.int64)
    if _walk_split(feature, threshold, children_lt, children_eq, children_gt, S, A,
                   nodes) >= 0:
        return None
    return nodes


# A forest's mean of constant leaves, one compiled pass per tree over a block of rows.
# Rows walk a tree in RING_SLOTS interleaved slots: each slot moves its row one level, and
# a slot whose row has reached a leaf takes the next row.  The slots' loads do not wait on
# each other, so the processor overlaps them (one row walked alone waits on each level's
# load before the next), and no slot idles while another finishes a deep path.  One node
# is one row of an int32 table (children <, =, >, feature: negative at a leaf) beside its
# threshold.  On bench/trees.py's 50 extra-trees and 165,000 rows (13.7 levels per row and
# tree), timed in one scratch run: 0.48 s, against 0.62 s for rows descending in blocks of
# 16 one level at a time until the block's deepest row arrives (the walk before) and
# 1.05 s for one row after the other; 8 slots beat 4, 16 and 32.  `python bench/trees.py
# --only q-max` prints the forest's predict against scikit-learn's.

RING_SLOTS = 8
"""Rows that walk a tree interleaved in :func:`_forest_sum`."""


@numba.njit(cache=True, nogil=True)
def _forest_sum(threshold, nodes, roots, value, X, out, r0, r1):  # pragma: no cover
    """``out[r0:r1]`` = the sum over trees, in tree order, of each row's leaf value."""
    row = np.empty(RING_SLOTS, np.int64)
    at = np.empty(RING_SLOTS, np.int64)
    for j in range(len(roots)):
        following, live = r0, 0
        for w in range(RING_SLOTS):
            row[w], at[w] = (following, roots[j]) if following < r1 else (-1, 0)
            live += following < r1
            following += following < r1
        while live:
            for w in range(RING_SLOTS):
                r, node = row[w], at[w]
                if r < 0:
                    continue
                f = nodes[node, 3]
                if f >= 0:
                    x, t = X[r, f], threshold[node]
                    at[w] = nodes[node, 2 - (x == t) - 2 * (x < t)]
                    continue
                out[r] = value[node] if j == 0 else out[r] + value[node]
                if following < r1:
                    row[w], at[w] = following, roots[j]
                    following += 1
                else:
                    row[w] = -1
                    live -= 1


def forest_levels(trees) -> tuple | None:
    """The node arrays :func:`forest_sum` walks: all trees' nodes joined, each an int32 row
    (child <, child =, child >, feature: negative at a leaf) with its threshold and value;
    None where the node ids do not fit in int32."""
    sizes = np.array([t.node_count for t in trees])
    offset = np.r_[0, np.cumsum(sizes)[:-1]]
    if sizes.sum() > np.iinfo(np.int32).max:  # node ids past int32: the trees' own predict
        return None
    nodes = np.empty((sizes.sum(), 4), dtype=np.int32)
    for tree, o in zip(trees, offset, strict=True):
        rows = nodes[o:o + tree.node_count]
        for k, key in enumerate(("children_lt", "children_eq", "children_gt")):
            rows[:, k] = np.asarray(getattr(tree, key)) + o  # a leaf's -1 is never read
        rows[:, 3] = tree.feature
    threshold = np.concatenate([t.threshold for t in trees])
    value = np.concatenate([t.node_values["value"][:, 0] for t in trees])
    return threshold, nodes, offset, value


def forest_sum(levels: tuple, X: np.ndarray, n_jobs: int = 1) -> np.ndarray:
    """The sum over trees (in tree order) of each row's leaf value, (n,): ``levels`` from
    :func:`forest_levels`, ``X`` a checked C-contiguous float64 array; the rows are
    shared by ``n_jobs`` threads (the sums do not depend on it)."""
    out = np.empty(len(X))
    over_rows(lambda a, b: _forest_sum(*levels, X, out, a, b), len(X), n_jobs, 256)
    return out
