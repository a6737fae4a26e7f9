import numpy as np
import pytest

from armrl.envs import check_env, make_env
from armrl.errors import ParameterError

pytest.importorskip("gymnasium")


def test_a_gymnasium_box_environment_runs_through_the_contract():
    env = make_env("gym:Pendulum-v1")
    assert env.state_names == ("o0", "o1", "o2") and env.action_names == ("u0",)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step([5.0])  # clipped to 2
    assert info["action"][0] == 2.0 and isinstance(reward, float)
    batch = env.vector(3)
    s = batch.reset(seed=0)
    s2, r, term, trunc, applied = batch.step(np.zeros((3, 1)))
    assert s2.shape == (3, 3) and r.shape == (3,)
    again = env.vector(3)
    np.testing.assert_array_equal(again.reset(seed=0), s)


def test_discrete_gymnasium_environment_is_refused():
    with pytest.raises(ParameterError, match="Box"):
        make_env("gym:CartPole-v1")


def test_unknown_gymnasium_id_is_a_parameter_error():
    with pytest.raises(ParameterError, match="cannot make it"):
        make_env("gym:NoSuchEnv-v0")


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "MountainCarContinuous-v0"])
def test_a_wrapped_environment_keeps_the_contract(env_id):
    check_env(make_env(f"gym:{env_id}"))


def test_the_time_step_is_the_wrapped_environments():
    assert make_env("gym:Pendulum-v1").dt == 0.05  # Pendulum's unwrapped.dt
    assert make_env("gym:MountainCarContinuous-v0").dt is None  # it has none


def test_the_zero_start_is_refused_since_the_wrapped_reset_draws_every_start():
    env = make_env("gym:Pendulum-v1")
    for reset in (lambda: env.reset(options={"start": "zero"}),
                  lambda: env.vector(2).reset(start="zero")):
        with pytest.raises(ParameterError, match="cannot start from the zero state"):
            reset()
    with pytest.raises(ParameterError, match="start: expected one of"):
        env.reset(options={"start": "middle"})
