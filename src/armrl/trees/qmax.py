"""Q-MAX (Alg. 5.2) and argmax over actions with action-interval bookkeeping (§5.2.1).

With the state fixed, a constant-leaf tree is a piecewise-constant function of
the action.  :func:`reachable_leaves` walks each row of ``S`` down the tree
(compiled, :mod:`~armrl.trees.boxes`), keeping the action box of the path: a
state split follows one child, an action split at ``t`` every child whose
part of the box is non-empty -- "<" gets ``[lo, t)``, "=" gets ``{t}``, ">"
gets ``(t, hi]`` (a binary node's ">=" child gets ``[t, hi]``).  Open and
closed ends are tracked per action dimension, so a box is empty exactly when
it contains no action.

A forest's Q is the average of its trees; for one action dimension its
maximum is exact (over several, :func:`coordinate_ascent` repeats that exact
search along one dimension at a time): one tree's boxes tile the bounds, so the forest's mean
changes only where some tree goes from one box to the next; a sweep over
those points, sorted, finds the best elementary cell, and the forest itself
is evaluated again at the chosen action.  (A forest of 50 extra-trees on
15000 states took about 3 s, against 22 s for the numpy frontier walk this
replaced, measured once when it was replaced; ``bench/trees.py`` prints it
beside Ernst's max over 11 actions.)

Ties go to the smallest action.  The chosen action is the midpoint of the
best box (``rule="midpoint"``) or uniform in it (``rule="uniform"``); a point
box gives its point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.errors import InputDataError, ParameterError
from armrl.trees.boxes import tree_pieces
from armrl.trees.line import forest_cells
from armrl.trees.tree import Tree

RULES = ("midpoint", "uniform")


@dataclass
class Pieces:
    """Reachable leaves: one row per (row of S, leaf), with the leaf's action box."""

    row: np.ndarray
    node: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    lo_closed: np.ndarray
    hi_closed: np.ndarray

    def take(self, keep: np.ndarray) -> Pieces:
        return Pieces(*(getattr(self, k)[keep] for k in self.__dataclass_fields__))


def _roles_map(tree: Tree) -> tuple[np.ndarray, np.ndarray]:
    """Per feature: its column in S (or -1) and its action dimension (or -1)."""
    state_col = np.full(tree.n_features, -1)
    act_col = np.full(tree.n_features, -1)
    state_col[tree.state_features] = np.arange(len(tree.state_features))
    act_col[tree.action_features] = np.arange(len(tree.action_features))
    return state_col, act_col


def _check_states(tree: Tree, S: np.ndarray) -> np.ndarray:
    S = np.asarray(S, dtype=float)
    n_state = len(tree.state_features)
    if S.ndim == 1 and n_state == 1:
        S = S[:, None]
    if S.ndim != 2 or S.shape[1] != n_state:
        raise InputDataError(
            f"S must have shape (n, {n_state}) (the state features), got {S.shape}"
        )
    if not np.isfinite(S).all():
        raise InputDataError(f"S row {int(np.flatnonzero(~np.isfinite(S).all(1))[0])}: non-finite")
    return S


def _check_bounds(bounds, n_act: int, required: bool) -> tuple[np.ndarray, np.ndarray]:
    if bounds is None:
        if required:
            raise ParameterError("bounds are required: one (low, high) pair per action feature")
        return np.full(n_act, -np.inf), np.full(n_act, np.inf)
    b = np.asarray(bounds, dtype=float).reshape(-1, 2)
    if b.shape[0] != n_act or not np.all(b[:, 0] <= b[:, 1]) or np.isnan(b).any():
        raise ParameterError(
            f"bounds must be {n_act} (low, high) pair(s) with low <= high, got {bounds!r}"
        )
    if required and not np.isfinite(b).all():
        raise ParameterError("bounds must be finite to choose an action")
    return b[:, 0], b[:, 1]


def _check_q_tree(tree: Tree) -> None:
    if tree.leaf_kind != "constant" or tree.n_outputs != 1:
        raise ParameterError("q_max / argmax_action need a single-output constant-leaf (sse) tree")


