"""Histogram split search (``split_search="hist"``): the exact builder's tree on the
candidates of ``thresholds="bins"``, compiled; checked node for node."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ParameterError
from armrl.trees import TreeParams, fit_tree
from armrl.trees.hist import feature_codes
from armrl.trees.params import tree_params_from_dict
from armrl.trees.splitter import bin_edges
from tests.trees.helpers import CASES, assert_same_nodes, generic_tree


def test_a_step_is_split_at_the_midpoint_between_its_two_values_by_hand():
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    tree = fit_tree(X, [0.0, 0.0, 1.0, 1.0], TreeParams(split="binary", split_search="hist"))
    assert tree.node_count == 3 and tree.feature[0] == 0 and tree.threshold[0] == 1.5
    np.testing.assert_array_equal(tree.predict(np.array([[-5.0], [1.4], [1.6], [9.0]])),
                                  [0.0, 0.0, 1.0, 1.0])


def test_codes_put_each_value_in_the_bin_of_its_edges():
    X = np.column_stack([np.arange(10.0), np.r_[np.zeros(5), np.ones(5)]])
    codes = feature_codes(X, 3)
    edges = bin_edges(X, 3)
    for f in range(2):
        e = edges[f]
        c = codes[:, f].astype(int)
        assert ((c == 0) | (X[:, f] > e[np.maximum(c - 1, 0)])).all()
        assert ((c == len(e)) | (X[:, f] <= e[np.minimum(c, len(e) - 1)])).all()
    assert codes[:, 0].max() == 3  # 3 edges, 4 bins
    assert set(codes[:, 1]) == {0.0, 2.0}  # edges 0, 0.5, 1: the values 0 and 1 apart


@settings(max_examples=30, deadline=None)
@given(edges=st.sampled_from([1, 3, 16, 255]), **CASES)
def test_histogram_tree_equals_the_exact_builder_on_the_bins_candidates(
        seed, n, k, min_leaf, max_depth, max_features, edges, ties):
    """Continuous labels: two cuts of one feature tie only by accident.  (With repeated
    labels they tie often, and the order of the sums, which differs, picks one of them:
    the next test.)"""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    if ties:  # repeated feature values: unsplittable features, equal partitions
        X = np.round(X)
    Y = np.round(X[:, :1] * 2 + rng.normal(size=(n, k)), 6)
    common = dict(split="binary", min_samples_leaf=min_leaf, max_depth=max_depth,
                  max_features=max_features, max_candidates=edges)
    tree = fit_tree(X, Y, TreeParams(split_search="hist", **common), rng=seed)
    exact = TreeParams(thresholds="bins", **common)
    assert_same_nodes(tree, generic_tree(X, Y, exact, seed), X)


def sse_gain(X, y, feature, threshold):
    """The SSE reduction of splitting rows ``X`` at ``x_feature < threshold``."""
    left = X[:, feature] < threshold
    return np.sum((y - y.mean()) ** 2) - sum(np.sum((y[m] - y[m].mean()) ** 2)
                                             for m in (left, ~left))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(10, 300), min_leaf=st.integers(1, 5))
def test_on_repeated_labels_the_root_split_is_as_good_and_leaves_are_their_means(
        seed, n, min_leaf):
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(n, 3)))
    y = np.round(X[:, 0] * 2 + rng.normal(size=n))
    params = dict(split="binary", min_samples_leaf=min_leaf)
    tree = fit_tree(X, y, TreeParams(split_search="hist", **params))
    nodes = generic_tree(X, y[:, None], TreeParams(thresholds="bins", **params), 0)
    assert (tree.feature[0] < 0) == (nodes["feature"][0] < 0)
    if tree.feature[0] >= 0:
        ours = sse_gain(X, y, tree.feature[0], tree.threshold[0])
        theirs = sse_gain(X, y, nodes["feature"][0], nodes["threshold"][0])
        assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-9)
    leaf = tree.apply(X)
    for node in np.unique(leaf):
        assert np.sum(leaf == node) >= min_leaf
        assert tree.predict(X[leaf == node][:1])[0] == pytest.approx(y[leaf == node].mean())


def test_histogram_search_needs_sse_binary_best_splits_and_is_recorded_only_when_set():
    for bad in ({"split": "ternary"}, {"criterion": "r2", "split": "binary"},
                {"splitter": "random", "split": "binary"},
                {"split": "binary", "thresholds": "exact"}):
        with pytest.raises(ParameterError, match="split_search 'hist' needs"):
            TreeParams(split_search="hist", **bad)
    with pytest.raises(ParameterError, match="split_search"):
        TreeParams(split_search="sorted")
    assert "split_search" not in TreeParams().to_dict()  # trees saved before keep their bytes
    hist = TreeParams(split="binary", split_search="hist")
    assert tree_params_from_dict(hist.to_dict()) == hist
    assert tree_params_from_dict(TreeParams().to_dict()) == TreeParams()
