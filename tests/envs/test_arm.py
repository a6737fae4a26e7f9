import numpy as np
import pytest

from armrl.envs import make_env


def test_one_step_by_hand():
    env = make_env("arm", resistance=1.5, goal=0.0792)
    env.reset(options={"state": [0.01, 0.1]})
    obs, reward, terminated, truncated, _ = env.step([0.5])
    xddot = (0.5 - 1.5 * 0.1) / 0.0843
    xdot2 = 0.1 + xddot * 0.005
    x2 = xddot * 0.005**2 / 2 + xdot2 * 0.005 + 0.01
    np.testing.assert_allclose(obs, [x2, xdot2], rtol=0, atol=1e-15)
    assert (reward, terminated, truncated) == (-1.0, False, False)


def test_reaching_the_goal_terminates_with_reward_zero():
    env = make_env("arm", resistance=0.0, goal=0.05)
    env.reset(options={"state": [0.05, 0.0]})
    _, reward, terminated, _, _ = env.step([0.0])
    assert terminated and reward == 0.0
    env.reset(options={"state": [0.05, 0.5]})  # in the region but too fast
    _, reward, terminated, _, _ = env.step([0.0])
    assert not terminated and reward == -1.0


def test_hitting_a_position_bound_zeroes_the_velocity():
    env = make_env("arm")
    env.reset(options={"state": [0.1499, 0.5]})
    obs, *_ = env.step([1.0])
    assert obs[0] == env.x_max and obs[1] == 0.0


def test_force_is_clipped_to_one_newton():
    env = make_env("arm")
    env.reset(options={"state": [0.0, 0.0]})
    a, *_ = env.step([1.0])
    env.reset(options={"state": [0.0, 0.0]})
    b, *_ = env.step([7.0])
    np.testing.assert_array_equal(a, b)


def test_full_failure_scores_minus_500():
    env = make_env("arm", goal=0.1, start="zero")
    env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        _, r, term, trunc, _ = env.step([0.0])
        total, steps = total + r, steps + 1
        if term or trunc:
            break
    assert (total, steps, term, trunc) == (-500.0, 500, False, True)


@pytest.mark.parametrize("start", ["zero", "random"])
def test_start_parameter(start):
    s = make_env("arm", start=start).vector(200).reset(seed=0)
    if start == "zero":
        assert np.all(s == 0)
    else:
        assert s[:, 0].std() > 0.03 and s[:, 1].std() > 0.1
