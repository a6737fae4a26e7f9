import numpy as np
import pytest

from armrl.errors import InputDataError, ParameterError
from armrl.trees import TreeParams, fit_tree
from tests.trees import tree_reference as ref


def data(seed, n=60, discrete=False, classes=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    if discrete:  # ties, so that ternary "=" children exist
        X[:, 1] = rng.integers(0, 5, n)
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] * X[:, 2] + 0.3 * rng.normal(size=n)
    if classes:
        y = np.digitize(y, np.quantile(y, np.linspace(0, 1, classes + 1)[1:-1]))
    return X, y


def root(tree):
    ternary = tree.children_eq[0] != tree.children_gt[0]
    return int(tree.feature[0]), "ternary" if ternary else "binary", float(tree.threshold[0])


CASES = [  # criterion, min leaf, discrete features, classes
    ("sse", 1, False, 0),
    ("sse", 3, True, 0),
    ("r2", 6, False, 0),
    ("r2", 6, True, 0),
    ("log_cdf", 6, False, 0),
    ("log_cdf", 6, True, 0),
    ("gini", 2, True, 3),
    ("entropy", 2, True, 3),
]


@pytest.mark.parametrize(("criterion", "min_leaf", "discrete", "classes"), CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_naive_exhaustive_reference(criterion, min_leaf, discrete, classes, seed):
    X, y = data(seed, discrete=discrete, classes=classes)
    params = TreeParams(
        criterion=criterion, min_samples_leaf=min_leaf, max_depth=2, thresholds="exact", delta=0.2
    )
    tree = fit_tree(X, y, params)
    kw = {"delta": 0.2} if criterion == "log_cdf" else {}
    naive = ref.build(X, y, criterion, max_depth=2, min_leaf=min_leaf, **kw)
    assert root(tree) == pytest.approx((naive["feature"], naive["kind"], naive["threshold"]))
    # Leaf predictions agree on the training rows (the least-squares fit values are unique).
    np.testing.assert_allclose(
        tree.predict(X), ref.predict(naive, X).reshape(tree.predict(X).shape), rtol=1e-8, atol=1e-8
    )
    if not discrete:  # every linear leaf has full rank: the models agree everywhere
        Xq = np.random.default_rng(9).normal(size=(40, 3))
        np.testing.assert_allclose(
            tree.predict(Xq), ref.predict(naive, Xq).reshape(-1), rtol=1e-7, atol=1e-7
        )


def test_ternary_candidates_are_used_when_they_are_best():
    X, y = data(3, discrete=True)
    found = {root(fit_tree(X, y, TreeParams(max_depth=1, min_samples_leaf=3)))[1]}
    y2 = np.where(X[:, 1] == 2, 5.0, 0.0)
    found.add(root(fit_tree(X, y2, TreeParams(max_depth=1, min_samples_leaf=3)))[1])
    assert found == {"binary", "ternary"}


def test_step_function_is_split_at_the_step():
    x = np.linspace(0, 1, 101)
    y = np.where(x < 0.3, 1.0, 4.0)
    tree = fit_tree(x[:, None], y, TreeParams(max_depth=3))
    assert tree.node_count == 3 and tree.feature[0] == 0
    assert x[x < 0.3].max() < tree.threshold[0] < x[x >= 0.3].min()
    np.testing.assert_array_equal(tree.predict(x[:, None]), y)


def test_depth_one_linear_tree_recovers_a_piecewise_linear_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(400, 2))
    kink = X[:, 0] < 0.25
    y = np.where(kink, 1.0 + 2.0 * X[:, 0] - X[:, 1], -3.0 + 0.5 * X[:, 0] + 4.0 * X[:, 1])
    tree = fit_tree(X, y, TreeParams(criterion="r2", max_depth=1, min_samples_leaf=5))
    assert tree.feature[0] == 0 and tree.n_leaves == 2
    Xq = rng.uniform(-1, 1, size=(200, 2))
    side = Xq[:, 0] < 0.25
    expect = np.where(side, 1.0 + 2.0 * Xq[:, 0] - Xq[:, 1], -3.0 + 0.5 * Xq[:, 0] + 4 * Xq[:, 1])
    far = np.abs(Xq[:, 0] - 0.25) > 0.02  # the cut lies between the two nearest samples
    np.testing.assert_allclose(tree.predict(Xq)[far], expect[far], atol=1e-8)


def test_spike_at_one_value_is_isolated_by_the_equal_child():
    x = np.repeat(np.arange(10.0), 8)
    y = np.where(x == 6, 10.0, 0.0)
    tree = fit_tree(x[:, None], y, TreeParams(max_depth=1, min_samples_leaf=4))
    assert tree.threshold[0] == 6.0
    eq = tree.children_eq[0]
    assert eq not in (tree.children_lt[0], tree.children_gt[0])
    assert tree.node_values["value"][eq, 0] == 10.0
    np.testing.assert_array_equal(tree.predict(x[:, None]), y)
    binary = fit_tree(x[:, None], y, TreeParams(max_depth=1, min_samples_leaf=4, split="binary"))
    assert np.abs(binary.predict(x[:, None]) - y).max() > 1  # one binary split cannot


