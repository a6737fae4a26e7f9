"""The compiled tree walk equals a plain numpy walk (the reference it replaced)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from tree_reference import numpy_walk

from armrl.trees import TreeParams, fit_tree
from armrl.trees.route import walk


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), split=st.sampled_from(["ternary", "binary"]))
def test_compiled_walk_equals_the_numpy_walk(seed, split):
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(300, 3)), 1)  # ties make "=" children
    tree = fit_tree(X, X[:, 0] - X[:, 1] ** 2, TreeParams(max_depth=8, split=split))
    Q = np.round(rng.normal(size=(200, 3)), 1)
    Q[::17, 1] = np.nan  # NaN goes to the ">" child, as in numpy's comparisons
    leaves = walk(tree.feature, tree.threshold, tree.children_lt, tree.children_eq,
                  tree.children_gt, Q)
    np.testing.assert_array_equal(leaves, numpy_walk(tree, Q))
    assert np.all(tree.feature[leaves] < 0)
