"""A deliberately naive tree builder: every threshold, every child refitted with np.linalg.lstsq.

O(n^2) per node and written for obviousness, not speed; the engine must agree with it.
Also the plain numpy walk down a fitted tree (the reference of the compiled walk).
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from scipy.stats import norm


def partitions(x: np.ndarray, ternary: bool):
    """(kind, threshold, child masks) of every candidate split of one feature."""
    values = np.unique(x)
    for lo, hi in pairwise(values):
        yield "binary", lo / 2 + hi / 2, [x <= lo, x > lo]
    if ternary:
        for v in values[1:-1]:
            yield "ternary", v, [x < v, x == v, x > v]


def design(X: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones(len(X)), X])


def lstsq_fit(X, y):
    coef = np.linalg.lstsq(design(X), y, rcond=None)[0]
    resid = y - design(X) @ coef
    return coef, resid


def quality(criterion: str, X, y, masks, delta=None, sigma_floor=1e-3) -> float:
    """Split quality, higher is better, computed from scratch for each child."""
    kids = [(X[m], y[m]) for m in masks]
    if criterion == "sse":
        return -sum(np.sum((yc - yc.mean(axis=0)) ** 2) for _, yc in kids)
    if criterion == "r2":
        model = sum(np.sum(lstsq_fit(xc, yc)[1] ** 2) for xc, yc in kids)
        mean = sum(np.sum((yc - yc.mean(axis=0)) ** 2) for _, yc in kids)
        return 1.0 - model / mean if mean > 0 else 1.0
    if criterion == "log_cdf":
        total = 0.0
        for xc, yc in kids:
            _, resid = lstsq_fit(xc, yc)
            sigma = np.maximum(np.sqrt(np.mean(resid**2, axis=0)), sigma_floor * delta)
            box = norm.cdf(resid + delta, scale=sigma) - norm.cdf(resid - delta, scale=sigma)
            total += np.sum(np.log(np.maximum(box, 1e-20)))
        return total
    impurity = 0.0
    for _, yc in kids:
        p = np.unique(yc, return_counts=True)[1] / len(yc)
        h = 1 - np.sum(p**2) if criterion == "gini" else -np.sum(p * np.log(p))
        impurity += len(yc) * h
    return -impurity


def best_split(X, y, criterion, min_leaf=1, ternary=True, **kw):
    """(feature, kind, threshold) of the best split, or None; ties: first found."""
    best, best_q = None, -np.inf
    for f in range(X.shape[1]):
        for kind, thr, masks in partitions(X[:, f], ternary):
            if min(m.sum() for m in masks) < min_leaf:
                continue
            q = quality(criterion, X, y, masks, **kw)
            if q > best_q:
                best, best_q = (f, kind, thr), q
    return best


def leaf_model(criterion, X, y):
    """A function predicting the leaf's model at new rows."""
    if criterion == "sse":
        mean = y.mean(axis=0)
        return lambda Xq: np.tile(mean, (len(Xq), 1))
    if criterion in ("r2", "log_cdf"):
        coef = lstsq_fit(X, y)[0]
        return lambda Xq: design(Xq) @ coef
    classes, counts = np.unique(y, return_counts=True)
    return lambda Xq: np.tile(classes[np.argmax(counts)], (len(Xq), 1))


def build(X, y, criterion, max_depth, min_leaf=1, ternary=True, depth=0, **kw):
    """Nested dict tree, Alg. 2.2 with the stopping rules of Alg. 4.3."""
    y2 = y.reshape(len(y), -1)
    split = None
    if depth < max_depth and len(np.unique(y2, axis=0)) > 1:
        split = best_split(X, y2, criterion, min_leaf, ternary, **kw)
    if split is None:
        return {"leaf": leaf_model(criterion, X, y2)}
    f, kind, thr = split
    x = X[:, f]
    masks = [x < thr, x == thr, x > thr] if kind == "ternary" else [x < thr, x >= thr]
    kids = [
        build(X[m], y[m], criterion, max_depth, min_leaf, ternary, depth + 1, **kw) for m in masks
    ]
    return {"feature": f, "kind": kind, "threshold": thr, "kids": kids}


def predict(node, X):
    out = [None] * len(X)
    for i, row in enumerate(X):
        n = node
        while "leaf" not in n:
            x, t = row[n["feature"]], n["threshold"]
            slot = 0 if x < t else (1 if n["kind"] == "ternary" and x == t else len(n["kids"]) - 1)
            n = n["kids"][slot]
        out[i] = n["leaf"](row[None, :])[0]
    return np.array(out)


def numpy_walk(tree, X):
    """The plain numpy walk that armrl.trees.route replaced: the leaf of each row of X."""
    node = np.zeros(len(X), dtype=np.intp)
    active = np.flatnonzero(tree.feature[node] >= 0)
    while len(active):
        nd = node[active]
        x, t = X[active, tree.feature[nd]], tree.threshold[nd]
        node[active] = np.where(x < t, tree.children_lt[nd],
                                np.where(x == t, tree.children_eq[nd], tree.children_gt[nd]))
        active = active[tree.feature[node[active]] >= 0]
    return node


def numpy_predict(tree, X):
    """Tree.predict as it was in numpy: check, compiled walk, the leaf's numpy prediction."""
    from armrl.trees.leaves import LEAVES

    X = tree.check_X(X)
    return tree._output(LEAVES[tree.leaf_kind].predict(tree.node_values, tree.leaf_info,
                                                       tree.route(X), X))
