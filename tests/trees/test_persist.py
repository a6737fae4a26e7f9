import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ArtifactError
from armrl.io.artifacts import save_artifact
from armrl.trees import ForestParams, TreeParams, fit_forest, fit_tree, load_tree, save_tree

CRITERIA = ["sse", "r2", "log_cdf", "gini"]


def assert_same_tree(a, b):
    for name in ("children_lt", "children_eq", "children_gt", "feature", "n_node_samples"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.threshold, b.threshold)  # NaN at leaves compare equal
    for key, value in a.node_values.items():
        np.testing.assert_array_equal(value, b.node_values[key])
    assert (a.feature_roles, a.leaf_kind, a.params) == (b.feature_roles, b.leaf_kind, b.params)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    criterion=st.sampled_from(CRITERIA),
    n=st.integers(5, 80),
    split=st.sampled_from(["binary", "ternary"]),
)
def test_save_load_round_trip_is_exact(tmp_path_factory, seed, criterion, n, split):
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(n, 2)), 1)
    y = rng.integers(0, 3, n) if criterion == "gini" else rng.normal(size=n)
    tree = fit_tree(
        X, y, TreeParams(criterion=criterion, split=split, max_depth=4), roles=("state", "action")
    )
    path = tmp_path_factory.mktemp("t") / "tree.joblib"
    save_tree(path, tree)
    back = load_tree(path)
    assert_same_tree(tree, back)
    np.testing.assert_array_equal(back.predict(X), tree.predict(X))


def test_forest_round_trip_and_kind_check(tmp_path):
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(100, 2)), rng.normal(size=100)
    forest = fit_forest(X, y, ForestParams(n_estimators=3), seed=1)
    save_tree(tmp_path / "f.joblib", forest)
    back = load_tree(tmp_path / "f.joblib")
    np.testing.assert_array_equal(back.predict(X), forest.predict(X))
    save_artifact(tmp_path / "p.joblib", {"x": 1}, kind="policy")
    with pytest.raises(ArtifactError, match="expected"):
        load_tree(tmp_path / "p.joblib")
    save_artifact(tmp_path / "bad.joblib", {"format": 1}, kind="tree")
    with pytest.raises(ArtifactError, match="malformed"):
        load_tree(tmp_path / "bad.joblib")


def test_describe_names_depth_leaves_and_top_split():
    x = np.repeat(np.arange(10.0), 8)
    tree = fit_tree(
        np.column_stack([x, -x]),
        np.where(x == 6, 10.0, 0.0),
        TreeParams(max_depth=2),
        feature_names=("pos", "force"),
        roles=("state", "action"),
    )
    text = tree.describe()
    assert "depth 1, 3 leaves, 4 nodes, 80 samples" in text
    assert "split on pos at 6" in text and "pos == 6" in text
