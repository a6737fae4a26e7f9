import numpy as np
import pytest

from armrl.envs import make_env
from armrl.rl.basis import TabularBasis
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.policies import LinearPolicy
from armrl.transfer import learn_with_transfer
from armrl.transfer.biasing import Biasing, gradient_biasing, lambda_schedule, policy_weights


def test_lambda_schedule_is_eq_6_3():
    lam = lambda_schedule(np.array([1, 2, 1001]), w_input=0.01, w_decay=0.001)
    np.testing.assert_allclose(lam, [0.01, 0.01 * np.exp(-0.001), 0.01 * np.exp(-1.0)])


def test_biasing_step_of_eq_6_6_by_hand():
    theta = np.array([[[0.0], [1.0]]])
    theta_m = np.array([[[1.0], [-1.0]]])
    out = gradient_biasing(theta, theta_m, np.array([0.25]))
    np.testing.assert_allclose(out, [[[0.25], [0.5]]])  # theta + 0.25 (theta_M - theta)


def test_lambda_restarts_when_the_target_changes_and_stops_when_unset():
    b = Biasing(2, w_input=0.1, w_decay=0.5)
    theta = np.zeros((2, 3, 1))
    b.set_target(np.arange(2), np.ones((3, 1)))
    active = np.array([True, True])
    lams = [b.apply(theta, active)[0] for _ in range(3)]
    np.testing.assert_allclose(lams, 0.1 * np.exp(-0.5 * np.arange(3)))
    b.set_target(np.array([0]), -np.ones((3, 1)))  # a new match for learner 0 only
    lam = b.apply(theta, active)
    assert lam[0] == pytest.approx(0.1) and lam[1] == pytest.approx(0.1 * np.exp(-1.5))
    b.set_target(np.array([1]), None)  # rejected: no biasing
    assert b.apply(theta, np.array([True, True]))[1] == 0.0
    assert b.apply(theta, np.array([False, True]))[0] == 0.0  # inactive learners wait


def test_policy_weights_of_a_foreign_policy_are_linearized_on_cell_centres():
    basis = TabularBasis((0.0,), (1.0,), (4,))
    np.testing.assert_allclose(basis.centers()[:, 0], [0.125, 0.375, 0.625, 0.875])

    class Step:
        def act(self, s):
            return np.where(s[:, :1] > 0.5, 1.0, -1.0)

    np.testing.assert_allclose(policy_weights(Step(), basis)[:, 0], [-1, -1, 1, 1])
    same = LinearPolicy(basis, np.arange(4.0)[:, None])
    assert policy_weights(same, basis) is not same.theta
    np.testing.assert_array_equal(policy_weights(same, basis), same.theta)


@pytest.mark.slow
def test_biasing_toward_a_good_policy_beats_no_biasing_early():
    env = make_env("cartpole", pole_mass=1.0)
    p = LearnParams(learners=6, cycles=4, eval_episodes=3, w_input=0.05, w_decay=0.0005)
    d = env.dpg_defaults()
    basis = TabularBasis(d["basis_low"], d["basis_high"], d["bins"])
    # a good hand-made policy on the learners' basis: push toward the fall side
    good = LinearPolicy(basis, np.clip(3 * basis.centers()[:, :1] + basis.centers()[:, 1:],
                                       -1, 1))
    biased = learn_with_transfer(env, p, np.random.default_rng(0), bias=good)
    plain = learn(env, p, np.random.default_rng(0))
    assert biased.mean_return.mean() > plain.mean_return.mean() + 30


def test_the_critic_is_pulled_only_when_a_critic_target_is_given():
    b = Biasing(2, w_input=0.5, w_decay=0.0)
    theta, w, v = np.zeros((2, 3, 1)), np.zeros((2, 3, 1)), np.zeros((2, 3))
    b.set_target(np.array([0]), np.ones((3, 1)), {"w": np.full((3, 1), 2.0),
                                                   "v": np.full(3, 4.0)})
    b.set_target(np.array([1]), np.ones((3, 1)))  # no critic for learner 1
    b.apply(theta, np.array([True, True]), w, v)
    np.testing.assert_allclose(theta[:, :, 0], 0.5)
    np.testing.assert_allclose(w[0], 1.0)
    np.testing.assert_allclose(v[0], 2.0)
    assert not w[1].any() and not v[1].any()


