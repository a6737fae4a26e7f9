"""The compiled tree walk equals a plain numpy walk (the reference it replaced)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.trees import TreeParams, fit_tree
from armrl.trees.route import walk
from tests.trees.tree_reference import numpy_predict, numpy_walk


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


def same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(
        np.ascontiguousarray(a).view(np.uint8), np.ascontiguousarray(b).view(np.uint8))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), d=st.integers(1, 6),
       criterion=st.sampled_from(["r2", "log_cdf", "sse"]),
       split=st.sampled_from(["ternary", "binary"]))
def test_predict_and_predict_trusted_give_the_bytes_of_the_numpy_leaves(seed, d, criterion,
                                                                      split):
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(300, d)) * 10.0 ** rng.integers(-3, 4, d), 1)
    y = X @ rng.normal(size=d) + np.sin(3 * X[:, 0]) + 0.1 * rng.normal(size=300)
    tree = fit_tree(X, y, TreeParams(criterion=criterion, max_depth=6, split=split))
    for n in (0, 1, 20, 500):
        Q = np.round(rng.normal(size=(n, d)) * 10.0 ** rng.integers(-3, 4, d), 1)
        want = numpy_predict(tree, Q)
        assert same_bits(tree.predict(Q), want)
        F = np.asfortranarray(Q)  # einsum's order on it is another: the numpy path's
        assert same_bits(tree.predict(F), numpy_predict(tree, F))
        for k in range(d + 1):  # every split of the columns into [S | A]
            S, A = np.ascontiguousarray(Q[:, :k]), np.ascontiguousarray(Q[:, k:])
            assert same_bits(tree.predict_trusted(S, A), want)
        assert same_bits(tree.predict_trusted(Q), want)


def test_predict_trusted_is_none_on_a_row_that_is_not_finite():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 3))
    tree = fit_tree(X, X[:, 0] - X[:, 2], TreeParams(criterion="r2", max_depth=4))
    for bad in (np.nan, np.inf, -np.inf):
        S, A = X[:20, :2].copy(), X[:20, 2:].copy()
        A[7, 0] = bad
        assert tree.predict_trusted(S, A) is None
        S[3, 1] = bad
        assert tree.predict_trusted(S, A) is None


def test_the_einsum_order_is_checked_and_not_claimed_beyond_four_inputs():
    from armrl.trees.route import MAX_EINSUM_INPUTS, einsum_order_holds

    assert not einsum_order_holds(0) and not einsum_order_holds(MAX_EINSUM_INPUTS + 1)
    assert all(isinstance(einsum_order_holds(d), bool) for d in range(1, 5))
