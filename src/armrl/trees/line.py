"""Q-MAX of a forest on one action dimension (Alg. 5.2, §5.2.1, exact): compiled kernels.

With the state fixed, each tree is a step function of the action ``a``; its
steps are the leaves reachable from the state (:func:`_line_pieces`, the walk of
:func:`~armrl.trees.boxes.row_pieces` specialised to one action dimension: a
state split follows one child, an action split every child whose part of the
interval is non-empty).  The forest's mean changes only where some tree goes from
one step to the next, so a sweep over those points, sorted, finds the best cell
(:func:`_best_cell`).

Rows are independent: :func:`forest_cells` splits them over threads (the
kernels release the GIL), and the cells do not depend on the number of threads.
On ``bench/trees.py``'s forest of 50 extra-trees and 15,000 states, this walk took
1.19 s against 1.56 s for the general box walk it replaced, and 0.55 s on two
threads (one run each, in a scratch script that was not kept; the same cells bit for
bit).  ``python bench/trees.py --only q-max`` prints today's Q-MAX time, final predict
included, against scikit-learn's 11-action max.
"""

from __future__ import annotations

import numba
import numpy as np

from armrl.trees.threads import over_rows

TIE_TOL = 1e-12
"""A later cell must beat the best so far by this relative margin (the running level's
rounding differs from the forest's own mean)."""

CHUNK = 256
"""Rows walked through every tree before their pieces are merged: a tree's arrays stay in
cache for a chunk of rows, and the chunk's pieces stay small."""


@numba.njit(cache=True, nogil=True)
def _line_pieces(feature, threshold, lt, eq, gt, state_col, root, s, lo0, hi0, out_node,
                 out_lo, out_open, pos, st_node, st_lo, st_hi, st_lo_c,
                 st_hi_c):  # pragma: no cover - compiled
    """Write the leaves reachable from state ``s`` with an action in ``[lo0, hi0]`` at
    ``out_*[pos:]`` in increasing action order (the leaf, its interval's lower end and
    whether that end is open); returns the new pos.  ``st_*`` is a stack of at least
    the tree's node count (it holds distinct nodes)."""
    st_node[0], st_lo[0], st_hi[0], st_lo_c[0], st_hi_c[0] = root, lo0, hi0, True, True
    top = 1
    while top > 0:
        top -= 1
        node = st_node[top]
        f = feature[node]
        if f < 0:
            out_node[pos], out_lo[pos], out_open[pos] = node, st_lo[top], not st_lo_c[top]
            pos += 1
            continue
        t = threshold[node]
        if state_col[f] >= 0:
            x = s[state_col[f]]
            st_node[top] = lt[node] if x < t else (eq[node] if x == t else gt[node])
            top += 1
            continue
        lo, hi, lo_c, hi_c = st_lo[top], st_hi[top], st_lo_c[top], st_hi_c[top]
        ternary = eq[node] != gt[node]
        # Pushed ">", "=", "<" (the last popped first): ">" gets (t, hi] (a binary node's
        # ">=" child [t, hi]), "=" gets {t}, "<" gets [lo, t); each only if not empty.
        a, a_c = (t, not ternary) if t > lo else (lo, lo_c and not ternary) if t == lo \
            else (lo, lo_c)
        if a < hi or (a == hi and a_c and hi_c):
            st_node[top], st_lo[top], st_hi[top], st_lo_c[top], st_hi_c[top] = \
                gt[node], a, hi, a_c, hi_c
            top += 1
        if ternary and lo <= t <= hi and (t != lo or lo_c) and (t != hi or hi_c):
            st_node[top], st_lo[top], st_hi[top], st_lo_c[top], st_hi_c[top] = \
                eq[node], t, t, True, True
            top += 1
        b, b_c = (t, False) if t <= hi else (hi, hi_c)
        if lo < b or (lo == b and lo_c and b_c):
            st_node[top], st_lo[top], st_hi[top], st_lo_c[top], st_hi_c[top] = \
                lt[node], lo, b, lo_c, b_c
            top += 1
    return pos


@numba.njit(cache=True, nogil=True)
def _best_cell(node, lo_, open_, start, r, value, n_trees, lo, hi, coord, sub, delta,
               out):  # pragma: no cover - compiled
    """Sweep one row's pieces of every tree; ``out`` = (lo, hi) of the best cell.

    One tree's pieces tile the bounds in increasing order: the forest's mean changes only
    where a tree goes from one piece to the next, at the next piece's lower end (x,
    closed): at the point x, or (x, open) just above it.
    """
    m, level = 0, 0.0
    for j in range(n_trees):
        first = start[j, r]
        level += value[node[first]] / n_trees
        for p in range(first + 1, start[j, r + 1]):
            coord[m], sub[m] = lo_[p], open_[p]
            delta[m] = (value[node[p]] - value[node[p - 1]]) / n_trees
            m += 1
    order = np.argsort(coord[:m])
    best, out[0] = level, lo
    out[1] = coord[order[0]] if m else hi
    q = 0
    while q < m:  # groups of equal x: the point x first, then just above it
        x, e = coord[order[q]], q
        while e < m and coord[order[e]] == x:
            e += 1
        after = coord[order[e]] if e < m else hi
        n_above = 0
        for u in range(q, e):
            n_above += sub[order[u]]
        for above in (False, True):
            for u in range(q, e):
                if sub[order[u]] == above:
                    level += delta[order[u]]
            changed = n_above if above else e - q - n_above
            # Ties (up to the rounding of the running sum) keep the smallest action.
            if changed and level > best + TIE_TOL * abs(best):
                best, out[0] = level, x
                out[1] = x if not above and n_above else after
        q = e


