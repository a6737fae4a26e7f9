import numpy as np
import pytest

from armrl.errors import InputDataError, ParameterError
from armrl.trees import (
    Forest,
    ForestParams,
    Tree,
    TreeParams,
    argmax_action,
    fit_forest,
    fit_tree,
    max_and_argmax,
    q_max,
    reachable_leaves,
)

L = -1


def hand_tree(nodes):
    """Tree from rows (feature, threshold, lt, eq, gt, value); feature 0 = s, 1 = a."""
    f, t, lt, eq, gt, v = (np.array(c) for c in zip(*nodes, strict=True))
    n = len(f)
    return Tree(
        children_lt=lt,
        children_eq=eq,
        children_gt=gt,
        feature=f,
        threshold=t.astype(float),
        n_node_samples=np.ones(n, dtype=int),
        node_depth=np.zeros(n, dtype=int),
        node_values={"value": v.astype(float)[:, None]},
        leaf_info={},
        leaf_kind="constant",
        criterion="sse",
        feature_roles=("state", "action"),
        feature_names=("s", "a"),
        n_outputs=1,
        output_1d=True,
    )


# s < 0:  ternary on a at 0.5 -> 1 / 7 / 2
# s >= 0: binary on a at -0.2 -> a < -0.2: 3; a >= -0.2: (s < 0.5: 4, s >= 0.5: 10)
TREE = hand_tree(
    [
        (0, 0.0, 1, 2, 2, 0),
        (1, 0.5, 3, 4, 5, 0),
        (1, -0.2, 6, 7, 7, 0),
        (-2, np.nan, L, L, L, 1),
        (-2, np.nan, L, L, L, 7),
        (-2, np.nan, L, L, L, 2),
        (-2, np.nan, L, L, L, 3),
        (0, 0.5, 8, 9, 9, 0),
        (-2, np.nan, L, L, L, 4),
        (-2, np.nan, L, L, L, 10),
    ]
)
S = np.array([[-1.0], [0.2], [0.7]])


def test_q_max_on_a_hand_built_tree():
    np.testing.assert_array_equal(q_max(TREE, S), [7, 4, 10])
    np.testing.assert_array_equal(q_max(TREE, S, [(-1, 0.4)]), [1, 4, 10])
    np.testing.assert_array_equal(q_max(TREE, S, [(-1, -0.5)]), [1, 3, 3])


def test_argmax_action_on_a_hand_built_tree():
    a = argmax_action(TREE, S, [(-1, 1)])
    np.testing.assert_allclose(a[:, 0], [0.5, 0.4, 0.4])  # the point {0.5}; [-0.2, 1] midpoints
    a = argmax_action(TREE, S, [(-1, -0.5)])
    np.testing.assert_allclose(a[:, 0], [-0.75, -0.75, -0.75])


def test_closed_bounds_reach_a_point_box_and_empty_boxes_are_skipped():
    # Upper bound exactly at the binary threshold: a = -0.2 itself goes to ">=".
    np.testing.assert_array_equal(q_max(TREE, S, [(-1, -0.2)]), [1, 4, 10])
    np.testing.assert_allclose(argmax_action(TREE, S[2:], [(-1, -0.2)])[:, 0], [-0.2])
    # Upper bound at the ternary value: "=" is reachable, ">" (0.5, 0.5] is empty.
    pieces = reachable_leaves(TREE, S[:1], [(-1, 0.5)])
    assert sorted(pieces.node.tolist()) == [3, 4]
    np.testing.assert_array_equal(q_max(TREE, S[:1], [(-1, 0.5)]), [7])


def test_q_max_ignores_unreachable_state_children():
    pieces = reachable_leaves(TREE, np.array([[0.2]]))
    assert sorted(pieces.node.tolist()) == [6, 8]


def test_uniform_rule_stays_in_the_best_box():
    a = argmax_action(TREE, np.repeat(S[1:2], 200, axis=0), [(-1, 1)], rule="uniform", rng=0)
    assert a.min() >= -0.2 and a.max() <= 1 and np.ptp(a) > 0.5
    same = argmax_action(TREE, np.repeat(S[1:2], 200, axis=0), [(-1, 1)], rule="uniform", rng=0)
    np.testing.assert_array_equal(a, same)


