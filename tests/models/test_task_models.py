import numpy as np
import pytest
from scipy.stats import norm

from armrl.envs import make_env
from armrl.io.transitions import Transitions
from armrl.models import ModelParams, fit_model
from armrl.rl.rollout import sample_random


def batch(s, a, s2, r=None):
    n = len(s)
    return Transitions(episode=np.zeros(n), step=np.arange(n), s=s, a=a, s2=s2,
                       r=np.full(n, np.nan) if r is None else r, terminated=np.zeros(n, bool),
                       truncated=np.zeros(n, bool), state_names=("x", "v"), action_names=("u",))


def known_linear_gaussian():
    rng = np.random.default_rng(0)
    s, a = rng.normal(size=(500, 2)), rng.normal(size=(500, 1))
    r = 2 * s[:, 0] - a[:, 0] + rng.choice([-0.3, 0.3], size=500)
    return s, a, r


def test_the_thesis_score_and_baseline_of_a_known_linear_gaussian():
    s, a, r = known_linear_gaussian()
    model = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg", score="f_cdf"))
    design = np.column_stack([s, a, np.ones(500)])
    beta = np.linalg.lstsq(design, r, rcond=None)[0]
    sigma = np.sqrt(np.mean((r - design @ beta) ** 2))
    delta = 0.1 * r.std()  # the documented default box half-width
    res = r - design @ beta
    ll = np.log(np.maximum(norm.cdf(res + delta, 0, sigma) - norm.cdf(res - delta, 0, sigma),
                           1e-20))
    assert model.baseline == pytest.approx(ll.mean(), rel=1e-9)
    assert model.reject_below == pytest.approx(np.percentile(ll, 30), rel=1e-9)
    assert model.score(batch(s, a, s, r)) == pytest.approx(0.0, abs=1e-12)
    shifted = batch(s, a, s, r + 1.0)  # a different reward: far less likely
    assert model.score(shifted) < -1.0


def noisy_linear_gaussian():
    rng = np.random.default_rng(2)
    s, a = rng.normal(size=(500, 2)), rng.normal(size=(500, 1))
    return s, a, 2 * s[:, 0] - a[:, 0] + 0.3 * rng.normal(size=500)


def by_hand(s, a, y):
    """Least-squares residuals of y on [s, a, 1] and their ML sigma."""
    design = np.column_stack([s, a, np.ones(len(y))])
    res = y - design @ np.linalg.lstsq(design, y, rcond=None)[0]
    return res, np.sqrt(np.mean(res ** 2))


def test_the_gaussian_score_of_a_reward_model_by_hand():
    """Clipped mean: log densities below the training 1st percentile count as it."""
    s, a, r = noisy_linear_gaussian()
    model = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg"))
    res, sigma = by_hand(s, a, r)
    ll = norm.logpdf(res, 0, sigma)
    clip = np.percentile(ll, 1)
    assert model.score_kind == "gaussian" and model.sigma_min == (pytest.approx(0.01 * r.std()),)
    assert model.clip_below == pytest.approx(clip, rel=1e-9)
    assert model.baseline == pytest.approx(np.maximum(ll, clip).mean(), rel=1e-9)
    assert model.reject_below == pytest.approx(np.percentile(ll, 30), rel=1e-9)
    assert model.score(batch(s, a, s, r)) == pytest.approx(0.0, abs=1e-9)
    shifted = np.maximum(norm.logpdf(res + 0.3, 0, sigma), clip).mean()
    assert model.score(batch(s, a, s, r + 0.3)) == pytest.approx(
        shifted - model.baseline, rel=1e-9)
    # where f_CDF's box saturates the Gaussian does not: 1 sigma costs about 0.5 nats
    assert model.score(batch(s, a, s, r + sigma)) < -0.4


def test_the_gaussian_score_of_a_transition_model_by_hand():
    """Median log density minus the training median, summed over the outputs."""
    s, a, y = noisy_linear_gaussian()
    s2 = np.column_stack([y, -y])  # two outputs, same residuals up to sign
    model = fit_model(batch(s, a, s2), "transition", ModelParams(model="lg"))
    res, sigma = by_hand(s, a, y)
    ll = 2 * norm.logpdf(res, 0, sigma)
    assert model.baseline == pytest.approx(np.median(ll), rel=1e-9)
    moved = batch(s, a, s2 + 0.2)
    expected = np.median(norm.logpdf(res + 0.2, 0, sigma) + norm.logpdf(-res + 0.2, 0, sigma))
    assert model.score(moved) == pytest.approx(expected - np.median(ll), rel=1e-9)


