"""Tree builder: stopping rules and level-by-level growth (Alg. 2.2, Alg. 4.3).

The tree grows breadth first, one whole depth at a time: every node of the
level is searched at once with vectorised segment operations, so the cost per
level is a few numpy passes over the active samples, not a Python call per
node.  Greedy splits depend only on a node's own samples, so this gives the
same tree as depth-first recursion (nodes are numbered breadth first).

A node becomes a leaf when its depth reaches ``max_depth``, it has fewer than
``min_samples_split`` samples, all its labels are equal (single unique
label), or no candidate split leaves ``min_samples_leaf`` samples in every
child.  Otherwise it always splits (the thesis has no minimum improvement).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armrl.errors import InputDataError, ParameterError
from armrl.trees.criteria import CRITERIA, SSE, Criterion, Level
from armrl.trees.exact import regroup, route, sse_splits
from armrl.trees.extra import grow_compiled_sse
from armrl.trees.params import TreeParams
from armrl.trees.splitter import SPLITTERS, bin_edges, segment_best
from armrl.trees.tree import LEAF, ROLES, UNDEFINED, Tree

TIE_TOL = 1e-12
"""The tie-break rule of split search, shared by the generic builder and the compiled
extra-trees (:mod:`~armrl.trees.extra`): a later candidate (next feature, or ternary after
binary) replaces the best so far only if its score exceeds it by more than
``TIE_TOL * max(|best|, scale)``, ``scale`` the node's score scale (SSE: its sum of squared
centred labels, :attr:`Level.tie_scale`; other criteria: 0).  Equal splits up to rounding
keep the first (lowest feature, fewer children).  The scale matters where the best score
is 0 up to rounding (a split that leaves both children at the node's mean, common on tied
labels): a margin relative to ``|best|`` alone then compares rounding noise, which the two
builders' different summation orders round differently."""


def fit_tree(
    X: np.ndarray,
    y: np.ndarray,
    params: TreeParams | None = None,
    *,
    roles: Sequence[str] | None = None,
    feature_names: Sequence[str] | None = None,
    rng: np.random.Generator | int | None = None,
    codes: np.ndarray | None = None,
    order: np.ndarray | None = None,
) -> Tree:
    """Grow one tree on ``X`` (n, d) and labels ``y`` (n,) or (n, k).

    Parameters
    ----------
    X : (n, d) finite features.
    y : (n,) or (n, k) finite labels; (n,) class labels for ``gini`` / ``entropy``.
    params : tree parameters (default :class:`TreeParams`).
    roles : ``"state"`` or ``"action"`` per feature (default all ``"state"``); used by
        :func:`armrl.trees.q_max` and :func:`armrl.trees.argmax_action`.
    feature_names : names used by :meth:`Tree.describe` (default ``x0, x1, ...``).
    rng : generator or seed for the random parts (random splitter, ``max_features``).
    codes : with ``split_search="hist"``, ``X``'s bin codes
        (:func:`armrl.trees.hist.feature_codes` of ``X`` and ``params.max_candidates``),
        when many trees are grown on the same ``X`` (FQI's iterations): binned once.
    order : ``np.argsort(X[:, 0], kind="stable")``, where the compiled growth uses it
        (random splits, histogram splits), when many trees are grown on the same ``X``
        (a forest): sorted once.

    Returns
    -------
    Tree

    Raises
    ------
    InputDataError
        Shapes disagree, too few rows, or non-finite values.
    ParameterError
        Bad roles, names or per-output ``delta``.
    """
    params = TreeParams() if params is None else params
    crit_cls = CRITERIA[params.criterion]
    X, Y = _check_data(X, y, classify=crit_cls.leaf_kind == "class")
    roles = _check_names(roles, X.shape[1], "roles", default="state")
    if any(r not in ROLES for r in roles):
        raise ParameterError(f"roles must each be one of {ROLES}, got {tuple(roles)}")
    names = _check_names(feature_names, X.shape[1], "feature_names", default=None)
    crit = crit_cls(X, Y, params)
    rng = np.random.default_rng(rng)
    compiled = params.criterion == "sse" and (params.splitter == "random"
                                              or params.split_search == "hist")
    nodes = grow_compiled_sse(X, Y, params, rng, TIE_TOL, codes, order) if compiled else \
        _grow(X, crit, params, rng)
    return Tree(
        **nodes,
        leaf_info=crit.leaf_info(),
        leaf_kind=crit.leaf_kind,
        criterion=params.criterion,
        feature_roles=tuple(roles),
        feature_names=tuple(names),
        n_outputs=Y.shape[1],
        output_1d=np.ndim(y) == 1,
        params=params.to_dict(),
    )


