"""Walking rows down a fitted tree: the hot loop of every prediction.

A reward tree is queried once per environment step for all lockstep learners
(a few rows, depth 20).  Vectorised numpy pays its per-call overhead at every
level (about 90 us for 20 rows at depth 20); this compiled walk costs about
2.4 us (``bench/learn.py`` prints both).  numba earns its place here (>= 3x over numpy).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _walk(feature, threshold, lt, eq, gt, X, start, out):  # pragma: no cover - compiled
    for i in range(X.shape[0]):
        node = start[i]
        while feature[node] >= 0:
            x = X[i, feature[node]]
            t = threshold[node]
            if x < t:
                node = lt[node]
            elif x == t:
                node = eq[node]
            else:
                node = gt[node]
        out[i] = node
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
