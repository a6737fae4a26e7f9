"""The screened log_cdf split search (``TreeParams.screen``): eq. 4.9 on the few candidates
the Gram statistics rank first, the same trees as the search over every candidate."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ParameterError
from armrl.trees import TreeParams, fit_tree
from armrl.trees.criteria import CRITERIA, SplitContext, top_per_node
from armrl.trees.leaves import expected_log_f_cdf, log_f_cdf
from tests.trees.test_leaves import lingauss_data


@pytest.mark.parametrize("ratio", [0.05, 0.3, 1.0, 3.0])
def test_expected_log_f_cdf_is_the_mean_over_gaussian_residuals(ratio):
    z = np.random.default_rng(0).normal(size=400_000)
    mc = log_f_cdf(z[:, None], np.ones((len(z), 1)), np.array([ratio])).mean()
    assert expected_log_f_cdf(np.array([ratio]))[0] == pytest.approx(mc, abs=5e-3)


def test_expected_log_f_cdf_limits():
    wide, narrow = expected_log_f_cdf(np.array([1e4, 1e-4]))
    assert wide == pytest.approx(0.0, abs=1e-12)  # the box holds every residual
    # a box small against sigma: log(2 t pdf(z)), whose mean is log(2t) - 1/2 - log(2 pi)/2
    assert narrow == pytest.approx(np.log(2e-4) - 0.5 - 0.5 * np.log(2 * np.pi), abs=1e-6)


def test_top_per_node_by_hand():
    values = np.array([3.0, 1.0, 2.0, 5.0, 0.0, 4.0, 4.0])
    node = np.array([0, 0, 0, 1, 1, 1, 1])
    np.testing.assert_array_equal(top_per_node(values, node, 2), [0, 2, 3, 5])
    assert top_per_node(values, node, 4) is None  # every index: no subset
    assert top_per_node(values, node, 0) is None  # 0: no limit


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.floats(-1e6, 1e6)), min_size=1, max_size=40),
       st.integers(1, 5))
def test_top_per_node_keeps_each_nodes_largest(rows, k):
    rows.sort(key=lambda r: r[0])
    node = np.array([r[0] for r in rows])
    values = np.array([r[1] for r in rows])
    keep = top_per_node(values, node, k)
    keep = np.arange(len(rows)) if keep is None else keep
    for n in np.unique(node):
        mine = np.flatnonzero(node == n)
        kept = np.intersect1d(keep, mine)
        assert len(kept) == min(k, len(mine))
        dropped = np.setdiff1d(mine, kept)
        if len(dropped):
            assert values[kept].min() >= values[dropped].max()


def root_candidates(X, Y, screen):
    """Scores of every root cut on feature 0 through the criterion."""
    crit = CRITERIA["log_cdf"](X, Y, TreeParams(criterion="log_cdf", screen=screen))
    order = np.argsort(X[:, 0], kind="stable")
    phi = crit.level(order, np.array([0, len(X)])).phi[:, order]
    prefix = np.concatenate([np.zeros((phi.shape[0], 1)), np.cumsum(phi, axis=1)], axis=1)
    cuts = np.arange(10, len(X) - 10)
    start, end = np.zeros_like(cuts), np.full_like(cuts, len(X))
    kids = [prefix[:, cuts] - prefix[:, start], prefix[:, end] - prefix[:, cuts]]
    return crit, kids, crit.score(kids, SplitContext(phi, start, end, (cuts,)))


def test_screen_scores_its_top_candidates_exactly_and_drops_the_rest():
    X, Y = lingauss_data(3)
    _, _, exact = root_candidates(X, Y, screen=0)
    crit, kids, screened = root_candidates(X, Y, screen=5)
    kept = np.flatnonzero(np.isfinite(screened))
    assert len(kept) == 5
    np.testing.assert_array_equal(screened[kept], exact[kept])
    predicted = crit.predicted(kids, [crit.fit(k) for k in kids])
    assert predicted[kept].min() >= np.delete(predicted, kept).max()
    assert np.argmax(screened) == np.argmax(exact)  # the true best was among them


@pytest.mark.parametrize(("seed", "k"), [(0, 1), (1, 2), (2, 1)])
def test_screened_trees_are_the_trees_of_every_candidate(seed, k):
    X, Y = lingauss_data(seed, n=600, k=k)
    for thresholds in ("auto", "exact"):
        trees = [fit_tree(X, Y, TreeParams(criterion="log_cdf", max_depth=6, screen=screen,
                                           min_samples_leaf=10, thresholds=thresholds))
                 for screen in (4, 0)]
        np.testing.assert_array_equal(trees[0].feature, trees[1].feature)
        np.testing.assert_array_equal(trees[0].threshold, trees[1].threshold)
        np.testing.assert_array_equal(trees[0].node_values["sigma"],
                                      trees[1].node_values["sigma"])


def test_screen_is_recorded_for_log_cdf_only_and_checked():
    assert TreeParams(criterion="log_cdf").to_dict()["screen"] == 64
    assert "screen" not in TreeParams(criterion="r2").to_dict()
    with pytest.raises(ParameterError, match="screen"):
        TreeParams(criterion="log_cdf", screen=-1)
