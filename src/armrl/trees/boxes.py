"""Compiled walks of action boxes down Q-trees: the kernels behind Q-MAX (Alg. 5.2, §5.2.1).

:func:`row_pieces` walks one state row down one tree depth first with an
explicit stack of (node, action box) entries: a state split follows one
child, an action split at ``t`` pushes every child whose part of the box is
non-empty ("<" gets ``[lo, t)``, "=" ``{t}``, ">" ``(t, hi]``, a binary
node's ">=" child ``[t, hi]``).  Open and closed ends are tracked per action
dimension.  :func:`tree_pieces` collects the pieces of all rows of one tree.
A forest on one action dimension has its own, lighter walk and the merge of its
trees' pieces (:mod:`~armrl.trees.line`).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, inline="always")
def _tighten(end, closed, t, t_closed, larger):  # pragma: no cover - compiled
    """The tighter of the interval ends (end, closed) and (t, t_closed)."""
    if (t > end) if larger else (t < end):
        return t, t_closed
    if t == end:
        return end, closed and t_closed
    return end, closed


@numba.njit(cache=True, nogil=True)
def row_pieces(feature, threshold, lt, eq, gt, state_col, act_col, root, s, blo, bhi,
               out_node, out_box, pos, stack_node, stack_box, kid_side,
               kid_box):  # pragma: no cover - compiled
    """Write the reachable leaves of state ``s`` from ``root`` at ``out_*[pos:]``; new pos.

    Boxes are (4, n_action) rows: lo, hi, lo closed, hi closed (as floats).  The
    caller guarantees room for one piece per leaf of the tree; ``stack_*`` and ``kid_*``
    are scratch space (:func:`_stack`).
    """
    n_act = len(blo)
    stack_node[0] = root
    for k in range(n_act):
        stack_box[0, 0, k], stack_box[0, 1, k] = blo[k], bhi[k]
        stack_box[0, 2, k], stack_box[0, 3, k] = 1.0, 1.0
    top = 1
    while top > 0:
        top -= 1
        node = stack_node[top]
        f = feature[node]
        if f < 0:
            out_node[pos] = node
            for e in range(4):
                for kk in range(n_act):
                    out_box[pos, e, kk] = stack_box[top, e, kk]
            pos += 1
            continue
        t = threshold[node]
        if state_col[f] >= 0:
            x = s[state_col[f]]
            stack_node[top] = lt[node] if x < t else (eq[node] if x == t else gt[node])
            top += 1
            continue
        k = act_col[f]
        lo, hi = stack_box[top, 0, k], stack_box[top, 1, k]
        lo_c, hi_c = stack_box[top, 2, k] > 0, stack_box[top, 3, k] > 0
        ternary = eq[node] != gt[node]
        # Children ">", "=", "<" go to slots top, top + 1, ... ("<" is walked first, so
        # pieces come out in increasing action order); the parent's box, in slot top, is
        # copied into the higher slots before slot top is overwritten.
        kids = 0
        for side in range(2, -1, -1):
            if side == 1 and not ternary:
                continue
            a, a_c, b, b_c = lo, lo_c, hi, hi_c
            if side == 0:
                b, b_c = _tighten(hi, hi_c, t, False, False)
            elif side == 1:
                a, a_c = _tighten(lo, lo_c, t, True, True)
                b, b_c = _tighten(hi, hi_c, t, True, False)
            else:
                a, a_c = _tighten(lo, lo_c, t, not ternary, True)
            if a < b or (a == b and a_c and b_c):
                kid_side[kids] = side
                kid_box[kids, 0], kid_box[kids, 1] = a, b
                kid_box[kids, 2], kid_box[kids, 3] = 1.0 if a_c else 0.0, 1.0 if b_c else 0.0
                kids += 1
        for c in range(kids - 1, -1, -1):
            slot = top + c
            if c > 0:
                for e in range(4):
                    for kk in range(n_act):
                        stack_box[slot, e, kk] = stack_box[top, e, kk]
            side = kid_side[c]
            stack_node[slot] = lt[node] if side == 0 else (eq[node] if side == 1 else gt[node])
            for e in range(4):
                stack_box[slot, e, k] = kid_box[c, e]
        top += kids
    return pos


def _stack(n_nodes: int, n_act: int) -> tuple[np.ndarray, ...]:
    """Scratch space of :func:`row_pieces` for trees of at most ``n_nodes`` nodes.

    The stack holds distinct nodes of one tree, so ``n_nodes`` entries always suffice
    (sized by the node count, not by the stored depths, which a hand-built tree may get
    wrong: the kernel does not check bounds).
    """
    return (np.empty(n_nodes, dtype=np.int64), np.empty((n_nodes, 4, n_act)),
            np.empty(3, dtype=np.int64), np.empty((3, 4)))


@numba.njit(cache=True, nogil=True)
def _room(node, box, need):  # pragma: no cover - compiled
    """``node`` and ``box`` with room for ``need`` pieces (doubling)."""
    if need <= len(node):
        return node, box
    cap = max(need, 2 * len(node))
    node2, box2 = np.empty(cap, dtype=np.int64), np.empty((cap, 4, box.shape[2]))
    node2[: len(node)], box2[: len(node)] = node, box
    return node2, box2


@numba.njit(cache=True, nogil=True)
def _tree_pieces(feature, threshold, lt, eq, gt, state_col, act_col, S, blo, bhi, n_leaves,
                 *scratch):  # pragma: no cover - compiled
    node, box = np.empty(16, dtype=np.int64), np.empty((16, 4, len(blo)))
    count = np.empty(len(S), dtype=np.int64)
    pos = 0
    for i in range(len(S)):
        node, box = _room(node, box, pos + n_leaves)
        end = row_pieces(feature, threshold, lt, eq, gt, state_col, act_col, 0, S[i], blo, bhi,
                         node, box, pos, *scratch)
        count[i], pos = end - pos, end
    return count, node[:pos], box[:pos]


def tree_pieces(tree, state_col, act_col, S, blo, bhi):
    """(row, node, box) of every leaf reachable from each row of ``S`` within the bounds.

    ``box`` is (P, 4, n_action): lo, hi, lo closed, hi closed; pieces are grouped by row.
    """
    count, node, box = _tree_pieces(
        tree.feature, tree.threshold, tree.children_lt, tree.children_eq, tree.children_gt,
        state_col, act_col, S, blo, bhi, tree.n_leaves, *_stack(tree.node_count, len(blo)))
    return np.repeat(np.arange(len(S)), count), node, box
