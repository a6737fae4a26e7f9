import dataclasses

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.irl import (
    IRLParams,
    fit_irl,
    heuristic_expert_preference,
    inverse_bellman,
    score_agreement,
)
from armrl.irl.algorithms import Context, _tree_params
from armrl.irl.logistic import fit_logistic
from armrl.irl.scores import GaussianTreeScore
from armrl.params import params_dict
from armrl.rl.reward import LinearReward, load_reward, save_reward
from armrl.rl.rollout import sample_random
from armrl.trees import Tree, TreeParams, fit_tree


class TableScore:
    """A hand-made score over 3 states (0, 1, 2) and 2 actions (0, 1)."""

    Q = np.array([[0.9, 0.1], [0.3, 0.7], [0.5, 0.5]])

    def q(self, s, a):
        return self.Q[s[:, 0].astype(int), a[:, 0].astype(int)]

    def q_best(self, s):
        return self.Q[s[:, 0].astype(int)].max(axis=1)


def test_inverse_bellman_on_a_three_state_example():
    s = np.array([[0], [1], [2]])
    a = np.array([[0], [1], [1]])
    s2 = np.array([[1], [2], [0]])
    terminated = np.array([False, False, True])
    r_hat = inverse_bellman(TableScore(), s, a, s2, terminated, gamma=0.5)
    # r = Q(s, a) - gamma * max_a' Q(s', a'); no bootstrap at the terminal transition
    np.testing.assert_allclose(r_hat, [0.9 - 0.5 * 0.7, 0.7 - 0.5 * 0.5, 0.5])


def test_score_agreement_on_the_three_state_example():
    """r_hat = Q(s, a) - Q(s, pi_C(s)): the inverse Bellman r_hat of the same transitions
    minus F = Q(s, pi_C(s)) - gamma Q(s', pi_C(s')) (zero bootstrap at the terminal one),
    a potential-based shaping term."""
    s = np.array([[0], [1], [2]])
    a = np.array([[0], [0], [1]])
    s2 = np.array([[1], [2], [0]])
    terminated = np.array([False, False, True])
    agreement = score_agreement(TableScore(), s, a)
    np.testing.assert_allclose(agreement, [0.9 - 0.9, 0.3 - 0.7, 0.5 - 0.5])
    best = TableScore().Q.max(axis=1)
    shaping = best[s[:, 0]] - 0.5 * np.where(terminated, 0.0, best[s2[:, 0]])
    np.testing.assert_allclose(inverse_bellman(TableScore(), s, a, s2, terminated, 0.5),
                               agreement + shaping)


def test_heuristic_expert_preference_by_hand():
    s = np.array([[0.0], [1.0], [2.0]])
    a = np.array([[1.0], [-1.0], [1.0]])
    r_hat = np.array([0.5, -0.2, 0.1])
    expert_s, expert_a = s[:2], a[:2]  # the third row is a random transition
    s_all, a_all, r_all = heuristic_expert_preference(s, a, r_hat, expert_s, expert_a,
                                                      np.array([-1.0, 1.0]))
    # r_min = min(r_hat) - 1 = -1.2 for the action the expert did not take in its states
    assert r_all.tolist() == [0.5, -0.2, 0.1, -1.2, -1.2]
    assert s_all[3:, 0].tolist() == [0.0, 1.0] and a_all[3:, 0].tolist() == [-1.0, 1.0]


def test_linear_gaussian_score_of_a_known_leaf():
    """One leaf: a = 2 s exactly plus known residual spread -> Q is a box probability."""
    rng = np.random.default_rng(0)
    s = rng.uniform(-1, 1, (400, 1))
    a = 2 * s + rng.choice([-0.1, 0.1], size=(400, 1))  # residual std exactly 0.1
    tree = fit_tree(s, a, TreeParams(criterion="log_cdf", max_depth=0, delta=0.05))
    score = GaussianTreeScore(tree)
    from scipy.stats import norm

    # the leaf by hand: least squares mean, residual std sqrt(SSE / n)
    design = np.column_stack([s, np.ones(400)])
    beta = np.linalg.lstsq(design, a, rcond=None)[0]
    sigma = np.sqrt(np.mean((a - design @ beta) ** 2))
    mu = float(np.array([0.3, 1.0]) @ beta[:, 0])
    assert tree.predict(np.array([[0.3]]))[0] == pytest.approx(mu, rel=1e-9)
    expected = norm.cdf(mu + 0.02 + 0.05, mu, sigma) - norm.cdf(mu + 0.02 - 0.05, mu, sigma)
    q = score.q(np.array([[0.3]]), np.array([[mu + 0.02]]))
    assert q[0] == pytest.approx(expected, rel=1e-9)
    assert score.q_best(np.array([[0.3]]))[0] == pytest.approx(
        norm.cdf(0.05, 0, sigma) - norm.cdf(-0.05, 0, sigma), rel=1e-9)


