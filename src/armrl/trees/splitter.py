"""Splitters: which thresholds of one feature are candidates, at every node of a level at once.

The builder keeps, for every feature, the active samples grouped by node
("segments") and sorted by that feature within each node.  A splitter reads
the sorted feature values ``xs`` and returns candidate splits as *cut
positions* in that order: a binary split at cut ``c`` sends positions
``[start, c)`` to the "<" child and ``[c, end)`` to the ">=" child; a ternary
split at value ``v`` has two cuts ``c1 < c2`` around the run of samples equal
to ``v`` (the "=" child).

Threshold semantics (stored in the tree, used for prediction):

* binary: the threshold ``t`` is the midpoint of the two training values
  around the cut (or the random draw); ``x < t`` goes to "<", ``x >= t`` to
  ">" (whose node is also the "=" pointer of the node);
* ternary: ``t = v`` is a training value with at least ``min_samples_leaf``
  samples below, at and above it; ``x < v`` "<", ``x == v`` "=", ``x > v`` ">".

In ternary mode both shapes compete.  A ternary split at the smallest or
largest value of a node would leave "<" or ">" empty: by thesis §2.6.2 the
samples at that extreme value go to the "=" child, and the split coincides,
on the training data, with the binary split next to that value, which is
what is stored (so unseen values beyond the extreme follow the extreme's
child).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from armrl.trees.criteria import SplitContext


@dataclass
class Candidates:
    """Candidate splits of one feature: node (segment) and cut positions, sorted by node."""

    seg: np.ndarray
    cuts: tuple
    thr: np.ndarray | None = None
    """Thresholds, when the splitter draws them (random); else derived from ``xs``."""
    xs: np.ndarray | None = None
    """The sorted feature values the cuts refer to."""

    def __len__(self) -> int:
        return len(self.seg)

    def take(self, keep: np.ndarray) -> Candidates:
        thr = None if self.thr is None else self.thr[keep]
        return Candidates(self.seg[keep], tuple(c[keep] for c in self.cuts), thr, self.xs)

    @property
    def ternary(self) -> bool:
        return len(self.cuts) == 2

    def threshold(self, a: np.ndarray) -> np.ndarray:
        """Thresholds of candidates ``a``: drawn, the "=" value, or the midpoint at the cut."""
        if self.thr is not None:
            return self.thr[a]
        if self.ternary:
            return self.xs[self.cuts[0][a]]
        cut = self.cuts[0][a]
        return midpoint(self.xs[cut - 1], self.xs[cut])


def binary_cuts(
    xs: np.ndarray, seg_start: np.ndarray, seg_of: np.ndarray, ok: np.ndarray, min_leaf: int
) -> Candidates:
    """Every cut between two distinct values of a node, with both sides >= ``min_leaf``."""
    c = np.flatnonzero((xs[1:] > xs[:-1]) & (seg_of[1:] == seg_of[:-1])) + 1
    seg = seg_of[c]
    valid = ok[seg] & (c - seg_start[seg] >= min_leaf) & (seg_start[seg + 1] - c >= min_leaf)
    return Candidates(seg[valid], (c[valid],), xs=xs)


def ternary_cuts(
    xs: np.ndarray, seg_start: np.ndarray, seg_of: np.ndarray, ok: np.ndarray, min_leaf: int
) -> Candidates:
    """Every interior run of equal values of a node, with all three children >= ``min_leaf``."""
    new = np.ones(len(xs), dtype=bool)
    new[1:] = (xs[1:] > xs[:-1]) | (seg_of[1:] != seg_of[:-1])
    first = np.flatnonzero(new)
    after = np.append(first[1:], len(xs))
    seg = seg_of[first]
    start, end = seg_start[seg], seg_start[seg + 1]
    valid = (
        ok[seg]
        & (first - start >= min_leaf)
        & (after - first >= min_leaf)
        & (end - after >= min_leaf)
    )
    return Candidates(seg[valid], (first[valid], after[valid]), xs=xs)


def thin(cands: Candidates, n_seg: int, max_candidates: int) -> tuple[Candidates, np.ndarray]:
    """At most ``max_candidates`` per node, evenly spaced in rank (rank quantiles).

    Returns the kept candidates and their indices in ``cands``.
    """
    counts = np.bincount(cands.seg, minlength=n_seg)
    if len(cands) == 0 or counts.max() <= max_candidates:
        return cands, np.arange(len(cands))
    first = np.cumsum(counts) - counts
    big = counts > max_candidates
    keep = np.ones(len(cands), dtype=bool)
    keep[np.repeat(big, counts)] = False
    k = max_candidates
    j = np.tile(np.arange(k), int(big.sum()))
    m = np.repeat(counts[big], k)
    keep[np.repeat(first[big], k) + ((2 * j + 1) * m) // (2 * k)] = True
    kept = np.flatnonzero(keep)
    return cands.take(kept), kept


def bin_edges(X: np.ndarray, n_edges: int) -> list[np.ndarray]:
    """Global thresholds of ``thresholds="bins"``: per feature, its ``n_edges`` interior
    quantiles on the whole training set (as linear-tree's ``max_bins``, LightGBM's bins)."""
    q = np.linspace(0, 1, n_edges + 2)[1:-1]
    return [np.unique(np.quantile(X[:, f], q)) for f in range(X.shape[1])]


def on_edges(cands: Candidates, edges: np.ndarray) -> Candidates:
    """The binary cuts with a global edge ``q`` between their two values,
    ``xs[c - 1] <= q < xs[c]`` (the partition ``x <= q`` / ``x > q``)."""
    xs, c = cands.xs, cands.cuts[0]
    i = np.minimum(np.searchsorted(edges, xs[c - 1], side="left"), len(edges) - 1)
    return cands.take(np.flatnonzero((edges[i] >= xs[c - 1]) & (edges[i] < xs[c])))


def neighbours(cands: Candidates, kept: np.ndarray, winner: np.ndarray) -> np.ndarray:
    """Indices in ``cands`` strictly between the kept candidates around each winner.

    ``winner`` indexes ``kept`` (one per node, -1: none).  Refining there finds the
    exact best threshold whenever the score is unimodal between those neighbours (for a
    screened ``log_cdf``, among those its screen keeps: ``TreeParams.screen``).
    """
    winner = winner[winner >= 0]
    seg = cands.seg[kept[winner]]
    prev_same = (winner > 0) & (cands.seg[kept[np.maximum(winner - 1, 0)]] == seg)
    last = len(kept) - 1
    next_same = (winner < last) & (cands.seg[kept[np.minimum(winner + 1, last)]] == seg)
    seg_first = np.searchsorted(cands.seg, seg, side="left")
    seg_end = np.searchsorted(cands.seg, seg, side="right")
    lo = np.where(prev_same, kept[np.maximum(winner - 1, 0)] + 1, seg_first)
    hi = np.where(next_same, kept[np.minimum(winner + 1, last)], seg_end)
    lengths = np.maximum(hi - lo, 0)
    idx = np.arange(lengths.sum()) + np.repeat(lo - (np.cumsum(lengths) - lengths), lengths)
    return idx[~np.isin(idx, kept[winner])]


def random_cuts(
    xs: np.ndarray,
    seg_start: np.ndarray,
    seg_of: np.ndarray,
    ok: np.ndarray,
    min_leaf: int,
    u: np.ndarray,
) -> Candidates:
    """One threshold per node drawn uniformly in [min, max) of the node (extra-trees).

    ``u`` (n_seg,) are uniform draws in [0, 1).  The threshold ``t = lo + u (hi - lo)``
    is moved to ``hi`` if rounding puts it at ``lo``, so both sides are non-empty.
    """
    lo = xs[seg_start[:-1]]
    hi = xs[seg_start[1:] - 1]
    thr = draw_threshold(lo, hi, u)
    below = np.add.reduceat((xs < thr[seg_of]).astype(np.intp), seg_start[:-1])
    cut = seg_start[:-1] + below
    seg = np.arange(len(lo))
    valid = ok & (hi > lo) & (cut - seg_start[:-1] >= min_leaf) & (seg_start[1:] - cut >= min_leaf)
    return Candidates(seg[valid], (cut[valid],), thr[valid], xs)


def draw_threshold(lo: np.ndarray, hi: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``lo + u (hi - lo)``, moved to ``hi`` if rounding puts it at ``lo`` (no empty side)."""
    thr = lo + u * (hi - lo)
    return np.where(thr > lo, thr, hi)