@numba.njit(cache=True, nogil=True)
def _grow(node, lo_, open_, pos, need):  # pragma: no cover - compiled
    """The piece arrays with room for ``need`` pieces (doubling), the first ``pos`` kept."""
    if need <= len(node):
        return node, lo_, open_
    cap = max(need, 2 * len(node))
    node2, lo2, open2 = np.empty(cap, np.int64), np.empty(cap), np.empty(cap, np.bool_)
    node2[:pos], lo2[:pos], open2[:pos] = node[:pos], lo_[:pos], open_[:pos]
    return node2, lo2, open2


@numba.njit(cache=True, nogil=True)
def _forest_cells(feature, threshold, lt, eq, gt, value, roots, n_leaves, state_col, S, lo0,
                  hi0, n_nodes, cell, r0, r1):  # pragma: no cover - compiled
    """``cell[r0:r1]`` = the best cell of each of those rows of ``S``, a chunk at a time."""
    n_trees = len(roots)
    stack = (np.empty(n_nodes, np.int64), np.empty(n_nodes), np.empty(n_nodes),
             np.empty(n_nodes, np.bool_), np.empty(n_nodes, np.bool_))
    node, lo_, open_ = np.empty(4096, np.int64), np.empty(4096), np.empty(4096, np.bool_)
    for c0 in range(r0, r1, CHUNK):
        rows = min(CHUNK, r1 - c0)
        start = np.empty((n_trees, rows + 1), dtype=np.int64)
        pos = 0
        for j in range(n_trees):
            for r in range(rows):
                start[j, r] = pos
                node, lo_, open_ = _grow(node, lo_, open_, pos, pos + n_leaves[j])
                pos = _line_pieces(feature, threshold, lt, eq, gt, state_col, roots[j],
                                   S[c0 + r], lo0, hi0, node, lo_, open_, pos, *stack)
            start[j, rows] = pos
        longest = 0
        for r in range(rows):
            longest = max(longest, (start[:, r + 1] - start[:, r]).sum())
        coord, sub, delta = np.empty(longest), np.empty(longest, np.bool_), np.empty(longest)
        for r in range(rows):
            _best_cell(node, lo_, open_, start, r, value, n_trees, lo0, hi0, coord, sub, delta,
                       cell[c0 + r])


def flatten_forest(trees) -> tuple:
    """One set of node arrays for all trees (child ids shifted), with each tree's root,
    leaf count and the largest node count: what :func:`forest_cells` walks."""
    sizes = np.array([t.node_count for t in trees])
    offset = np.r_[0, np.cumsum(sizes)[:-1]]

    def joined(key, shift):
        parts = [getattr(t, key) + (o if shift else 0) for t, o in zip(trees, offset, strict=True)]
        return np.concatenate(parts)

    # Children of leaves are LEAF (-1); shifted, they are never read (a leaf stops the walk).
    arrays = [joined(k, k.startswith("children")) for k in
              ("feature", "threshold", "children_lt", "children_eq", "children_gt")]
    value = np.concatenate([t.node_values["value"][:, 0] for t in trees])
    n_leaves = np.array([t.n_leaves for t in trees])
    return (*arrays, value, offset, n_leaves, int(sizes.max()))


def forest_cells(flat: tuple, state_col: np.ndarray, S: np.ndarray, lo: float, hi: float,
                 n_jobs: int = 1) -> np.ndarray:
    """Per row of ``S``, the cell ``(lo, hi)`` of the action interval ``[lo, hi]`` where the
    forest's mean Q is largest (``lo == hi``: the point; ties: the smallest action), (n, 2).

    ``flat`` is :func:`flatten_forest` of the trees (computed once per forest);
    ``state_col`` maps each feature to its column of ``S`` (-1: the action).  The rows are
    split over ``n_jobs`` threads; the result does not depend on it.
    """
    *arrays, value, offset, n_leaves, n_nodes = flat
    S = np.ascontiguousarray(S, dtype=np.float64)
    cell = np.empty((len(S), 2))

    def part(r0: int, r1: int) -> None:
        _forest_cells(*arrays, value, offset, n_leaves, state_col, S, float(lo), float(hi),
                      n_nodes, cell, r0, r1)

    over_rows(part, len(S), n_jobs, CHUNK)
    return cell