def brute_force_q_max(model, S, bounds):
    """max over every action split point, the midpoints between them and the bounds."""
    trees = model.trees if isinstance(model, Forest) else [model]
    t = np.unique(np.concatenate([tr.threshold[tr.feature == 2] for tr in trees]))
    lo, hi = bounds if bounds is not None else (t[0] - 1, t[-1] + 1)
    cand = np.concatenate([t, t[:-1] / 2 + t[1:] / 2, [lo, hi]])
    cand = np.unique(cand[(cand >= lo) & (cand <= hi)])
    X = np.column_stack([np.repeat(S, len(cand), axis=0), np.tile(cand, len(S))])
    q = model.predict(X).reshape(len(S), len(cand))
    return q.max(axis=1), cand[np.argmax(q, axis=1)]


def qdata(seed, n=600, discrete_action=False):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 3))
    if discrete_action:
        X[:, 2] = rng.integers(-2, 3, n) / 2
    y = np.sin(3 * X[:, 0]) - (X[:, 2] - 0.4 * X[:, 1]) ** 2 + 0.1 * rng.normal(size=n)
    return X, y, rng.uniform(-1, 1, size=(50, 2))


ROLES = ("state", "state", "action")


@pytest.mark.parametrize("split", ["binary", "ternary"])
@pytest.mark.parametrize("bounds", [None, (-1.0, 1.0), (-0.3, 0.45)])
def test_tree_q_max_equals_brute_force_over_every_split_point(split, bounds):
    X, y, S = qdata(0, discrete_action=split == "ternary")
    tree = fit_tree(X, y, TreeParams(max_depth=10, min_samples_leaf=3, split=split), roles=ROLES)
    if split == "ternary":
        assert np.any(tree.children_eq != tree.children_gt)
    b = None if bounds is None else [bounds]
    expect, _ = brute_force_q_max(tree, S, bounds)
    np.testing.assert_allclose(q_max(tree, S, b), expect, rtol=0, atol=1e-12)
    if bounds is not None:
        a = argmax_action(tree, S, b)
        assert np.all((a >= bounds[0]) & (a <= bounds[1]))
        np.testing.assert_allclose(tree.predict(np.column_stack([S, a])), expect, atol=1e-12)


@pytest.mark.parametrize("bounds", [None, (-1.0, 1.0), (-0.3, 0.45)])
@pytest.mark.parametrize("rule", ["midpoint", "uniform"])
def test_forest_q_max_is_exact_over_merged_intervals(bounds, rule):
    X, y, S = qdata(1, discrete_action=True)
    params = ForestParams(
        n_estimators=4, tree=TreeParams(splitter="random", max_depth=8, min_samples_leaf=3)
    )
    forest = fit_forest(X, y, params, roles=ROLES, seed=3)
    b = None if bounds is None else [bounds]
    expect, _ = brute_force_q_max(forest, S, bounds)
    np.testing.assert_allclose(q_max(forest, S, b), expect, atol=1e-12)
    if bounds is not None:
        a = argmax_action(forest, S, b, rule=rule, rng=0)
        assert np.all((a >= bounds[0]) & (a <= bounds[1]))
        np.testing.assert_allclose(forest.predict(np.column_stack([S, a])), expect, atol=1e-12)


def test_forest_of_hand_built_trees_finds_a_point_maximum():
    # Mean of the two trees at s = -1: a < 0.5 -> (1+3)/2, a == 0.5 -> (7+3)/2, a > 0.5 -> ...
    other = hand_tree([(1, 0.9, 1, 2, 2, 0), (-2, np.nan, L, L, L, 3), (-2, np.nan, L, L, L, 0)])
    forest = Forest([TREE, other])
    np.testing.assert_allclose(q_max(forest, S[:1], [(-1, 1)]), [5.0])
    np.testing.assert_allclose(argmax_action(forest, S[:1], [(-1, 1)]), [[0.5]])
    np.testing.assert_allclose(q_max(forest, S[1:], [(-1, 1)]), [3.5, 6.5])
    np.testing.assert_allclose(argmax_action(forest, S[1:], [(-1, 1)])[:, 0], [0.35, 0.35])


def test_q_max_rejects_bad_requests():
    with pytest.raises(ParameterError, match="bounds"):
        argmax_action(TREE, S, None)
    with pytest.raises(ParameterError, match="bounds"):
        q_max(TREE, S, [(1, -1)])
    with pytest.raises(InputDataError, match="shape"):
        q_max(TREE, np.zeros((3, 2)))
    with pytest.raises(ParameterError, match="rule"):
        argmax_action(TREE, S, [(-1, 1)], rule="best")
    X, y, _ = qdata(2, n=100)
    linear = fit_tree(X, y, TreeParams(criterion="r2", max_depth=2), roles=ROLES)
    with pytest.raises(ParameterError, match="constant-leaf"):
        q_max(linear, np.zeros((1, 2)))