def reachable_leaves(tree: Tree, S: np.ndarray, bounds=None) -> Pieces:
    """Every leaf reachable from each state row with some action in ``bounds`` (§5.2.1).

    Parameters
    ----------
    tree : a fitted tree with feature roles.
    S : (n, n_state) state features, in the order they have among the tree's features.
    bounds : (n_action, 2) action bounds, closed; ``None``: unbounded.
    """
    S = _check_states(tree, S)
    blo, bhi = _check_bounds(bounds, len(tree.action_features), required=False)
    row, node, box = tree_pieces(tree, *_roles_map(tree), S, blo, bhi)
    return Pieces(row, node, box[:, 0], box[:, 1], box[:, 2] > 0, box[:, 3] > 0)


def _leaf_values(tree: Tree, pieces: Pieces) -> np.ndarray:
    return tree.node_values["value"][pieces.node, 0]


def choose_action(lo, hi, lo_closed, hi_closed, rule: str, rng) -> np.ndarray:
    """An action inside each box: midpoint or uniform; a point box gives its point."""
    if rule not in RULES:
        raise ParameterError(f"rule must be one of {RULES}, got {rule!r}")
    mid = lo / 2 + hi / 2
    if rule == "midpoint":
        return mid
    a = lo + np.random.default_rng(rng).random(lo.shape) * (hi - lo)
    outside = ((a == lo) & ~lo_closed) | ((a == hi) & ~hi_closed) | (a < lo) | (a > hi)
    return np.where(outside, mid, a)


def _best_piece(pieces: Pieces, values: np.ndarray) -> np.ndarray:
    """Index of the best piece per row (ties: smallest action)."""
    order = np.lexsort((~pieces.lo_closed[:, 0], pieces.lo[:, 0], -values, pieces.row))
    row = pieces.row[order]
    return order[np.r_[True, row[1:] != row[:-1]][: len(row)]]


def q_max(model, S: np.ndarray, bounds=None, *, n_jobs: int = 1) -> np.ndarray:
    """max over actions of Q(s, a) for each state row (Alg. 5.2), (n,).

    ``model`` is a constant-leaf :class:`Tree` or a :class:`~armrl.trees.Forest`;
    ``bounds`` (n_action, 2) restricts the actions (closed interval), ``None``: all (a
    forest over several action dimensions needs finite bounds: its search starts at their
    centre, :func:`coordinate_ascent`); ``n_jobs`` threads share a forest's rows (the
    result does not depend on it).
    """
    if not isinstance(model, Tree):
        return _forest_best(model, S, bounds, "midpoint", None, n_jobs=n_jobs)[0]
    _check_q_tree(model)
    S = _check_states(model, S)
    pieces = reachable_leaves(model, S, bounds)
    out = np.full(len(S), -np.inf)
    np.maximum.at(out, pieces.row, _leaf_values(model, pieces))
    return out


def argmax_action(model, S: np.ndarray, bounds, rule: str = "midpoint", rng=None) -> np.ndarray:
    """argmax over actions of Q(s, a) for each state row (§5.2.1), (n, n_action).

    Parameters
    ----------
    model : constant-leaf :class:`Tree` or :class:`~armrl.trees.Forest`.
    S : (n, n_state) states.
    bounds : (n_action, 2) finite action bounds.
    rule : ``"midpoint"`` of the best action interval or ``"uniform"`` in it (not for a
        forest over several action dimensions: each dimension's midpoint).
    rng : generator or seed for ``"uniform"``.
    """
    return max_and_argmax(model, S, bounds, rule, rng)[1]


