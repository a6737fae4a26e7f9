import numpy as np
import pytest
from scipy.stats import norm

from armrl.trees import TreeParams, fit_tree
from armrl.trees.criteria import CRITERIA, SplitContext
from armrl.trees.leaves import F_CDF_FLOOR, log_f_cdf


def test_log_f_cdf_is_the_box_probability_with_its_floor():
    r = np.array([[0.0], [0.3], [-0.3], [50.0]])
    got = log_f_cdf(r, np.full((4, 1), 0.5), np.array([0.1]))
    box = norm.cdf(r[:3, 0] + 0.1, scale=0.5) - norm.cdf(r[:3, 0] - 0.1, scale=0.5)
    np.testing.assert_allclose(np.exp(got[:3, 0]), box, rtol=1e-12)
    assert got[3, 0] == np.log(F_CDF_FLOOR)


def lingauss_data(seed, n=400, k=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2))
    left = X[:, 0] < 0.1
    Y = np.where(
        left[:, None],
        2 * X[:, :1] + 0.1 * rng.normal(size=(n, k)),
        -X[:, 1:] + 0.4 * rng.normal(size=(n, k)),
    )
    return X, Y


def test_linear_gaussian_leaf_fits_mean_and_residual_sigma():
    X, Y = lingauss_data(0)
    tree = fit_tree(X, Y[:, 0], TreeParams(criterion="log_cdf", max_depth=0, delta=0.05))
    A = np.column_stack([np.ones(len(X)), X])
    coef, *_ = np.linalg.lstsq(A, Y[:, 0], rcond=None)
    resid = Y[:, 0] - A @ coef
    np.testing.assert_allclose(tree.predict(X), A @ coef, atol=1e-10)
    np.testing.assert_allclose(tree.node_values["sigma"][0, 0], np.sqrt(np.mean(resid**2)))
    box = norm.cdf(resid + 0.05, scale=np.sqrt(np.mean(resid**2))) - norm.cdf(
        resid - 0.05, scale=np.sqrt(np.mean(resid**2))
    )
    np.testing.assert_allclose(tree.log_prob(X, Y[:, 0]), np.log(box), rtol=1e-9)


def test_multi_output_log_prob_is_the_sum_of_floored_marginals():
    X, Y = lingauss_data(1, k=2)
    Y[:, 1] *= 3
    tree = fit_tree(X, Y, TreeParams(criterion="log_cdf", max_depth=2, min_samples_leaf=20))
    assert tree.predict(X).shape == (400, 2)
    delta = tree.leaf_info["delta"]
    np.testing.assert_allclose(delta, 0.1 * Y.std(axis=0))  # default: relative to the spread
    leaf = tree.apply(X)
    resid = Y - tree.predict(X)
    sigma = tree.node_values["sigma"][leaf]
    expect = sum(log_f_cdf(resid[:, [j]], sigma[:, [j]], delta[[j]])[:, 0] for j in range(2))
    np.testing.assert_allclose(tree.log_prob(X, Y), expect)
    far = Y + 100.0
    np.testing.assert_allclose(tree.log_prob(X, far), 2 * np.log(F_CDF_FLOOR))


def test_exact_fit_leaves_use_the_variance_floor():
    X = np.linspace(0, 1, 50)[:, None]
    y = np.where(X[:, 0] < 0.5, 3 * X[:, 0], 1 - X[:, 0])
    tree = fit_tree(X, y, TreeParams(criterion="log_cdf", max_depth=1, min_samples_leaf=5))
    leaves = tree.is_leaf
    floor = 1e-3 * tree.leaf_info["delta"][0]
    np.testing.assert_allclose(tree.node_values["sigma"][leaves, 0], floor)
    assert np.all(np.isfinite(tree.log_prob(X, y))) and tree.log_prob(X, y).max() <= 0


def root_scores(X, y, delta):
    """log_cdf score (eq. 4.9) of every 20th root cut on each feature, through the criterion
    (every candidate scored: no screen)."""
    crit = CRITERIA["log_cdf"](X, y[:, None], TreeParams(criterion="log_cdf", delta=delta,
                                                          screen=0))
    scores = []
    for f in range(X.shape[1]):
        order = np.argsort(X[:, f], kind="stable")
        phi = crit.level(order, np.array([0, len(X)])).phi[:, order]
        prefix = np.concatenate([np.zeros((phi.shape[0], 1)), np.cumsum(phi, axis=1)], axis=1)
        cuts = np.arange(10, len(X) - 10, 20)
        start, end = np.zeros_like(cuts), np.full_like(cuts, len(X))
        kids = [prefix[:, cuts] - prefix[:, start], prefix[:, end] - prefix[:, cuts]]
        scores.append(crit.score(kids, SplitContext(phi, start, end, (cuts,))))
    return np.concatenate(scores)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_split_and_model_rankings_do_not_flip_when_delta_doubles(seed):
    X, Y = lingauss_data(seed)
    y = Y[:, 0]
    base = 0.1 * y.std()
    ref = root_scores(X, y, base)
    clear = np.abs(ref[:, None] - ref[None, :]) > 0.01 * np.ptp(ref)  # not near-ties
    for delta in (base / 2, 2 * base):
        other = root_scores(X, y, delta)
        flips = np.sign(other[:, None] - other[None, :]) != np.sign(ref[:, None] - ref[None, :])
        assert not np.any(flips & clear)
        assert np.argmax(other) == np.argmax(ref)
    # Models: a stump, the two-leaf tree and a deeper tree, ranked on held-out data.
    Xt, Yt = lingauss_data(seed + 10)
    rankings = []
    for d in (base / 2, base, 2 * base):
        fits = [
            fit_tree(
                X, y, TreeParams(criterion="log_cdf", delta=d, max_depth=m, min_samples_leaf=10)
            )
            for m in (0, 1, 6)
        ]
        rankings.append(np.argsort([f.log_prob(Xt, Yt[:, 0]).sum() for f in fits]).tolist())
    assert rankings[0] == rankings[1] == rankings[2]
