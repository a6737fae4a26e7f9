import numpy as np
import pytest

from armrl.envs import make_env

gymnasium = pytest.importorskip("gymnasium")


@pytest.mark.parametrize("pole_mass", [0.1, 1.0, 2.0])
def test_angular_dynamics_match_gymnasium_cartpole(pole_mass):
    """Our (theta, thetadot) step equals Gymnasium's CartPoleEnv's (docs/design.md: the
    thesis's eq. 3.5/3.6 are garbled)."""
    ours = make_env("cartpole", pole_mass=pole_mass)
    theirs = gymnasium.make("CartPole-v1").unwrapped
    theirs.masspole = pole_mass
    theirs.total_mass = theirs.masspole + theirs.masscart
    theirs.polemass_length = theirs.masspole * theirs.length
    rng = np.random.default_rng(0)
    for _ in range(200):
        theta, thetadot = rng.uniform(-0.2, 0.2), rng.uniform(-2, 2)
        a = rng.choice([-1.0, 1.0]) * rng.uniform(0.0, 1.0)
        theirs.force_mag = 10.0 * abs(a)
        theirs.reset(seed=0)
        theirs.state = np.array([0.0, 0.0, theta, thetadot])
        theirs.step(1 if a > 0 else 0)
        ours.reset(options={"state": [theta, thetadot]})
        obs, *_ = ours.step([a])
        np.testing.assert_allclose(obs, theirs.state[2:], rtol=1e-12, atol=1e-12)


def test_falling_ends_with_reward_zero_and_nan_counts_as_fallen():
    env = make_env("cartpole")
    env.reset(options={"state": [0.2, 2.0]})
    _, reward, terminated, _, _ = env.step([0.0])
    assert terminated and reward == 0.0
    s2 = np.array([[np.nan, 0.0]])
    _, terminated = env.outcome(s2, np.zeros((1, 1)), s2)
    assert terminated[0]


def test_discrete_actions_break_the_zero_tie():
    env = make_env("cartpole", discrete=True)
    np.testing.assert_array_equal(env.control(np.array([[0.0], [-0.2], [0.3], [-5.0]])),
                                  [[1.0], [-1.0], [1.0], [-1.0]])
    assert set(np.unique(env.sample_actions(np.random.default_rng(0), 100))) == {-1.0, 1.0}


def test_balancing_until_the_limit_is_a_success():
    env = make_env("cartpole")
    assert env.is_success(np.array([False, True]), np.array([True, False])).tolist() == \
        [True, False]