def test_logistic_regression_learns_a_separable_rule():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(500, 2))
    y = np.where(X[:, 0] + 0.5 * X[:, 1] > 0, 1.0, -1.0)
    model = fit_logistic(X, y)
    pred = model.classes[model.log_proba(X).argmax(axis=1)]
    assert (pred == y).mean() > 0.97
    np.testing.assert_allclose(np.exp(model.log_proba(X)).sum(axis=1), 1.0)


def _cartpole_data(n=600):
    env = make_env("cartpole", pole_mass=1.0, discrete=True)
    rng = np.random.default_rng(0)
    random = sample_random(env, n, rng)
    # a hand-made expert: push toward the falling side (discrete)
    s = env.sampling_space.sample(rng, n)
    a = np.where(s[:, :1] + 0.3 * s[:, 1:] > 0, 1.0, -1.0)
    s2 = env.dynamics(s, a)
    _, term = env.outcome(s, a, s2)
    expert = Transitions(episode=np.arange(n) // 10, step=np.arange(n) % 10, s=s, a=a, s2=s2,
                         r=np.full(n, np.nan), terminated=term, truncated=np.zeros(n, bool),
                         state_names=env.state_names, action_names=env.action_names,
                         domain=env.name, params=env.params)
    return env, expert, random


@pytest.mark.parametrize(("algorithm", "features"), [("d-csirl", "tabular"), ("t-csirl", "raw")])
def test_discrete_variants_prefer_the_experts_action(tmp_path, algorithm, features):
    env, expert, random = _cartpole_data()
    result = fit_irl(expert, random, env, IRLParams(algorithm=algorithm, features=features,
                                                    max_depth=6), np.random.default_rng(0))
    other = -expert.a
    r_expert = result.reward.reward(expert.s, expert.a)
    r_other = result.reward.reward(expert.s, other)
    assert (r_expert > r_other).mean() > 0.6, (r_expert - r_other).mean()
    save_reward(tmp_path / "r.joblib", result.reward)
    back = load_reward(tmp_path / "r.joblib")
    np.testing.assert_array_equal(back.reward(expert.s, expert.a), r_expert)
    assert result.report["preference"] is True


def test_raw_d_csirl_cannot_make_its_preference_depend_on_the_state():
    """r = w . [s, a, 1]: r(s, 1) - r(s, -1) = 2 w_a everywhere (why it fails on cart-pole,
    docs/design.md §7)."""
    env, expert, random = _cartpole_data()
    reward = fit_irl(expert, random, env, IRLParams(algorithm="d-csirl"),
                     np.random.default_rng(0)).reward
    ones = np.ones((len(expert), 1))
    gap = reward.reward(expert.s, ones) - reward.reward(expert.s, -ones)
    np.testing.assert_allclose(gap, gap[0], rtol=1e-9, atol=1e-12)


def test_ct_csirl_reward_is_highest_near_the_experts_action():
    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(0)
    random = sample_random(env, 1500, rng)
    s = env.sampling_space.sample(rng, 800)
    a = np.clip(20 * (0.0792 - s[:, :1]) - 2 * s[:, 1:], -1, 1)  # a PD-like expert
    s2 = env.dynamics(s, a)
    _, term = env.outcome(s, a, s2)
    expert = Transitions(episode=np.arange(800) // 10, step=np.arange(800) % 10, s=s, a=a,
                         s2=s2, r=np.full(800, np.nan), terminated=term,
                         truncated=np.zeros(800, bool), state_names=env.state_names,
                         action_names=env.action_names, domain="arm", params=env.params)
    result = fit_irl(expert, random, env, IRLParams(max_depth=8, min_samples_leaf=10),
                     np.random.default_rng(0))
    far = np.clip(a + np.where(a > 0, -1.0, 1.0), -1, 1)
    gain = result.reward.reward(s, a) - result.reward.reward(s, far)
    assert (gain > 0).mean() > 0.7, gain.mean()
    assert result.report["preference"] is False
    assert result.report["score_held_out_log_likelihood"] is not None


