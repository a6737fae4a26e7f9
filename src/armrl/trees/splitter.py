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

import numpy as np


@dataclass
class Candidates:
    """Candidate splits of one feature: node (segment) and cut positions, sorted by node."""

    seg: np.ndarray
    cuts: tuple
    thr: np.ndarray | None = None
    """Thresholds, when the splitter draws them (random); else derived from ``xs``."""

    def __len__(self) -> int:
        return len(self.seg)

    def take(self, keep: np.ndarray) -> Candidates:
        thr = None if self.thr is None else self.thr[keep]
        return Candidates(self.seg[keep], tuple(c[keep] for c in self.cuts), thr)


def binary_cuts(
    xs: np.ndarray, seg_start: np.ndarray, seg_of: np.ndarray, ok: np.ndarray, min_leaf: int
) -> Candidates:
    """Every cut between two distinct values of a node, with both sides >= ``min_leaf``."""
    c = np.flatnonzero((xs[1:] > xs[:-1]) & (seg_of[1:] == seg_of[:-1])) + 1
    seg = seg_of[c]
    valid = ok[seg] & (c - seg_start[seg] >= min_leaf) & (seg_start[seg + 1] - c >= min_leaf)
    return Candidates(seg[valid], (c[valid],))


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
    return Candidates(seg[valid], (first[valid], after[valid]))


def thin(cands: Candidates, n_seg: int, max_candidates: int) -> Candidates:
    """At most ``max_candidates`` per node, evenly spaced in rank (rank quantiles)."""
    counts = np.bincount(cands.seg, minlength=n_seg)
    if len(cands) == 0 or counts.max() <= max_candidates:
        return cands
    first = np.cumsum(counts) - counts
    big = counts > max_candidates
    keep = np.ones(len(cands), dtype=bool)
    keep[np.repeat(big, counts)] = False
    k = max_candidates
    j = np.tile(np.arange(k), int(big.sum()))
    m = np.repeat(counts[big], k)
    picked = np.repeat(first[big], k) + ((2 * j + 1) * m) // (2 * k)
    keep[picked] = True
    return cands.take(keep)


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
    thr = lo + u * (hi - lo)
    thr = np.where(thr > lo, thr, hi)
    below = np.add.reduceat((xs < thr[seg_of]).astype(np.intp), seg_start[:-1])
    cut = seg_start[:-1] + below
    seg = np.arange(len(lo))
    valid = (
        ok
        & (hi > lo)
        & (cut - seg_start[:-1] >= min_leaf)
        & (seg_start[1:] - cut >= min_leaf)
    )
    return Candidates(seg[valid], (cut[valid],), thr[valid])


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
    top = np.maximum.reduceat(values, starts)
    counts = np.diff(np.r_[starts, len(values)])
    index = np.where(values == np.repeat(top, counts), np.arange(len(values)), len(values))
    best[seg[starts]] = top
    arg[seg[starts]] = np.minimum.reduceat(index, starts)
    return best, arg


class BestSplitter:
    """Exact (every threshold) or candidate-set (rank quantiles) best-split search."""

    def __init__(self, ternary: bool, min_leaf: int, max_candidates: int | None) -> None:
        self.ternary = ternary
        self.min_leaf = min_leaf
        self.max_candidates = max_candidates

    def candidates(self, xs, seg_start, seg_of, ok, u) -> list[Candidates]:
        """Binary (and in ternary mode, ternary) candidates of one feature."""
        makers = (binary_cuts, ternary_cuts) if self.ternary else (binary_cuts,)
        found = [make(xs, seg_start, seg_of, ok, self.min_leaf) for make in makers]
        if self.max_candidates is not None:
            found = [thin(c, len(ok), self.max_candidates) for c in found]
        return found


class RandomSplitter:
    """One uniform random binary threshold per node and drawn feature (Geurts et al. 2006)."""

    ternary = False

    def __init__(self, ternary: bool, min_leaf: int, max_candidates: int | None) -> None:
        self.min_leaf = min_leaf

    def candidates(self, xs, seg_start, seg_of, ok, u) -> list[Candidates]:
        return [random_cuts(xs, seg_start, seg_of, ok, self.min_leaf, u)]


SPLITTERS = {"best": BestSplitter, "random": RandomSplitter}