def prefix_kids(phi_sorted: np.ndarray, cands: Candidates, seg_start: np.ndarray):
    """Children statistics of candidates from prefix sums along the sorted order, and context."""
    prefix = np.zeros((phi_sorted.shape[0], phi_sorted.shape[1] + 1))
    np.cumsum(phi_sorted, axis=1, out=prefix[:, 1:])
    start, end = seg_start[cands.seg], seg_start[cands.seg + 1]
    cum = [np.take(prefix, e, axis=1) for e in (start, *cands.cuts, end)]
    kids = [b - a for a, b in pairwise(cum)]
    return kids, SplitContext(phi_sorted, start, end, cands.cuts)


def midpoint(below: np.ndarray, above: np.ndarray) -> np.ndarray:
    """Threshold t with ``below < t <= above`` (midpoint, or ``above`` if rounding fails)."""
    t = below / 2 + above / 2
    return np.where((t > below) & (t <= above), t, above)


def segment_best(values: np.ndarray, seg: np.ndarray, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
    """Per node, the largest value and the index of its first occurrence.

    ``seg`` must be non-decreasing.  Nodes without candidates get ``-inf`` and ``-1``;
    NaN scores count as ``-inf``.
    """
    best = np.full(n_seg, -np.inf)
    arg = np.full(n_seg, -1, dtype=np.intp)
    if len(values) == 0:
        return best, arg
    values = np.where(np.isnan(values), -np.inf, values)
    starts = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
    if len(starts) == len(values):  # one candidate per node
        best[seg] = values
        arg[seg] = np.arange(len(values))
        return best, arg
    top = np.maximum.reduceat(values, starts)
    counts = np.diff(np.r_[starts, len(values)])
    index = np.where(values == np.repeat(top, counts), np.arange(len(values)), len(values))
    best[seg[starts]] = top
    arg[seg[starts]] = np.minimum.reduceat(index, starts)
    return best, arg


class BestSplitter:
    """Best-split search over every threshold, a candidate set (rank quantiles per node), or
    global bins (``edges``: binary cuts only where a global edge falls; ternary cuts kept)."""

    sorted = True

    def __init__(
        self, ternary: bool, min_leaf: int, max_candidates: int | None, sample_scored: bool,
        edges: list[np.ndarray] | None = None,
    ) -> None:
        self.ternary = ternary
        self.min_leaf = min_leaf
        self.max_candidates = max_candidates
        self.edges = edges

    @property
    def every_cut(self) -> bool:
        """Every threshold a candidate: the compiled search of an SSE tree
        (:func:`armrl.trees.exact.sse_splits`) gives the same splits."""
        return self.max_candidates is None and self.edges is None

    def splits(self, XT, orders, phi, seg_start, seg_of, ok, u, score):
        """Yield ``(feature, candidates, scores)``; ``orders[f]`` is sorted by feature f.

        ``ok`` (n_seg, d) says which nodes may split on which feature; ``score(kids,
        ctx)`` is the criterion's.
        """
        for f in range(len(XT)):
            if ok[:, f].any():
                edges = None if self.edges is None else self.edges[f]
                for cands, scores in self.feature_splits(
                    XT[f], orders[f], phi, seg_start, seg_of, ok[:, f], score, edges
                ):
                    yield f, cands, scores

    def feature_splits(self, col, order, phi, seg_start, seg_of, ok, score, edges=None) -> list:
        """(candidates, scores) of one feature (``edges``: its global bins, or None).

        With a candidate set, the exact thresholds between the best candidate's two
        neighbours are scored too.
        """
        xs = np.take(col, order)
        m = self.min_leaf
        ties = m == 1 or bool(np.any(xs[m - 1 :] == xs[: 1 - m]))  # a run of m equal values?
        makers = (binary_cuts, ternary_cuts) if self.ternary and ties else (binary_cuts,)
        phi_sorted = None
        out = []
        for make in makers:
            full = make(xs, seg_start, seg_of, ok, m)
            if edges is not None and make is binary_cuts and len(full):
                full = on_edges(full, edges)
            if not len(full):
                continue
            phi_sorted = np.take(phi, order, axis=1) if phi_sorted is None else phi_sorted
            cands, kept = (
                (full, None)
                if self.max_candidates is None
                else thin(full, len(ok), self.max_candidates)
            )
            scores = score(*prefix_kids(phi_sorted, cands, seg_start))
            out.append((cands, scores))
            if kept is not None and len(kept) < len(full):
                extra = full.take(
                    neighbours(full, kept, segment_best(scores, cands.seg, len(ok))[1])
                )
                if len(extra):
                    out.append((extra, score(*prefix_kids(phi_sorted, extra, seg_start))))
        return out


class RandomSplitter:
    """One uniform random binary threshold per node and drawn feature (Geurts et al. 2006).

    With additive criteria no sorting is needed: node minima and maxima and the
    "<" child's statistics are segment reductions over the samples grouped by
    node.  Sample-scored criteria (``log_cdf``) need the children as runs of a
    sorted order, so they use the sorted path.
    """

    def __init__(
        self, ternary: bool, min_leaf: int, max_candidates: int | None, sample_scored: bool,
        edges: list[np.ndarray] | None = None,
    ) -> None:
        self.min_leaf = min_leaf
        self.sorted = sample_scored

    def splits(self, XT, orders, phi, seg_start, seg_of, ok, u, score):
        """Yield ``(feature, candidates, scores)``: one random threshold per node and feature."""
        if self.sorted:
            for f in range(len(XT)):
                xs = np.take(XT[f], orders[f])
                cands = random_cuts(xs, seg_start, seg_of, ok[:, f], self.min_leaf, u[:, f])
                if len(cands):
                    phi_sorted = np.take(phi, orders[f], axis=1)
                    yield f, cands, score(*prefix_kids(phi_sorted, cands, seg_start))
            return
        # All features at once: (d, A) values in node order, "<" sums by segment reductions.
        # Not by differences of a level-wide prefix sum: the "<" parts of centred statistics
        # do not return to 0 at node ends, so such a prefix grows over the level and its
        # rounding swamps a small node's scores (the tie margin, builder.TIE_TOL, is the
        # node's own scale).
        order = orders[0]
        xs = np.take(XT, order, axis=1)
        starts = seg_start[:-1]
        lo, hi = np.minimum.reduceat(xs, starts, axis=1), np.maximum.reduceat(xs, starts, axis=1)
        thr = draw_threshold(lo, hi, u.T)
        phi_g = np.take(phi, order, axis=1)
        below = np.add.reduceat(  # (d, m, n_seg); row 0: count
            (xs < thr[:, seg_of])[:, None, :] * phi_g[None], starts, axis=2)
        total = np.add.reduceat(phi_g, starts, axis=1)
        n_left, n = below[:, 0], total[0]
        m = self.min_leaf
        valid = ok.T & (hi > lo) & (n_left >= m) & (n - n_left >= m)
        for f in range(len(XT)):
            seg = np.flatnonzero(valid[f])
            if len(seg):
                kids = [below[f][:, seg], total[:, seg] - below[f][:, seg]]
                yield f, Candidates(seg, (), thr[f, seg]), score(kids, None)


SPLITTERS = {"best": BestSplitter, "random": RandomSplitter}