def test_the_gaussian_floor_bounds_an_exact_fit():
    """An exact fit (sigma 0) scores with sigma = density_floor x the output's sd."""
    rng = np.random.default_rng(4)
    s, a = rng.normal(size=(300, 2)), rng.normal(size=(300, 1))
    r = s[:, 0] + a[:, 0]
    s2 = np.column_stack([r, r])
    model = fit_model(batch(s, a, s2), "transition", ModelParams(model="lg", density_floor=0.1))
    floor = 0.1 * r.std()
    assert model.sigma_min == (pytest.approx(floor), pytest.approx(floor))
    assert model.score(batch(s, a, s2 + floor)) == pytest.approx(-1.0, abs=1e-6)  # 2 x 0.5


def test_a_model_saved_before_the_gaussian_score_scores_with_f_cdf():
    s, a, r = known_linear_gaussian()
    model = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg", score="f_cdf"))
    old = model.to_data()
    del old["score"], old["sigma_min"]
    again = type(model).from_data(old)
    assert again.score_kind == "f_cdf"
    assert again.assess(batch(s, a, s, r + 0.2)) == model.assess(batch(s, a, s, r + 0.2))


def test_best_subset_drops_the_pure_noise_input():
    rng = np.random.default_rng(1)
    s, a = rng.normal(size=(800, 2)), rng.normal(size=(800, 1))
    r = 3 * s[:, 0] + 2 * a[:, 0] + 0.05 * rng.normal(size=800)  # s_v is pure noise
    model = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg", inputs=2))
    assert model.params["inputs"] == ["s_x", "a_u"]
    one = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg", inputs=1))
    assert one.params["inputs"] == ["s_x"]


@pytest.mark.slow
def test_a_far_task_is_rejected_and_the_same_task_is_not():
    def arm(k, seed):
        env = make_env("arm", resistance=k, goal=0.0792)
        return sample_random(env, 1500, np.random.default_rng(seed))

    model = fit_model(arm(0.0, 1), "transition", ModelParams())  # depth-3 tree
    assert not model.rejects(arm(0.0, 2))
    assert model.rejects(arm(3.0, 2))
    same, far = arm(0.0, 2), arm(3.0, 2)
    assert model.margin(same) > 0 > model.margin(far)  # what bias.parquet logs
    assert model.margin(far) == pytest.approx(
        np.median(model.log_likelihood(far)) - model.reject_below)
    assert model.score(arm(0.0, 2)) > model.score(arm(3.0, 2)) + 2


def test_the_median_test_rejects_only_when_most_of_a_batch_is_unlikely():
    # §7.2 compares the batch's median log-likelihood with the 30th percentile of the
    # training ones, so it rejects only when more than half the batch is below that
    # percentile: with the rest of the batch like the training data, when more than 2/7
    # of it is far off.  A reward far off on 20% of the batch passes (while its score is
    # very low); off on 40%, it does not.
    rng = np.random.default_rng(3)
    s, a = rng.uniform(size=(2000, 2)), rng.uniform(size=(2000, 1))
    r = s[:, 0] - a[:, 0] + 0.1 * rng.normal(size=2000)
    model = fit_model(batch(s, a, s, r), "reward", ModelParams(model="lg", score="f_cdf"))
    for share, rejected in ((0.2, False), (0.4, True)):
        far = r + np.where(np.arange(2000) < share * 2000, 2.0, 0.0)
        assert model.rejects(batch(s, a, s, far)) is rejected
        assert model.score(batch(s, a, s, far)) < -5


def test_reward_models_need_known_rewards():
    from armrl.errors import InputDataError

    rng = np.random.default_rng(0)
    s = rng.normal(size=(50, 2))
    with pytest.raises(InputDataError, match="column 'r'"):
        fit_model(batch(s, s[:, :1], s), "reward", ModelParams())


def test_an_lg_tree_models_screen_reaches_its_tree():
    """ModelParams.screen is the lg-tree's split search (0: every candidate); unset, the
    tree engine's default, and its trees are recorded with it."""
    env = make_env("arm", resistance=1.0, goal=0.0792)
    tr = sample_random(env, 800, np.random.default_rng(0))
    for screen, recorded in ((None, 64), (0, 0), (3, 3)):
        model = fit_model(tr, "transition", ModelParams(screen=screen))
        assert model.tree.params["screen"] == recorded
