"""The built-in pendulum: Gymnasium's Pendulum-v1 step by step, its reward, no success."""

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.envs.pendulum import wrap_angle

gymnasium = pytest.importorskip("gymnasium")


@pytest.mark.parametrize("g", [10.0, 9.81])
def test_episodes_match_gymnasium_pendulum_step_by_step(g):
    """Whole episodes from the same starts with the same torques (beyond the limit too):
    the same angle (wrapped), velocity and reward at every step as Gymnasium's (float64
    torques); ``gym:Pendulum-v1`` (float32 torques and observations) stepped from each
    state gives the same to float32 precision."""
    ours, wrapped = make_env("pendulum", g=g), make_env("gym:Pendulum-v1", g=g)
    theirs = gymnasium.make("Pendulum-v1", g=g).unwrapped
    rng = np.random.default_rng(0)
    for episode in range(5):
        state, _ = ours.reset(seed=episode, options={"start": "sampling"})
        theirs.reset(seed=episode)
        theirs.state = state.copy()
        wrapped.reset(options={"state": [np.cos(state[0]), np.sin(state[0]), state[1]]})
        wrapped.gym_env.unwrapped.state = state.copy()  # float64, not through float32
        for t in range(200):
            u = rng.uniform(-3.0, 3.0)
            before = ours._state.copy()
            obs, reward, terminated, truncated, _ = ours.step([u])
            gym_obs, gym_reward, *_ = theirs.step(np.array([u]))
            np.testing.assert_allclose(obs, [wrap_angle(theirs.state[0]), theirs.state[1]],
                                       rtol=0, atol=1e-9)
            assert reward == pytest.approx(float(gym_reward), abs=1e-9)
            # the adapter steps in float32 (the action space's dtype): from the same state
            wrapped.gym_env.unwrapped.state = before.copy()
            w_obs, w_reward, *_ = wrapped.step([u])
            np.testing.assert_allclose(w_obs, [np.cos(obs[0]), np.sin(obs[0]), obs[1]],
                                       rtol=0, atol=1e-6)  # float32 observations
            assert w_reward == pytest.approx(reward, abs=1e-6)
            assert not terminated and truncated == (t == 199)


def test_the_reward_is_minus_the_cost_of_the_state_before_the_step():
    env = make_env("pendulum")
    s = np.array([[0.0, 0.0], [np.pi - 1e-12, 0.0], [0.5, -2.0], [-3.0, 8.0]])
    a = np.array([[0.0], [5.0], [-1.0], [2.0]])  # 5 is clipped to 2
    reward, terminated = env.outcome(s, a, env.dynamics(s, a))
    want = [0.0, -(np.pi ** 2 + 0.004), -(0.25 + 0.4 + 0.001), -(9.0 + 6.4 + 0.004)]
    np.testing.assert_allclose(reward, want, rtol=1e-9)
    assert not terminated.any()


def test_the_angle_is_wrapped_and_the_speed_clipped():
    env = make_env("pendulum", g=0.0)
    s2 = env.dynamics(np.array([[np.pi - 0.01, 8.0]]), np.array([[2.0]]))
    assert s2[0, 1] == 8.0 and s2[0, 0] == pytest.approx(-np.pi + 0.39)


def test_the_pendulum_declares_no_success():
    env = make_env("pendulum")
    assert env.has_success is False
    assert not env.is_success(np.array([True, False]), np.array([False, True])).any()


def test_the_learners_defaults_are_the_measured_ones_and_its_discount_overridable():
    from armrl.rl.params import DPGParams

    cfg = DPGParams().resolve(make_env("pendulum"))
    assert (cfg["basis"], cfg["bins"], cfg["tilings"]) == ("tiles", (8, 8), 8)
    assert (cfg["alpha_theta"], cfg["gamma"]) == (0.03, 0.95)
    assert make_env("pendulum").gamma == 0.99  # the task's discount (FQI's) is not the learner's
    assert DPGParams(gamma=0.99).resolve(make_env("pendulum"))["gamma"] == 0.99
    assert DPGParams().resolve(make_env("arm"))["gamma"] == make_env("arm").gamma
