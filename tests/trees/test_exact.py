"""The compiled exact search of SSE trees against the generic numpy search."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.trees import TreeParams, fit_tree
from armrl.trees.exact import regroup
from armrl.trees.splitter import BestSplitter

NODE_ARRAYS = ("children_lt", "children_eq", "children_gt", "feature", "threshold",
               "n_node_samples", "node_depth")


def _numpy_search(monkeypatch):
    monkeypatch.setattr(BestSplitter, "every_cut", property(lambda self: False))


def _numpy_tree(*args, **kwargs):
    """``fit_tree`` through the generic numpy search."""
    with pytest.MonkeyPatch.context() as m:
        _numpy_search(m)
        return fit_tree(*args, **kwargs)


def _same_tree(a, b):
    for key in NODE_ARRAYS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    np.testing.assert_array_equal(a.node_values["value"].view(np.int64),
                                  b.node_values["value"].view(np.int64))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 400), d=st.integers(1, 4),
       k=st.integers(1, 3), leaf=st.integers(1, 6), depth=st.sampled_from([None, 1, 3, 8]),
       rounded=st.booleans(), max_features=st.sampled_from([None, 1, 2]),
       split=st.sampled_from(["binary", "ternary"]))
def test_the_compiled_search_grows_the_numpy_searchs_tree_bit_for_bit(
        seed, n, d, k, leaf, depth, rounded, max_features, split):
    """Every node array and leaf value the same bits: ties in the features (rounded
    values: runs of equal values, cuts skipped inside them, ternary splits on them),
    several outputs, a random feature subset (the same draws), any depth and leaf size."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    X = np.round(X, 1) if rounded else X
    y = rng.normal(size=(n, k)) + X[:, :1] ** 2
    params = TreeParams(criterion="sse", split=split, min_samples_leaf=leaf,
                        max_depth=depth, max_features=max_features if max_features
                        and max_features < d else None)
    _same_tree(fit_tree(X, y, params, rng=seed), _numpy_tree(X, y, params, rng=seed))


def test_tied_labels_keep_the_first_feature_as_the_numpy_search_does():
    """Zero-gain splits (labels tied across children) score rounding noise near 0: the
    tie margin on the node's scale keeps the first feature in both searches."""
    X = np.array([[0.0, 1.0], [1.0, 0.0], [2.0, 3.0], [3.0, 2.0]] * 5)
    y = np.tile([1.0, 1.0, 2.0, 2.0], 5)
    params = TreeParams(criterion="sse", split="binary")
    fast = fit_tree(X, y, params)
    _same_tree(fast, _numpy_tree(X, y, params))
    assert fast.feature[0] == 0


@pytest.mark.parametrize("params", [
    TreeParams(criterion="sse", split="ternary", thresholds="candidates", max_candidates=4),
    TreeParams(criterion="sse", split="binary", thresholds="candidates", max_candidates=4),
    TreeParams(criterion="sse", split="binary", thresholds="bins", max_candidates=4),
])
def test_other_searches_are_not_taken_by_the_compiled_one(params):
    """Thinned candidates and global bins are the generic search's."""
    import armrl.trees.builder as builder
    from armrl.trees.splitter import SPLITTERS, bin_edges

    X = np.random.default_rng(0).normal(size=(50, 2))
    edges = bin_edges(X, 4) if params.thresholds == "bins" else None
    splitter = SPLITTERS["best"](params.split == "ternary", 1,
                                 4 if params.thresholds == "candidates" else None, False,
                                 edges)
    assert not splitter.every_cut and SPLITTERS["best"](True, 1, None, False).every_cut

    def refuse(*args):
        raise AssertionError("the compiled search took a search it does not do")

    with pytest.MonkeyPatch.context() as m:
        m.setattr(builder, "sse_splits", refuse)
        assert fit_tree(X, X[:, 0], params).node_count > 1
        with pytest.raises(AssertionError, match="does not do"):  # the patch is in force
            fit_tree(X, X[:, 0], TreeParams(criterion="sse"))


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 60), rows=st.integers(1, 3),
       groups=st.integers(1, 5))
def test_regroup_is_a_stable_sort_by_group_without_the_dropped(seed, n, rows, groups):
    rng = np.random.default_rng(seed)
    orders = np.stack([rng.permutation(n) for _ in range(rows)])
    new_seg = rng.integers(-1, groups, n)
    got = regroup(orders, new_seg, groups)
    for r in range(rows):
        o = orders[r][new_seg[orders[r]] >= 0]
        np.testing.assert_array_equal(got[r], o[np.argsort(new_seg[o], kind="stable")])


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 80), n_seg=st.integers(1, 6))
def test_route_sends_samples_as_the_threshold_rules_say(seed, n, n_seg):
    """Node s's samples go to first_child[s] + 0 (x < t), + 1 (x == t, ternary; x >= t,
    binary) or + 2 (x > t, ternary); leaves' samples to -1; offsets count the children."""
    from armrl.trees.exact import route

    rng = np.random.default_rng(seed)
    XT = np.round(rng.normal(size=(2, n)), 1)
    samples = rng.permutation(n)
    cuts = np.sort(rng.integers(0, n + 1, n_seg - 1))
    seg_start = np.r_[0, cuts, n]
    feat = rng.integers(-1, 2, n_seg)
    tern = rng.random(n_seg) < 0.5
    thr = np.round(rng.normal(size=n_seg), 1)
    kids = np.where(feat >= 0, np.where(tern, 3, 2), 0)
    first_child = np.cumsum(kids) - kids
    new_seg, offsets = route(XT, samples, seg_start, feat, thr, tern, first_child,
                             int(kids.sum()))
    seg = np.repeat(np.arange(n_seg), np.diff(seg_start))
    x = XT[np.maximum(feat[seg], 0), samples]
    slot = (x >= thr[seg]).astype(int) + (tern[seg] & (x > thr[seg]))
    want = np.full(n, -1)
    want[samples] = np.where(feat[seg] >= 0, first_child[seg] + slot, -1)
    np.testing.assert_array_equal(new_seg, want)
    np.testing.assert_array_equal(offsets, np.r_[0, np.cumsum(np.bincount(
        want[want >= 0], minlength=int(kids.sum())))])