def test_discrete_variants_refuse_continuous_actions():
    env = make_env("arm")
    rng = np.random.default_rng(0)
    tr = sample_random(env, 100, rng)
    with pytest.raises(ParameterError, match="needs discrete actions"):
        fit_irl(tr, tr, env, IRLParams(algorithm="t-csirl"), rng)
    with pytest.raises(ParameterError, match="preference"):
        fit_irl(tr, tr, env, IRLParams(algorithm="ct-csirl", preference=True), rng)


def test_linear_reward_tabular_is_the_mean_label_per_cell_and_action():
    from armrl.rl.basis import TabularBasis

    basis = TabularBasis((0.0,), (1.0,), (2,))
    s = np.array([[0.1], [0.2], [0.9], [0.9]])
    a = np.array([[1.0], [1.0], [-1.0], [1.0]])
    r = np.array([1.0, 3.0, 5.0, 7.0])
    model = LinearReward.fit(s, a, r, "tabular", basis, np.array([-1.0, 1.0]))
    assert model.reward(s, a).tolist() == [2.0, 2.0, 5.0, 7.0]
    assert model.reward(np.array([[0.1]]), np.array([[-1.0]])).tolist() == [0.0]  # no data


def test_tree_reward_round_trip_through_the_artifact(tmp_path):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 3))
    tree = fit_tree(X, X[:, 0] * 2 - X[:, 2], TreeParams(criterion="r2", max_depth=3))
    from armrl.rl.reward import TreeReward

    save_reward(tmp_path / "r.joblib", TreeReward(tree))
    back = load_reward(tmp_path / "r.joblib")
    assert isinstance(back.tree, Tree)
    np.testing.assert_array_equal(back.reward(X[:, :2], X[:, 2:]), tree.predict(X))


def test_tree_min_leaf_defaults_per_tree_and_explicit_value_for_both():
    t, ct = IRLParams(algorithm="t-csirl"), IRLParams(algorithm="ct-csirl")
    assert (t.leaf("score"), t.leaf("reward")) == (5, 50)
    assert (ct.leaf("score"), ct.leaf("reward")) == (50, 50)
    both = IRLParams(algorithm="t-csirl", min_samples_leaf=7)
    assert (both.leaf("score"), both.leaf("reward")) == (7, 7)


def test_t_csirl_reward_tree_does_not_extrapolate_beyond_its_targets():
    """Linear leaves on a handful of samples extrapolate wildly (a leaf of 5 gave |r| up to
    89 beside r_hat in [-1.9, 1] on Fig. 4.1 data); the default reward leaf keeps the reward
    over the sampling box near the range of its training targets."""
    env, expert, random = _cartpole_data(n=1500)
    result = fit_irl(expert, random, env, IRLParams(algorithm="t-csirl", max_depth=20),
                     np.random.default_rng(0))
    assert result.report["reward_tree"]["min_leaf"] == 50
    assert result.report["score_tree"]["min_leaf"] == 5
    grid = np.stack(np.meshgrid(np.linspace(-0.2, 0.2, 41), np.linspace(-2, 2, 41)),
                    axis=-1).reshape(-1, 2)
    lo, hi = result.report["r_hat_range"]
    for act in (-1.0, 1.0):
        r = result.reward.reward(grid, np.full((len(grid), 1), act))
        assert r.min() > lo - 0.5 and r.max() < hi + 0.5, (act, r.min(), r.max())


def test_tree_reward_gives_the_bytes_and_the_errors_of_tree_predict():
    import pytest

    from armrl.errors import InputDataError
    from armrl.rl.reward import TreeReward
    from armrl.trees import TreeParams, fit_tree

    rng = np.random.default_rng(3)
    X = rng.normal(size=(400, 3))
    tree = fit_tree(X, X[:, 0] * X[:, 2] + X[:, 1], TreeParams(criterion="r2", max_depth=8))
    reward = TreeReward(tree)
    s, a = rng.normal(size=(20, 2)), rng.normal(size=(20, 1))
    for args in ((s, a), (s.tolist(), a), (s, a[:, 0]), (np.asfortranarray(s), a),
                 (s.astype(np.float32), a), (s[:0], a[:0])):
        got = reward.reward(*args)
        want = tree.predict(np.column_stack(args))
        assert got.shape == want.shape and np.array_equal(got.view(np.int64),
                                                          want.view(np.int64))
    bad = s.copy()
    bad[4, 1] = np.nan
    with pytest.raises(InputDataError, match=r"^row 4: non-finite$"):
        reward.reward(bad, a)
    with pytest.raises(InputDataError, match=r"X must have shape \(n, 3\), got \(20, 4\)"):
        reward.reward(s, np.column_stack([a, a]))


