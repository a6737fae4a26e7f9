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


def test_a_forest_sorts_its_rows_once_and_grows_the_same_trees():
    """fit_forest passes every tree the root's row order (sorted once); a tree grown with
    it is the tree grown without, node for node; an order of the wrong length is refused."""
    import pytest

    from armrl.errors import InputDataError
    from armrl.trees import ForestParams, fit_forest

    rng = np.random.default_rng(3)
    X = np.round(rng.uniform(-1, 1, size=(500, 3)), 1)  # ties in the first feature
    y = X[:, 0] * X[:, 1] + 0.1 * rng.normal(size=500)
    params = TreeParams(splitter="random", min_samples_leaf=2)
    forest = fit_forest(X, y, ForestParams(3, params), seed=4)
    seeds = np.random.SeedSequence(4).spawn(3)
    for tree, seed in zip(forest.trees, seeds, strict=True):
        alone = fit_tree(X, y, params, rng=np.random.default_rng(seed))
        for key in ("feature", "threshold", "children_lt", "children_gt"):
            np.testing.assert_array_equal(getattr(tree, key), getattr(alone, key))
        np.testing.assert_array_equal(tree.node_values["value"].view(np.int64),
                                      alone.node_values["value"].view(np.int64))
    with pytest.raises(InputDataError, match="one entry per row"):
        fit_tree(X, y, params, rng=0, order=np.arange(10))
