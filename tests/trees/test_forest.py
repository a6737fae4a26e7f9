import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.trees import ForestParams, TreeParams, fit_forest, fit_tree


def data(seed, n=300):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    return X, np.sin(3 * X[:, 0]) + X[:, 1] * X[:, 2] + 0.1 * rng.normal(size=n)


def test_forest_is_identical_for_any_n_jobs():
    X, y = data(0)
    params = ForestParams(n_estimators=4, tree=TreeParams(splitter="random", min_samples_leaf=2))
    one = fit_forest(X, y, params, seed=7, n_jobs=1)
    two = fit_forest(X, y, params, seed=7, n_jobs=2)
    for a, b in zip(one.trees, two.trees, strict=True):
        np.testing.assert_array_equal(a.threshold, b.threshold)
    np.testing.assert_array_equal(one.predict(X), two.predict(X))


def test_forest_predicts_the_mean_of_its_trees_and_trees_differ():
    X, y = data(1)
    forest = fit_forest(X, y, ForestParams(n_estimators=3), seed=2)
    Xq = data(2)[0]  # fully grown trees all fit the training rows exactly
    preds = np.array([t.predict(Xq) for t in forest.trees])
    np.testing.assert_allclose(forest.predict(Xq), preds.mean(axis=0))
    assert not np.array_equal(preds[0], preds[1])
    assert "forest of 3 trees" in forest.describe()


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    n=st.integers(2, 60),
    depth=st.integers(0, 6),
    splitter=st.sampled_from(["best", "random"]),
    split=st.sampled_from(["binary", "ternary"]),
)
def test_constant_leaves_predict_within_the_label_range(seed, n, depth, splitter, split):
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(n, 2)), 1)
    y = rng.normal(size=n) * 10.0 ** rng.integers(-3, 4)
    tree = fit_tree(X, y, TreeParams(max_depth=depth, splitter=splitter, split=split), rng=seed)
    pred = tree.predict(rng.normal(size=(50, 2)) * 3)
    assert np.all(pred >= y.min() - 1e-9 * np.abs(y).max())
    assert np.all(pred <= y.max() + 1e-9 * np.abs(y).max())


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), criterion=st.sampled_from(["sse", "r2", "log_cdf"]))
def test_same_seed_same_tree(seed, criterion):
    X, y = data(seed % 1000, n=120)
    params = TreeParams(
        criterion=criterion, splitter="random", max_features=2, max_depth=5, min_samples_leaf=5
    )
    a, b = fit_tree(X, y, params, rng=seed), fit_tree(X, y, params, rng=seed)
    np.testing.assert_array_equal(a.threshold, b.threshold)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n_trees=st.integers(1, 5),
       split=st.sampled_from(["binary", "ternary"]), n_jobs=st.integers(1, 3))
def test_compiled_predict_is_the_sum_of_the_trees_in_order_bit_for_bit(seed, n_trees, split,
                                                                       n_jobs):
    """The interleaved walk of constant leaves (threads sharing the rows) gives the
    per-tree path's sum, in tree order, over the number of trees: the same bits, rows on
    a threshold (the '=' child) included."""
    rng = np.random.default_rng(seed)
    X = np.round(rng.uniform(-1, 1, size=(200, 3)), 1)  # repeated values: '=' children
    y = rng.normal(size=200)
    forest = fit_forest(X, y, ForestParams(n_trees, TreeParams(splitter="random", split=split,
                                                               min_samples_leaf=2)), seed=seed)
    Xq = np.vstack([X, rng.uniform(-2, 2, size=(9000, 3))])  # 9,200 rows: three blocks
    total = forest.trees[0].predict(Xq)
    for tree in forest.trees[1:]:
        total = total + tree.predict(Xq)
    got = forest.predict(Xq, n_jobs=n_jobs)
    np.testing.assert_array_equal(got.view(np.int64), (total / n_trees).view(np.int64))


@pytest.mark.parametrize("n_rows", [1, 3, 8, 9])
def test_compiled_predict_of_single_leaf_trees_and_fewer_rows_than_slots(n_rows):
    """Trees that are one leaf (a constant label) and batches of fewer rows than the
    walk's slots, or one more: every row gets every tree's value."""
    X = np.arange(30.0).reshape(10, 3)
    forest = fit_forest(X, np.full(10, 2.5), ForestParams(3, TreeParams(splitter="random")))
    assert all(t.node_count == 1 for t in forest.trees) and forest.levels is not None
    np.testing.assert_array_equal(forest.predict(X[:n_rows]), np.full(n_rows, 2.5))


def test_a_forest_of_linear_leaves_predicts_through_its_trees():
    X, y = data(3)
    forest = fit_forest(X, y, ForestParams(2, TreeParams(criterion="r2", min_samples_leaf=20,
                                                         max_depth=3)), seed=0)
    assert forest.levels is None
    np.testing.assert_array_equal(forest.predict(X), (forest.trees[0].predict(X)
                                                      + forest.trees[1].predict(X)) / 2)