def test_the_density_q_of_a_linear_gaussian_score_by_hand():
    """score_q "density": Q = log N(a; clip(mu(s)), max(sigma(s), delta)^2), pi_C the
    clipped mean; r_hat = Q(s, a) - gamma Q(s', pi_C(s')) with no bootstrap at an end."""
    rng = np.random.default_rng(1)
    s = rng.uniform(-1, 1, (300, 1))
    a = np.where(s < 0, -0.5, 3.0 * s) + np.where(s < 0, 0.001, 0.1) * rng.normal(size=(300, 1))
    tree = fit_tree(s, a, TreeParams(criterion="log_cdf", max_depth=2, min_samples_leaf=20))
    bounds = np.array([[-1.0, 1.0]])
    score = GaussianTreeScore(tree, bounds)
    probe_s, probe_a = np.array([[-0.4], [0.2], [0.9]]), np.array([[-0.5], [0.9], [0.4]])
    raw = tree.predict(probe_s).reshape(3, 1)
    mu = np.clip(raw, -1, 1)
    assert mu[2, 0] == 1.0 and raw[2, 0] > 1.5  # the mean is clipped
    sigma = np.maximum(tree.node_values["sigma"][tree.apply(probe_s)], tree.leaf_info["delta"])
    assert sigma[0, 0] == tree.leaf_info["delta"][0]  # the precise leaf's sigma is floored
    z = (probe_a - mu) / sigma
    by_hand = (-0.5 * z**2 - np.log(sigma) - 0.5 * np.log(2 * np.pi))[:, 0]
    np.testing.assert_allclose(score.q(probe_s, probe_a), by_hand, rtol=1e-12)
    np.testing.assert_array_equal(score.pi_c(probe_s), mu)
    assert np.all(score.q(probe_s, probe_a) <= score.q_best(probe_s))
    s2, done = probe_s[::-1], np.array([False, False, True])
    r_hat = inverse_bellman(score, probe_s, probe_a, s2, done, gamma=0.9)
    np.testing.assert_allclose(r_hat, by_hand - 0.9 * np.where(done, 0.0, score.q_best(s2)))
    thesis = GaussianTreeScore(tree)  # no bounds: the thesis's probability, unclipped mean
    np.testing.assert_allclose(thesis.q(probe_s, probe_a),
                               np.exp(tree.log_prob(probe_s, probe_a)))


def test_score_q_is_ct_csirl_only_and_recorded_only_when_set():
    env = make_env("cartpole", discrete=True)
    rng = np.random.default_rng(0)
    demos, random = sample_random(env, 200, rng), sample_random(env, 200, rng)
    with pytest.raises(ParameterError, match="score_q: only CT-CSIRL"):
        fit_irl(demos, random, env, IRLParams(algorithm="t-csirl", score_q="density"), rng)
    assert "score_q" not in params_dict(IRLParams())  # no stage key changes unless set
    assert params_dict(IRLParams(score_q="density"))["score_q"] == "density"


def test_score_q_and_screen_reach_the_fits():
    """The options change what is fitted, not only what is recorded."""
    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(2)
    random, demos = sample_random(env, 600, rng), sample_random(env, 600, rng)
    runs = {q: fit_irl(demos, random, env, IRLParams(max_depth=4, score_q=q),
                       np.random.default_rng(0)) for q in (None, "density")}
    assert runs[None].report["r_hat_range"] != runs["density"].report["r_hat_range"]
    assert runs["density"].report["r_hat_range"][0] < -1  # a log density, not a probability
    ctx = Context(IRLParams(screen=7), env, None, rng)
    assert _tree_params(ctx, "log_cdf", "score").screen == 7
    assert _tree_params(Context(IRLParams(), env, None, rng), "log_cdf", "score").screen == \
        TreeParams().screen
    with pytest.raises(ParameterError, match="score_q"):
        IRLParams(score_q="Density")


