import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.rl.basis import TabularBasis
from armrl.rl.dpg import CopdacQ, DPGParams
from armrl.rl.learn import LearnParams, learn


def agent(n_learners=2, **kw):
    basis = TabularBasis((0.0,), (1.0,), (4,))
    settings = {"gamma": 0.9, "alpha_theta": 0.5, "alpha_w": 0.1, "alpha_v": 0.2, **kw}
    return CopdacQ(basis, n_learners, np.array([-1.0]), np.array([1.0]), **settings)


def test_one_copdac_q_update_by_hand():
    ag = agent()
    ag.theta[0, 1, 0], ag.w[0, 1, 0], ag.v[0, 1], ag.v[0, 2] = 0.2, 0.4, 1.0, 3.0
    cells, cells2 = np.array([1, 0]), np.array([2, 0])
    a = np.array([[0.7], [0.0]])  # exploratory action, mu(s) = 0.2 for learner 0
    r = np.array([-1.0, 0.0])
    delta = ag.update(cells, a, r, cells2, np.array([False, False]), np.array([True, False]))
    q = (0.7 - 0.2) * 0.4 + 1.0  # (a - mu) w + v
    expected_delta = -1.0 + 0.9 * 3.0 - q  # Q(s', mu(s')) = v(s')
    assert delta[0] == pytest.approx(expected_delta) and delta[1] == 0.0
    assert ag.theta[0, 1, 0] == pytest.approx(0.2 + 0.5 * 0.4)  # uses w before its update
    assert ag.w[0, 1, 0] == pytest.approx(0.4 + 0.1 * expected_delta * (0.7 - 0.2))
    assert ag.v[0, 1] == pytest.approx(1.0 + 0.2 * expected_delta)
    # the inactive learner is untouched
    assert not ag.theta[1].any() and not ag.w[1].any() and not ag.v[1].any()


def test_actor_warmup_holds_theta_while_the_critic_learns():
    ag = agent(2, actor_warmup=2)
    ag.theta[:, 1, 0], ag.w[:, 1, 0] = 0.2, 0.4
    cells, a, r = np.array([1, 1]), np.array([[0.7], [0.7]]), np.array([-1.0, -1.0])
    both, first = np.array([True, True]), np.array([True, False])
    no_end = np.array([False, False])
    for _ in range(2):  # learner 0 makes two updates, learner 1 none
        ag.update(cells, a, r, cells, no_end, first)
        w_before = ag.w[:, 1, 0].copy()
        assert (ag.theta[:, 1, 0] == 0.2).all() and ag.w[0, 1, 0] != 0.4  # critic moves
    ag.update(cells, a, r, cells, no_end, both)  # learner 0's third update: the actor steps
    assert ag.theta[0, 1, 0] == pytest.approx(0.2 + 0.5 * w_before[0])
    assert ag.theta[1, 1, 0] == 0.2 and list(ag.updates) == [3, 1]  # 1 is still warming up


def test_terminal_transitions_never_bootstrap():
    ag = agent(1)
    ag.v[0, 3] = 100.0
    cells, cells2 = np.array([0]), np.array([3])
    a, r = np.zeros((1, 1)), np.array([-1.0])
    assert ag.update(cells, a, r, cells2, np.array([True]), np.array([True]))[0] == -1.0
    ag2 = agent(1)
    ag2.v[0, 3] = 100.0
    assert ag2.update(cells, a, r, cells2, np.array([False]), np.array([True]))[0] == \
        pytest.approx(-1.0 + 0.9 * 100.0)


def test_theta_is_clamped_to_the_action_bounds():
    ag = agent(1, alpha_theta=10.0)
    ag.w[0, 0, 0] = 1.0
    ag.update(np.array([0]), np.zeros((1, 1)), np.zeros(1), np.array([0]), np.array([True]),
              np.array([True]))
    assert ag.theta[0, 0, 0] == 1.0


def test_domain_defaults_fill_what_is_not_given():
    env = make_env("cartpole", discrete=True)
    cfg = DPGParams(alpha_theta=0.5).resolve(env)
    assert cfg["alpha_theta"] == 0.5 and cfg["alpha_w"] == 0.03 and cfg["sigma"] == 1.0
    assert cfg["gamma"] == 0.9 and cfg["bins"] == (4, 20)
    with pytest.raises(ParameterError, match="bins"):
        DPGParams(bins=(3,)).resolve(env)


@pytest.mark.slow
def test_cartpole_learners_improve_far_beyond_a_zero_policy():
    """A zero policy scores about 30-40 on cart-pole (docs/design.md §8.3); learners beat it."""
    env = make_env("cartpole", pole_mass=1.0)
    res = learn(env, LearnParams(learners=8, cycles=15, eval_episodes=4),
                np.random.default_rng(0))
    first, last = res.mean_return[0].mean(), res.mean_return[-3:].mean()
    # seeds 0-3 give 140-165 over cycles 13-15; a zero policy scores about 33
    assert first < 60 and last > 110, (first, last)


@pytest.mark.slow
def test_same_seed_same_learning_curve():
    env = make_env("arm", resistance=1.5, goal=0.0792)
    p = LearnParams(learners=3, cycles=3, eval_episodes=2)
    a = learn(env, p, np.random.default_rng(4))
    b = learn(env, p, np.random.default_rng(4))
    np.testing.assert_array_equal(a.mean_return, b.mean_return)
    np.testing.assert_array_equal(a.theta_final, b.theta_final)


def test_a_learned_reward_replaces_the_true_one_during_learning_only():
    env = make_env("arm", resistance=0.0, goal=0.0528)
    calls = []

    def reward(s, a):
        calls.append(len(s))
        return np.zeros(len(s))  # no signal at all: nothing to learn from

    res = learn(env, LearnParams(learners=2, cycles=2, eval_episodes=2),
                np.random.default_rng(0), reward=reward)
    assert calls and set(calls) == {2}  # queried once per step for all learners
    assert res.mean_return.max() <= 0  # evaluation is on the true reward (-1 per step)


def test_zero_start_tracks_first_success():
    env = make_env("arm", resistance=0.0, goal=0.0528)
    res = learn(env, LearnParams(learners=2, cycles=2, eval_episodes=1, start="zero"),
                np.random.default_rng(0))
    assert np.isfinite(res.zero_return).all()
    assert res.first_success_cycle.shape == (2,)