def test_forest_of_ternary_trees_merges_point_boxes_exactly():
    X, y, S = qdata(4, discrete_action=True)
    rng = np.random.default_rng(0)
    params = TreeParams(max_depth=8, min_samples_leaf=3, split="ternary")
    trees = [fit_tree(X[i], y[i], params, roles=ROLES)
             for i in (rng.choice(len(X), len(X)) for _ in range(3))]
    assert any(np.any(t.children_eq != t.children_gt) for t in trees)
    forest = Forest(trees)
    for bounds in [(-1.0, 1.0), (0.0, 0.0), (-0.5, 0.25)]:
        expect, _ = brute_force_q_max(forest, S, bounds)
        np.testing.assert_allclose(q_max(forest, S, [bounds]), expect, atol=1e-12)
        a = argmax_action(forest, S, [bounds])
        np.testing.assert_allclose(forest.predict(np.column_stack([S, a])), expect, atol=1e-12)


@pytest.mark.slow
def test_two_action_tree_q_max_equals_brute_force_over_the_grid_of_split_points():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, size=(800, 4))
    X[:, 3] = rng.integers(-2, 3, 800) / 2
    y = X[:, 0] - (X[:, 2] - 0.5 * X[:, 1]) ** 2 - (X[:, 3] + 0.3) ** 2
    tree = fit_tree(X, y, TreeParams(max_depth=9, min_samples_leaf=3),
                    roles=("state", "state", "action", "action"))
    bounds = [(-1.0, 1.0), (-0.75, 1.0)]
    axes = []
    for f, (lo, hi) in zip((2, 3), bounds, strict=True):
        t = np.unique(tree.threshold[tree.feature == f])
        cand = np.concatenate([t, t[:-1] / 2 + t[1:] / 2, [lo, hi]])
        axes.append(np.unique(cand[(cand >= lo) & (cand <= hi)]))
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(2, -1).T
    S = rng.uniform(-1, 1, size=(30, 2))
    X_all = np.column_stack([np.repeat(S, len(grid), axis=0), np.tile(grid, (len(S), 1))])
    expect = tree.predict(X_all).reshape(len(S), len(grid)).max(axis=1)
    np.testing.assert_allclose(q_max(tree, S, bounds), expect, atol=1e-12)
    a = argmax_action(tree, S, bounds)
    np.testing.assert_allclose(tree.predict(np.column_stack([S, a])), expect, atol=1e-12)


def test_max_and_argmax_is_q_max_and_argmax_action_from_one_walk():
    X, y, S = qdata(2, discrete_action=True)
    tree = fit_tree(X, y, TreeParams(max_depth=8, min_samples_leaf=3), roles=ROLES)
    forest = fit_forest(X, y, ForestParams(n_estimators=3, tree=TreeParams(
        splitter="random", max_depth=8, min_samples_leaf=3)), roles=ROLES, seed=0)
    for model in (tree, forest):
        q, a = max_and_argmax(model, S, [(-1, 1)])
        np.testing.assert_array_equal(q, q_max(model, S, [(-1, 1)]))
        np.testing.assert_array_equal(a, argmax_action(model, S, [(-1, 1)]))
        np.testing.assert_allclose(model.predict(np.column_stack([S, a])), q, atol=1e-12)


def test_a_deep_chain_of_ternary_action_splits_whatever_its_stored_depths():
    # a < k / 8 -> leaf k, a == k / 8 -> leaf, a > k / 8 -> next split; node_depth all 0
    rows, k = [], 0
    for k in range(6):
        base = len(rows)
        rows.append((1, k / 8, base + 1, base + 2, base + 3, 0))
        rows += [(-2, np.nan, L, L, L, k), (-2, np.nan, L, L, L, 10 + k)]
    rows.append((-2, np.nan, L, L, L, 5.5))
    tree = hand_tree(rows)
    q, a = max_and_argmax(tree, np.zeros((4, 1)), [(-1.0, 1.0)])
    np.testing.assert_array_equal(q, 15.0)
    np.testing.assert_array_equal(a[:, 0], 5 / 8)  # the point box {5/8}
    np.testing.assert_array_equal(q_max(Forest([tree, tree]), np.zeros((2, 1)), [(-1, 1)]), 15.0)


