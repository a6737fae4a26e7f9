import numpy as np
import pytest

from armrl.envs import make_env

gymnasium = pytest.importorskip("gymnasium")


def test_dynamics_match_gymnasium_continuous_mountain_car():
    ours = make_env("mountaincar")
    theirs = gymnasium.make("MountainCarContinuous-v0").unwrapped
    theirs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        state = ours.sampling_space.sample(rng)
        a = rng.uniform(-1.5, 1.5)
        theirs.state = state.copy()
        theirs.step(np.array([a]))
        ours.reset(options={"state": state})
        obs, *_ = ours.step([a])
        # gymnasium stores its state as float32: compare to float32 precision
        np.testing.assert_allclose(obs, theirs.state, rtol=2e-7, atol=1e-9)


def test_reward_is_zero_only_on_the_plateau():
    env = make_env("mountaincar")
    s2 = np.array([[0.49, 0.0], [0.5, 0.0], [0.6, 0.0], [-1.2, 0.0]])
    reward, terminated = env.outcome(s2, np.zeros((4, 1)), s2)
    assert reward.tolist() == [-1.0, 0.0, 0.0, -1.0]
    assert terminated.tolist() == [False, True, True, False]