def _check_data(X, y, classify: bool) -> tuple[np.ndarray, np.ndarray]:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[0] < 1 or X.shape[1] < 1:
        raise InputDataError(f"X must be a non-empty 2-D array (n, d), got shape {X.shape}")
    y = np.asarray(y)
    if y.ndim not in (1, 2) or y.shape[0] != X.shape[0]:
        raise InputDataError(
            f"y must have shape ({X.shape[0]},) or ({X.shape[0]}, k), got {y.shape}"
        )
    if classify and y.ndim != 1:
        raise InputDataError("class labels y must be 1-D")
    Y = y.reshape(len(y), -1)
    if not classify:
        Y = Y.astype(float)
    if np.isfinite(X).all() and (classify or np.isfinite(Y).all()):
        return X, Y  # (one reduction each; the rows are looked at only if one is bad)
    bad = ~np.isfinite(X).all(axis=1)
    if not classify:
        bad |= ~np.isfinite(Y).all(axis=1)
    raise InputDataError(f"row {int(np.flatnonzero(bad)[0])}: non-finite feature or label")


def _check_names(values, d: int, what: str, default: str | None) -> list[str]:
    if values is None:
        return [default] * d if default else [f"x{j}" for j in range(d)]
    values = list(values)
    if len(values) != d:
        raise ParameterError(f"{what} must have one entry per feature ({d}), got {len(values)}")
    return [str(v) for v in values]


def _grow(X: np.ndarray, crit: Criterion, params: TreeParams, rng: np.random.Generator) -> dict:
    n, d = X.shape
    bins = params.thresholds == "bins"
    exact = bins or params.thresholds == "exact" or (
        params.thresholds == "auto" and not crit.sample_scored)
    splitter = SPLITTERS[params.splitter](
        params.split == "ternary",
        params.min_samples_leaf,
        None if exact else params.max_candidates,
        crit.sample_scored,
        bin_edges(X, params.max_candidates) if bins else None,
    )
    max_depth = np.inf if params.max_depth is None else params.max_depth
    targets = crit.targets()
    # Per feature, the active samples grouped by node and sorted by the feature within a node
    # (or, for a splitter that needs no sorting, one grouping order).
    orders = np.stack([np.argsort(X[:, f], kind="stable")
                       for f in range(d if splitter.sorted else 1)])
    XT = np.ascontiguousarray(X.T)
    seg_start = np.array([0, n])
    levels, first_id, depth = [], 0, 0
    while True:
        n_seg = len(seg_start) - 1
        lengths = np.diff(seg_start)
        seg_of = np.repeat(np.arange(n_seg), lengths)
        samples = orders[0]
        level = crit.level(samples, seg_start)
        totals = np.add.reduceat(np.take(level.phi, samples, axis=1), seg_start[:-1], axis=1)
        labels = targets[samples]
        pure = np.all(
            np.minimum.reduceat(labels, seg_start[:-1], axis=0)
            == np.maximum.reduceat(labels, seg_start[:-1], axis=0),
            axis=1,
        )
        ok = (
            ~pure
            & (lengths >= params.min_samples_split)
            & (lengths >= 2 * params.min_samples_leaf)
            & (depth < max_depth)
        )
        feat, thr, tern = _best_splits(
            XT, crit, splitter, level, orders, seg_start, seg_of, ok, rng, params.max_features
        )
        nodes, base, n_kids = _level_nodes(feat, thr, tern, lengths, depth, first_id,
                                           crit.node_values(totals, level))
        levels.append(nodes)
        split, next_id = feat >= 0, first_id + n_seg
        if not split.any():
            break
        n_new = int(n_kids.sum())
        new_seg, seg_start = route(XT, samples, seg_start, feat, thr, tern, base - next_id,
                                   n_new)
        orders = regroup(orders, new_seg, n_new)
        first_id, depth = next_id, depth + 1
    return _assemble(levels)