def test_unseen_values_follow_the_comparisons():
    x = np.repeat(np.arange(10.0), 8)
    tree = fit_tree(x[:, None], np.where(x == 6, 10.0, 0.0), TreeParams(max_depth=1))
    out = tree.predict(np.array([[5.999], [6.0], [6.001], [-100.0], [100.0]]))
    np.testing.assert_array_equal(out, [0.0, 10.0, 0.0, 0.0, 0.0])


def test_stopping_rules():
    X, y = data(4, n=200)
    deep = fit_tree(X, y, TreeParams(max_depth=4))
    assert deep.max_depth == 4
    leafy = fit_tree(X, y, TreeParams(min_samples_leaf=20))
    assert leafy.n_node_samples[leafy.is_leaf].min() >= 20
    split = fit_tree(X, y, TreeParams(min_samples_split=50))
    internal = ~split.is_leaf
    assert split.n_node_samples[internal].min() >= 50
    same = fit_tree(X, np.full(200, 3.0))
    assert same.node_count == 1 and same.predict(X[:2]).tolist() == [3.0, 3.0]


def test_multi_output_constant_leaves_predict_both_columns():
    X, y = data(5, n=100)
    Y = np.column_stack([y, -2 * y])
    tree = fit_tree(X, Y, TreeParams(max_depth=3))
    assert tree.predict(X).shape == (100, 2)
    np.testing.assert_allclose(tree.predict(X)[:, 1], -2 * tree.predict(X)[:, 0])


def test_class_leaves_give_probabilities():
    X, y = data(6, n=150, classes=3)
    labels = np.array(["a", "b", "c"])[y]
    tree = fit_tree(X, labels, TreeParams(criterion="gini", max_depth=3))
    proba = tree.predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    assert set(tree.predict(X)) <= {"a", "b", "c"}
    with pytest.raises(ParameterError, match="class leaves"):
        fit_tree(X, y).predict_proba(X)


def test_random_splitter_and_max_features_are_seeded():
    X, y = data(7, n=300)
    params = TreeParams(splitter="random", max_features=2, min_samples_leaf=3)
    a, b = fit_tree(X, y, params, rng=5), fit_tree(X, y, params, rng=5)
    np.testing.assert_array_equal(a.threshold, b.threshold)
    c = fit_tree(X, y, params, rng=6)
    assert not np.array_equal(a.threshold[:1], c.threshold[:1])
    assert a.n_node_samples[a.is_leaf].min() >= 3


def test_bad_input_raises_library_errors():
    X, y = data(8)
    with pytest.raises(InputDataError, match="row 3"):
        fit_tree(np.where(np.arange(60)[:, None] == 3, np.nan, X), y)
    with pytest.raises(InputDataError, match="row 7: non-finite feature or label"):
        fit_tree(X, np.where(np.arange(60) == 7, np.inf, y))
    with pytest.raises(InputDataError, match="shape"):
        fit_tree(X, y[:-1])
    with pytest.raises(ParameterError, match="roles"):
        fit_tree(X, y, roles=("state", "action"))
    with pytest.raises(ParameterError, match="roles"):
        fit_tree(X, y, roles=("state", "state", "bogus"))
    with pytest.raises(InputDataError, match="shape"):
        fit_tree(X, y).predict(X[:, :2])
    with pytest.raises(ParameterError, match="delta has 2 values for 1 outputs"):
        fit_tree(X, y, TreeParams(criterion="log_cdf", delta=(0.1, 0.2)))


@pytest.mark.parametrize("criterion", ["sse", "linear_sse", "r2"])
def test_bins_mode_splits_only_at_global_quantiles(criterion):
    x = np.arange(100.0)
    X = x[:, None]  # every node holds a run of integers: a cut's midpoint is k - 0.5
    y = np.where(x < 30, 0.0, 5.0) + np.abs(x - 62) + 0.1 * np.sin(x)
    params = {"criterion": criterion, "max_depth": 3, "split": "binary"}
    exact = fit_tree(X, y, TreeParams(**params))
    binned = fit_tree(X, y, TreeParams(**params, thresholds="bins", max_candidates=3))
    # edges 24.75, 49.5, 74.25: a cut between k - 1 and k with k - 1 <= edge < k
    allowed = {24.5, 49.5, 74.5}
    assert not set(exact.threshold[exact.feature >= 0]) <= allowed
    assert set(binned.threshold[binned.feature >= 0]) <= allowed
    assert binned.n_leaves == 4