def max_and_argmax(model, S: np.ndarray, bounds, rule: str = "midpoint", rng=None, *,
                   n_jobs: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Q-MAX (Alg. 5.2) and the greedy action (§5.2.1) of each state row from one walk,
    ``(n,)`` and ``(n, n_action)``; arguments as for :func:`argmax_action`, and
    ``n_jobs`` as for :func:`q_max`."""
    if not isinstance(model, Tree):
        return _forest_best(model, S, bounds, rule, rng, required=True, n_jobs=n_jobs)
    _check_q_tree(model)
    if len(model.action_features) == 0:
        raise ParameterError("argmax_action needs a tree with at least one action feature")
    _check_bounds(bounds, len(model.action_features), required=True)
    pieces = reachable_leaves(model, S, bounds)
    values = _leaf_values(model, pieces)
    pick = _best_piece(pieces, values)
    best = pieces.take(pick)
    return values[pick], choose_action(best.lo, best.hi, best.lo_closed, best.hi_closed, rule,
                                       rng)


def join_features(tree: Tree, S: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Feature rows (n, d) from state rows S (n, n_state) and action rows A (n, n_action)."""
    X = np.empty((len(S), tree.n_features))
    X[:, tree.state_features] = S
    X[:, tree.action_features] = A
    return X


def _forest_best(forest, S, bounds, rule, rng, required: bool = False, n_jobs: int = 1):
    """Max and argmax of a forest's mean: exact over one action dimension (merged sweep),
    by :func:`coordinate_ascent` over several."""
    trees = forest.trees
    for tree in trees:
        _check_q_tree(tree)
    if any(t.feature_roles != trees[0].feature_roles for t in trees):
        raise ParameterError("the trees of a forest must share their feature roles")
    S = _check_states(trees[0], S)
    n_act = len(trees[0].action_features)
    if n_act == 0:
        raise ParameterError("forest q_max / argmax_action need at least one action feature")
    if n_act > 1:
        if rule != "midpoint":
            raise ParameterError(f"rule {rule!r}: a forest over {n_act} action dimensions "
                                 "chooses the midpoint of each dimension's best interval")
        blo, bhi = _check_bounds(bounds, n_act, required=True)
        action = coordinate_ascent(forest, S, blo, bhi, n_jobs)
        return forest.predict(join_features(trees[0], S, action), n_jobs), action
    blo, bhi = _check_bounds(bounds, 1, required=required)
    cell = forest_cells(forest.flat, _roles_map(trees[0])[0], S, blo[0], bhi[0], n_jobs)
    lo, hi = cell[:, 0], cell[:, 1]
    gap = hi > lo
    with np.errstate(invalid="ignore"):  # unbounded cells: a finite stand-in end
        lo_f = np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi - 1 - np.abs(hi), 0.0))
        hi_f = np.where(np.isfinite(hi), hi, lo_f + 1 + np.abs(lo_f))
    open_ = np.zeros(len(S), dtype=bool)
    action = np.where(gap, choose_action(lo_f, hi_f, open_, open_, rule, rng), lo)[:, None]
    return forest.predict(join_features(trees[0], S, action), n_jobs), action


MAX_SWEEPS = 10
"""Sweeps over the action dimensions of :func:`coordinate_ascent` at most (a row whose
sweep moves no action has stopped before)."""


def coordinate_ascent(forest, S: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                      n_jobs: int = 1) -> np.ndarray:
    """Greedy actions (n, n_action) of a forest over a box of several action dimensions.

    Cyclic coordinate ascent from the box's centre: each step is the exact maximum along
    one action dimension with the others fixed (the one-dimension sweep,
    :func:`~armrl.trees.line.forest_cells`, with the fixed actions read as states), the
    action moved to the midpoint of the best interval (ties: the smallest action), so the
    forest's value never decreases; a row stops when a sweep moves none of its actions
    (:data:`MAX_SWEEPS` at most).  The result is a coordinate-wise maximum: the global one
    where the forest's mean is a sum of functions of one action each (a test checks it
    against a brute force), otherwise a diagonal improvement can remain (docs/design.md
    §6.5).
    """
    tree = forest.trees[0]
    n_state, n_act = len(tree.state_features), len(lo)
    state_col, act_col = _roles_map(tree)
    cols = []  # per action dimension j: each feature's column in [S, A], -1 for a_j
    for j in range(n_act):
        col = np.where(act_col >= 0, n_state + act_col, state_col)
        col[act_col == j] = -1
        cols.append(col)
    A = np.tile(lo / 2 + hi / 2, (len(S), 1))
    rows = np.arange(len(S))
    for _ in range(MAX_SWEEPS):
        moved = np.zeros(len(rows), dtype=bool)
        for j in range(n_act):
            cell = forest_cells(forest.flat, cols[j], np.column_stack([S[rows], A[rows]]),
                                lo[j], hi[j], n_jobs)
            new = cell[:, 0] / 2 + cell[:, 1] / 2
            moved |= new != A[rows, j]
            A[rows, j] = new
        rows = rows[moved]
        if not len(rows):
            break
    return A