def test_a_kept_policy_carries_its_critic_through_the_artifact(tmp_path):
    from armrl.rl.policies import load_policy, save_policy

    env = make_env("cartpole")
    res = learn(env, LearnParams(learners=2, cycles=2, eval_episodes=1, final_episodes=2),
                np.random.default_rng(0))
    best = res.best_policy()
    save_policy(tmp_path / "p.joblib", best)
    back = load_policy(tmp_path / "p.joblib")
    np.testing.assert_array_equal(back.critic["w"], best.critic["w"])
    biased = learn_with_transfer(
        env, LearnParams(learners=2, cycles=1, eval_episodes=1, final_episodes=1,
                         bias_critic=True), np.random.default_rng(1), bias=back)
    assert biased.mean_return.shape == (1, 2)


def test_a_fixed_target_is_set_at_start_with_its_critic_only_on_the_same_basis():
    from armrl.rl.dpg import CopdacQ
    from armrl.rl.hooks import LearnStep
    from armrl.transfer.biasing import FixedTarget

    basis = TabularBasis((0.0,), (1.0,), (2,))
    agent = CopdacQ(basis, 2, np.array([-1.0]), np.array([1.0]), gamma=0.9, alpha_theta=0.1,
                    alpha_w=0.1, alpha_v=0.1)
    critic = {"w": np.full((2, 1), 2.0), "v": np.full(2, 4.0)}
    for policy_basis, pulled in ((basis, True), (TabularBasis((0.0,), (1.0,), (4,)), False)):
        policy = LinearPolicy(policy_basis, np.ones((policy_basis.n_features, 1)), critic)
        b = Biasing(2, w_input=0.5, w_decay=0.0)
        FixedTarget(b, policy, with_critic=True).on_start(agent)
        agent.theta[:], agent.w[:], agent.v[:] = 0.0, 0.0, 0.0
        step = LearnStep(*(np.zeros((2, 1)),) * 2, np.zeros(2), np.zeros((2, 1)),
                         np.zeros(2, bool), np.array([True, False]))
        b.on_step(step, agent)  # the pull, in place, for the learner that took the step
        np.testing.assert_allclose(agent.theta[:, :, 0], [[0.5, 0.5], [0.0, 0.0]])
        assert bool(agent.w[0].max() == 1.0) == pulled and not agent.w[1].any()


def test_a_target_is_projected_onto_the_learners_clamp_set_before_the_pull():
    """On tiles mu(s) sums T weights, each clamped to the bounds / T; a linearised target
    can leave that set, so it is clamped first and the pull (a convex step) stays in it."""
    from armrl.rl.basis import TileBasis
    from armrl.rl.dpg import CopdacQ
    from armrl.rl.hooks import LearnStep
    from armrl.transfer.biasing import FixedTarget

    basis = TileBasis((0.0,), (1.0,), (2,), 2)
    theta_m = np.linspace(-1.0, 1.0, basis.n_features)[:, None]  # far outside +-1/2
    for clamp, bound in ((True, 0.5), (False, 1.0)):
        agent = CopdacQ(basis, 1, np.array([-1.0]), np.array([1.0]), gamma=0.9,
                        alpha_theta=0.1, alpha_w=0.1, alpha_v=0.1, clamp_theta=clamp)
        b = Biasing(1, w_input=1.0, w_decay=0.0)  # lambda 1: theta becomes the target
        FixedTarget(b, LinearPolicy(basis, theta_m)).on_start(agent)
        step = LearnStep(*(np.zeros((1, 1)),) * 2, np.zeros(1), np.zeros((1, 1)),
                         np.zeros(1, bool), np.array([True]))
        b.on_step(step, agent)
        assert np.abs(agent.theta).max() == pytest.approx(bound)
        np.testing.assert_allclose(agent.theta[0], np.clip(theta_m, -bound, bound))