def _level_nodes(feat, thr, tern, lengths, depth: int, first_id: int, values: dict):
    """Node arrays of one level (ids from ``first_id``), its children's first ids and counts.

    Children are numbered after the level, in node order, "<" then "=" then ">".
    """
    split = feat >= 0
    n_kids = np.where(split, np.where(tern, 3, 2), 0)
    base = first_id + len(feat) + np.cumsum(n_kids) - n_kids
    return {
        "children_lt": np.where(split, base, LEAF),
        "children_eq": np.where(split, base + 1, LEAF),
        "children_gt": np.where(split, base + np.where(tern, 2, 1), LEAF),
        "feature": np.where(split, feat, UNDEFINED),
        "threshold": np.where(split, thr, np.nan),
        "n_node_samples": lengths,
        "node_depth": np.full(len(feat), depth),
        "node_values": values,
    }, base, n_kids


def _best_splits(
    XT, crit, splitter, level: Level, orders, seg_start, seg_of, ok, rng, max_features
):
    """Per node: best feature (-1: none), threshold and whether the split is ternary.

    ``XT`` (d, n) are the features, one contiguous row per feature.
    """
    n_seg, d = len(ok), XT.shape[0]
    best = np.full(n_seg, -np.inf)
    feat = np.full(n_seg, -1, dtype=np.intp)
    thr = np.full(n_seg, np.nan)
    tern = np.zeros(n_seg, dtype=bool)
    if not ok.any():
        return feat, thr, tern
    ok = np.repeat(ok[:, None], d, axis=1)
    if max_features is not None and max_features < d:
        keys = rng.random((n_seg, d))
        ok &= np.argsort(np.argsort(keys, axis=1), axis=1) < max_features
    random = isinstance(splitter, SPLITTERS["random"])
    u = rng.random((n_seg, d)) if random else None
    scale = np.zeros(n_seg) if level.tie_scale is None else level.tie_scale
    if isinstance(crit, SSE) and getattr(splitter, "every_cut", False):
        sse_splits(XT, orders, level.phi, seg_start, ok, splitter.min_leaf, TIE_TOL, scale,
                   splitter.ternary, feat, thr, tern)
        return feat, thr, tern
    for f, cands, scores in splitter.splits(
        XT, orders, level.phi, seg_start, seg_of, ok, u, crit.score
    ):
        top, arg = segment_best(scores, cands.seg, n_seg)
        margin = np.where(np.isfinite(best), TIE_TOL * np.maximum(np.abs(best), scale), 0.0)
        better = np.flatnonzero(top > best + margin)
        if len(better):
            best[better] = top[better]
            feat[better] = f
            tern[better] = cands.ternary
            thr[better] = cands.threshold(arg[better])
    return feat, thr, tern


def _assemble(levels: list[dict]) -> dict:
    out = {k: np.concatenate([lv[k] for lv in levels]) for k in levels[0] if k != "node_values"}
    names = levels[0]["node_values"]
    out["node_values"] = {k: np.concatenate([lv["node_values"][k] for lv in levels]) for k in names}
    return out