def test_r_hat_agreement_reaches_the_fit_and_is_recorded_only_when_set():
    """The agreement labels are at most 0 (no action beats the score's own); the thesis's
    r_hat is not; unset, no stage key changes."""
    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(2)
    random, demos = sample_random(env, 600, rng), sample_random(env, 600, rng)
    runs = {r: fit_irl(demos, random, env, IRLParams(max_depth=4, r_hat=r),
                       np.random.default_rng(0)) for r in (None, "bellman", "agreement")}
    assert runs["agreement"].report["r_hat_range"][1] <= 0.0 < runs[None].report["r_hat_range"][1]
    assert runs[None].report == runs["bellman"].report
    assert "r_hat" not in params_dict(IRLParams())
    assert params_dict(IRLParams(r_hat="agreement"))["r_hat"] == "agreement"
    with pytest.raises(ParameterError, match="r_hat"):
        IRLParams(r_hat="shaped")


def test_reward_model_score_is_the_scores_agreement_and_round_trips(tmp_path):
    """reward_model "score": the reward is Q(s, a) - Q(s, pi_C(s)) of the score tree itself
    (at most 0, 0 at the score's own action), saved and loaded as such; no reward tree is
    reported beside the score's."""
    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(2)
    random, demos = sample_random(env, 600, rng), sample_random(env, 600, rng)
    res = fit_irl(demos, random, env, IRLParams(max_depth=4, reward_model="score",
                                                absorbing="zero"), np.random.default_rng(0))
    reward = res.reward
    score = GaussianTreeScore(reward.tree)
    s, a = random.s[:50], random.a[:50]
    np.testing.assert_allclose(reward(s, a), score.q(s, a) - score.q_best(s))
    assert np.all(reward(s, a) <= 0) and np.all(reward(s, score.pi_c(s)) == 0)
    assert "reward_tree" not in res.report and res.report["reward_fit_rmse"] == 0.0
    save_reward(tmp_path / "r.joblib", reward)
    back = load_reward(tmp_path / "r.joblib")
    np.testing.assert_array_equal(back(s, a), reward(s, a))
    density = fit_irl(demos, random, env, IRLParams(max_depth=4, reward_model="score",
                                                    score_q="density", absorbing="zero"),
                      np.random.default_rng(0)).reward
    assert density.bounds is not None
    save_reward(tmp_path / "d.joblib", density)
    np.testing.assert_array_equal(load_reward(tmp_path / "d.joblib")(s, a), density(s, a))


@pytest.mark.parametrize("bounds", [[-1.0, 1.0], [[-1.0, 1.0], [-1.0, 1.0]], [[np.nan, 1.0]],
                                    [[1.0, -1.0]], [["a", "b"]]])
def test_an_agreement_reward_with_bad_bounds_is_refused_at_load(tmp_path, bounds):
    """Bounds of the wrong shape, not finite, inverted or not numbers: an ArtifactError
    when the artifact is read, not a failure (or NaN rewards) at the first query."""
    from armrl.errors import ArtifactError
    from armrl.rl.reward import AgreementReward

    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(2)
    random, demos = sample_random(env, 300, rng), sample_random(env, 300, rng)
    reward = fit_irl(demos, random, env, IRLParams(max_depth=3, reward_model="score",
                                                   absorbing="zero"),
                     np.random.default_rng(0)).reward
    data = {**reward.to_data(), "bounds": bounds}
    with pytest.raises(ArtifactError, match="agreement reward: bounds"):
        AgreementReward.from_data(data)


def test_reward_model_is_ct_csirl_only_and_excludes_r_hat():
    env = make_env("arm", resistance=0.0, goal=0.0792)
    rng = np.random.default_rng(0)
    demos, random = sample_random(env, 200, rng), sample_random(env, 200, rng)
    with pytest.raises(ParameterError, match="reward_model: only CT-CSIRL"):
        fit_irl(demos, random, env, IRLParams(algorithm="d-csirl", reward_model="score"), rng)
    with pytest.raises(ParameterError, match="r_hat: reward_model 'score'"):
        fit_irl(demos, random, env, IRLParams(reward_model="score", r_hat="agreement"), rng)
    assert "reward_model" not in params_dict(IRLParams())