def test_forest_ties_go_to_the_smallest_action():
    trees = [hand_tree([(1, t, 1, 2, 2, 0), (-2, np.nan, L, L, L, lo), (-2, np.nan, L, L, L, hi)])
             for t, lo, hi in ((0.0, 0.5, 0.0), (0.5, -0.5, 2.6), (0.5, 1.6, -1.0))]
    forest = Forest(trees)  # cells a < 0, [0, 0.5), >= 0.5: means 1.6/3, 1.1/3, 1.6/3
    np.testing.assert_allclose(argmax_action(forest, np.zeros((1, 1)), [(-1, 1)]), [[-0.5]])


def test_an_empty_batch_of_states_gives_empty_answers():
    q, a = max_and_argmax(TREE, np.zeros((0, 1)), [(-1, 1)])
    assert q.shape == (0,) and a.shape == (0, 1)


@pytest.mark.parametrize("split", ["binary", "ternary"])
@pytest.mark.parametrize("bounds", [(-1.0, 1.0), (-0.3, 0.45), (0.2, 0.2), (-5.0, 5.0)])
def test_the_forest_line_walk_agrees_with_the_box_walk_of_each_tree(split, bounds):
    """A forest of one tree goes through the one-action-dimension walk
    (armrl.trees.line); the tree alone through the general box walk: the same maximum
    (actions on thresholds and point bounds included)."""
    rng = np.random.default_rng(5)
    X = np.round(rng.uniform(-1, 1, size=(400, 3)), 1)
    y = np.sin(3 * X[:, 0]) + X[:, 1] * X[:, 2] + 0.1 * rng.normal(size=400)
    tree = fit_tree(X, y, TreeParams(split=split, min_samples_leaf=3), roles=ROLES, rng=1)
    S = np.vstack([X[:, :2], rng.uniform(-1.2, 1.2, size=(300, 2))])
    np.testing.assert_array_equal(q_max(Forest([tree]), S, [bounds]), q_max(tree, S, [bounds]))


@pytest.mark.parametrize("n_jobs", [2, 3])
def test_forest_q_max_and_argmax_are_the_same_for_any_number_of_threads(n_jobs):
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(600, 3))
    y = np.sin(3 * X[:, 0]) + X[:, 1] * X[:, 2]
    forest = fit_forest(X, y, ForestParams(n_estimators=4, tree=TreeParams(
        splitter="random", split="binary", min_samples_leaf=3)), roles=ROLES, seed=0)
    S = rng.uniform(-1, 1, size=(1100, 2))  # five chunks of rows
    one = max_and_argmax(forest, S, [(-1.0, 1.0)])
    many = max_and_argmax(forest, S, [(-1.0, 1.0)], n_jobs=n_jobs)
    for a, b in zip(one, many, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(q_max(forest, S, [(-1.0, 1.0)], n_jobs=n_jobs), one[0])


def random_hand_tree(rng, depth=4):
    """A hand-built tree on (s, a) whose thresholds repeat along paths (-0.5, 0, 0.5),
    binary and ternary nodes mixed: every tie between a threshold and a box end."""
    nodes = []

    def grow(d):
        i = len(nodes)
        nodes.append(None)
        if d == 0 or rng.random() < 0.2:
            nodes[i] = (-2, np.nan, L, L, L, int(rng.integers(0, 9)))
            return i
        f, t = int(rng.integers(0, 2)), float(rng.choice([-0.5, 0.0, 0.5]))
        lt, eq = grow(d - 1), grow(d - 1)
        gt = grow(d - 1) if rng.random() < 0.5 else eq  # eq == gt: a binary node
        nodes[i] = (f, t, lt, eq, gt, 0)
        return i

    grow(depth)
    return hand_tree(nodes)


@pytest.mark.parametrize("seed", range(40))
def test_the_line_walk_agrees_with_the_box_walk_on_ties_at_box_ends(seed):
    rng = np.random.default_rng(seed)
    tree = random_hand_tree(rng)
    S = np.array([[-0.5], [-0.2], [0.0], [0.5], [0.7]])
    for bounds in [(-1.0, 1.0), (-0.5, 0.5), (0.0, 0.0), (-0.5, 0.0), (0.5, 0.5)]:
        want = max_and_argmax(tree, S, [bounds])
        got = max_and_argmax(Forest([tree]), S, [bounds])
        np.testing.assert_array_equal(got[0], want[0])
