"""A forest's Q-MAX over several action dimensions: coordinate ascent, each step the exact
one-dimension search (:func:`armrl.trees.qmax.coordinate_ascent`)."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ParameterError
from armrl.trees import Forest, ForestParams, TreeParams, fit_forest, fit_tree, max_and_argmax
from armrl.trees.qmax import coordinate_ascent, join_features

ROLES = ["state", "action", "action"]
BOUNDS = np.array([[-1.0, 1.0], [-2.0, 0.5]])


def separable_forest(seed: int) -> Forest:
    """Trees that each split on one action only (the other action's column constant while
    they were fitted): the forest's mean is a sum of a function of (s, a1) and one of (s, a2)."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(-1, 1, 400)
    a1, a2 = rng.uniform(-1, 1, 400), rng.uniform(-2, 0.5, 400)
    trees = []
    for k in range(4):
        free = k % 2  # which action this tree may split on
        X = np.column_stack([s, a1 if free == 0 else np.zeros(400),
                             a2 if free == 1 else np.zeros(400)])
        y = np.sin(3 * a1 + s) if free == 0 else np.cos(2 * a2 - s) + 0.3 * a2
        trees.append(fit_tree(X, y + 0.1 * rng.normal(size=400),
                              TreeParams(splitter="random", split="binary", max_depth=6),
                              roles=ROLES, rng=rng))
    return Forest(trees)


def candidates(forest: Forest, j: int) -> np.ndarray:
    """Every threshold of action j, the midpoints between them and the bounds: a set
    holding a point of every cell of a piecewise-constant function of a_j."""
    t = np.concatenate([tr.threshold[tr.feature == j + 1] for tr in forest.trees])
    pts = np.unique(np.r_[BOUNDS[j], t[(t >= BOUNDS[j, 0]) & (t <= BOUNDS[j, 1])]])
    return np.unique(np.r_[pts, (pts[1:] + pts[:-1]) / 2])


def brute_force(forest: Forest, S: np.ndarray) -> np.ndarray:
    grid = np.array(list(itertools.product(candidates(forest, 0), candidates(forest, 1))))
    X = np.column_stack([np.repeat(S, len(grid), axis=0), np.tile(grid, (len(S), 1))])
    return forest.predict(X).reshape(len(S), len(grid)).max(axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_separable_forest_reaches_the_global_maximum(seed):
    forest = separable_forest(seed)
    S = np.linspace(-1, 1, 25)[:, None]
    q, a = max_and_argmax(forest, S, BOUNDS)
    np.testing.assert_allclose(q, brute_force(forest, S), rtol=0, atol=1e-12)
    assert np.all((a >= BOUNDS[:, 0]) & (a <= BOUNDS[:, 1]))


def noisy_forest(seed: int, n_trees: int = 5, roles=None) -> Forest:
    """Extra-trees on a non-separable Q of one state and two actions, in ``roles``' order."""
    roles = roles or ROLES
    rng = np.random.default_rng(seed)
    cols = {"state": [rng.uniform(-1, 1, 300)],
            "action": [rng.uniform(-1, 1, 300), rng.uniform(-2, 0.5, 300)]}
    s, a1, a2 = cols["state"][0], *cols["action"]
    y = np.sin(3 * a1 * a2) + s * a1 + 0.1 * rng.normal(size=300)
    order = iter(cols["action"])
    X = np.column_stack([s if r == "state" else next(order) for r in roles])
    return fit_forest(X, y, ForestParams(n_estimators=n_trees), roles=roles, seed=seed)


def line_candidates(forest: Forest, j: int) -> np.ndarray:
    """A point in every cell of action j along any line (its thresholds in every tree, the
    midpoints between them, the bounds)."""
    feature = forest.trees[0].action_features[j]
    t = np.concatenate([tr.threshold[tr.feature == feature] for tr in forest.trees])
    pts = np.unique(np.r_[BOUNDS[j], t[(t >= BOUNDS[j, 0]) & (t <= BOUNDS[j, 1])]])
    return np.unique(np.r_[pts, (pts[1:] + pts[:-1]) / 2])


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([ROLES, ["action", "state", "action"]]))
def test_no_single_action_can_improve_the_result_and_the_value_is_the_forests(seed, roles):
    forest = noisy_forest(seed, roles=roles)
    S = np.random.default_rng(seed).uniform(-1, 1, (30, 1))
    q, a = max_and_argmax(forest, S, BOUNDS)
    tree = forest.trees[0]
    np.testing.assert_array_equal(q, forest.predict(join_features(tree, S, a)))
    centre = forest.predict(join_features(tree, S, np.tile(BOUNDS.mean(axis=1), (30, 1))))
    assert np.all(q >= centre)  # ascent from the centre never loses value
    for j in range(2):  # brute force along each action's line, the other action held
        pts = line_candidates(forest, j)
        A = np.repeat(a, len(pts), axis=0)
        A[:, j] = np.tile(pts, len(S))
        along = forest.predict(join_features(tree, np.repeat(S, len(pts), axis=0), A))
        best = along.reshape(len(S), len(pts)).max(axis=1)
        np.testing.assert_allclose(best, q, rtol=1e-12, atol=1e-12)


def test_coordinate_ascent_is_the_same_for_any_n_jobs():
    forest = noisy_forest(4, n_trees=8)
    S = np.random.default_rng(0).uniform(-1, 1, (700, 1))
    one = coordinate_ascent(forest, S, BOUNDS[:, 0], BOUNDS[:, 1], n_jobs=1)
    np.testing.assert_array_equal(one, coordinate_ascent(forest, S, BOUNDS[:, 0],
                                                         BOUNDS[:, 1], n_jobs=2))


def test_several_action_dimensions_need_bounds_and_the_midpoint_rule():
    forest = noisy_forest(0)
    S = np.zeros((2, 1))
    with pytest.raises(ParameterError, match="bounds"):
        max_and_argmax(forest, S, None)
    with pytest.raises(ParameterError, match="midpoint"):
        max_and_argmax(forest, S, BOUNDS, rule="uniform")