def test_the_reach_task_defaults_to_the_score_reward_and_the_arm_to_the_thesiss():
    """The reach task's measured default (reward_model "score") applies where unset; an
    explicit setting, r_hat (a reward tree's labels) and the arm keep the reward tree."""
    from armrl.rl.reward import AgreementReward, TreeReward

    rng = np.random.default_rng(0)
    reach = make_env("reach", goal=[0.06, 0.03], resistance=0.0)
    demos, random = sample_random(reach, 300, rng), sample_random(reach, 300, rng)

    def fit(env, **kw):  # two random sets: the end's worth as the thesis's
        d, r = (demos, random) if env is reach else (arm_demos, arm_random)
        return fit_irl(d, r, env, IRLParams(max_depth=3, absorbing="zero", **kw),
                       np.random.default_rng(1))

    arm = make_env("arm", resistance=0.0, goal=0.0792)
    arm_demos, arm_random = sample_random(arm, 300, rng), sample_random(arm, 300, rng)
    default = fit(reach)
    assert isinstance(default.reward, AgreementReward)
    assert default.report["reward_model"] == "score"
    assert isinstance(fit(reach, reward_model="tree").reward, TreeReward)
    assert isinstance(fit(reach, r_hat="bellman").reward, TreeReward)
    arm_fit = fit(arm)
    assert isinstance(arm_fit.reward, TreeReward) and "reward_model" not in arm_fit.report


def _with_ends(tr: Transitions, every: int) -> Transitions:
    """``tr`` with every ``every``-th transition ending its episode (0: none)."""
    ends = np.zeros(len(tr), dtype=bool)
    if every:
        ends[::every] = True
    return dataclasses.replace(tr, terminated=ends)


@pytest.mark.parametrize("algorithm", ["t-csirl", "ct-csirl"])
def test_absorbing_unset_is_worst_where_a_termination_is_no_success(algorithm):
    """The cart-pole's success is balancing to the time limit, so its terminations are
    falls: unset, the reward is mapped onto [0, 1] by its fitted range (a step is worth at
    least the end's 0).  Where a termination is the success (the arm, the reach, mountain
    car) or no success is declared (the pendulum), the reward is the one fitted, and
    nothing is reported or recorded (the thesis's bytes)."""
    from armrl.irl.csirl import auto_absorbing
    from armrl.rl.reward import AbsorbingReward

    env = make_env("cartpole", discrete=algorithm == "t-csirl")
    assert auto_absorbing(env) == "worst"
    assert auto_absorbing(env, ends=False) == "zero"  # nothing ends: only a rescale
    for name, kw in (("arm", {}), ("reach", {"goal": [0.06, 0.03]}), ("mountaincar", {}),
                     ("pendulum", {})):
        assert auto_absorbing(make_env(name, **kw)) == "zero", name
    rng = np.random.default_rng(3)
    demos, random = sample_random(env, 400, rng), sample_random(env, 400, rng)
    avoided = (_with_ends(demos, 0), _with_ends(random, 10))
    params = IRLParams(algorithm=algorithm, max_depth=3)
    worst = fit_irl(*avoided, env, params, np.random.default_rng(0))
    zero = fit_irl(*avoided, env, dataclasses.replace(params, absorbing="zero"),
                   np.random.default_rng(0))
    assert isinstance(worst.reward, AbsorbingReward) and worst.report["absorbing"] == "worst"
    assert "absorbing" not in zero.report
    low, high = zero.report["reward_range"]
    assert (worst.reward.low, worst.reward.high) == (low, high)
    s, a = random.s, random.a
    np.testing.assert_allclose(worst.reward(s, a), (zero.reward(s, a) - low) / (high - low))
    best = fit_irl(*avoided, env, dataclasses.replace(params, absorbing="best"),
                   np.random.default_rng(0))
    np.testing.assert_allclose(best.reward(s, a), (zero.reward(s, a) - high) / (high - low))
    arm = make_env("arm", resistance=0.0, goal=0.0792)
    unset = fit_irl(sample_random(arm, 300, rng), sample_random(arm, 300, rng), arm,
                    IRLParams(algorithm="ct-csirl", max_depth=3), np.random.default_rng(0))
    assert "absorbing" not in unset.report and not isinstance(unset.reward, AbsorbingReward)
    assert "absorbing" not in params_dict(params)
    with pytest.raises(ParameterError, match="absorbing"):
        IRLParams(absorbing="never")
