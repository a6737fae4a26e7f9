"""The compiled extra-trees path grows the generic builder's tree, node for node."""

import numpy as np
from hypothesis import example, given, settings

from armrl.trees import TreeParams, fit_tree
from tests.trees.helpers import CASES, assert_same_nodes, generic_tree


@settings(max_examples=25, deadline=None)
@example(seed=10000, n=68, k=1, min_leaf=1, max_depth=None, max_features=None, ties=True)
@example(seed=10000, n=66, k=1, min_leaf=1, max_depth=None, max_features=None, ties=True)
@example(seed=8012, n=218, k=1, min_leaf=1, max_depth=None, max_features=None, ties=False)
@given(**CASES)
def test_compiled_extra_tree_equals_the_generic_builder(seed, n, k, min_leaf, max_depth,
                                                        max_features, ties):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    if ties:  # repeated feature values and labels: pure nodes, unsplittable features
        X = np.round(X)
    Y = np.round(X[:, :1] * 2 + rng.normal(size=(n, k)), 0 if ties else 6)
    params = TreeParams(splitter="random", split="binary", min_samples_leaf=min_leaf,
                        max_depth=max_depth, max_features=max_features)
    tree = fit_tree(X, Y, params, rng=seed)
    assert_same_nodes(tree, generic_tree(X, Y, params, seed), X)


def test_compiled_extra_tree_leaves_are_means_of_their_samples():
    rng = np.random.default_rng(3)
    X, y = rng.uniform(size=(500, 3)), rng.normal(size=500)
    tree = fit_tree(X, y, TreeParams(splitter="random", min_samples_leaf=5), rng=1)
    leaf = tree.apply(X)
    for node in np.unique(leaf)[:20]:
        assert np.isclose(tree.predict(X[leaf == node][:1])[0], y[leaf == node].mean())
    assert tree.n_node_samples[tree.is_leaf].min() >= 5
