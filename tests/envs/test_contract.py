"""One contract test over every registered environment (STYLE: Gymnasium classic control)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.envs import ENVS, make_env
from armrl.errors import ParameterError

CONFIGS = [
    ("arm", {"resistance": 3.0, "goal": 0.0792, "start": "random"}),
    ("arm", {"resistance": 0.0, "goal": 0.1081, "start": "zero"}),
    ("cartpole", {"pole_mass": 1.0, "discrete": False}),
    ("cartpole", {"pole_mass": 0.1, "discrete": True}),
    ("mountaincar", {}),
]
IDS = [f"{n}-{'-'.join(map(str, p.values()))}" for n, p in CONFIGS]


def test_every_registered_environment_is_covered():
    assert {name for name, _ in CONFIGS} == set(ENVS)


def _rollout(env, seed, steps=60):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.sample_actions(rng, 1)[0])
        out.append(np.r_[obs, reward, terminated, truncated])
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_api_shapes_and_types(name, params):
    env = make_env(name, **params)
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (len(env.state_names),)
    assert isinstance(info, dict)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample(env._rng))
    assert obs.shape == (len(env.state_names),)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert env.action_space.shape == (len(env.action_names),)
    assert 0 < env.gamma <= 1 and env.max_episode_steps > 0
    assert make_env(name, **env.params).params == env.params


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_same_seed_gives_the_same_rollout(name, params):
    a = _rollout(make_env(name, **params), seed=7)
    b = _rollout(make_env(name, **params), seed=7)
    c = _rollout(make_env(name, **params), seed=8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not (len(a) == len(c) and all(np.array_equal(x, y) for x, y in zip(a, c, strict=True)))


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(0.0, 50.0))
def test_states_stay_in_bounds(name, params, seed, scale):
    env = make_env(name, **params)
    batch = env.vector(64)
    rng = np.random.default_rng(seed)
    s = batch.reset(seed=seed, start="sampling")
    assert env.observation_space.contains(s)
    for _ in range(env.max_episode_steps // 4):
        # actions far outside the bounds are clipped, so states must stay inside
        s, *_ = batch.step(scale * rng.standard_normal((64, len(env.action_names))))
        assert env.observation_space.contains(s)


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_batch_equals_n_single_environments(name, params, seed):
    env = make_env(name, **params)
    n = 5
    batch = env.vector(n)
    starts = batch.reset(seed=seed, start="sampling")
    singles = [make_env(name, **params) for _ in range(n)]
    for single, start in zip(singles, starts, strict=True):
        single.reset(options={"state": start})
    rng = np.random.default_rng(seed)
    for _ in range(30):
        actions = env.sample_actions(rng, n)
        s2, reward, terminated, truncated, applied = batch.step(actions)
        for i, single in enumerate(singles):
            obs, r, term, trunc, info = single.step(actions[i])
            np.testing.assert_array_equal(obs, s2[i])
            assert (r, term, trunc) == (reward[i], terminated[i], truncated[i])
            np.testing.assert_array_equal(info["action"], applied[i])


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_reset_draws_from_the_start_boxes(name, params):
    env = make_env(name, **params)
    batch = env.vector(500)
    for start, box in (("eval", env.start_space), ("sampling", env.sampling_space)):
        s = batch.reset(seed=1, start=start)
        assert box.contains(s)
    assert np.all(env.sampling_space.low <= env.start_space.low)
    assert np.all(env.sampling_space.high >= env.start_space.high)


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_truncation_at_the_time_limit(name, params):
    env = make_env(name, **params)
    batch = env.vector(3)
    batch.reset(seed=0)
    for _ in range(env.max_episode_steps - 1):
        _, _, _, truncated, _ = batch.step(np.zeros((3, len(env.action_names))))
        assert not truncated.any()
    _, _, terminated, truncated, _ = batch.step(np.zeros((3, len(env.action_names))))
    assert np.all(terminated | truncated)
    assert batch.done.all()


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_the_batch_draws_from_the_generator_passed_in(name, params):
    env = make_env(name, **params)
    rng = np.random.default_rng(4)
    batch = env.vector(6, rng=rng)
    assert batch.rng is rng and batch.subset(np.arange(6) < 3).rng is rng
    s = batch.reset(start="sampling")
    np.testing.assert_array_equal(s, env.vector(6, rng=np.random.default_rng(4)).reset(
        start="sampling"))
    np.testing.assert_array_equal(s, env.vector(6).reset(seed=4, start="sampling"))
    with pytest.raises(ParameterError, match="rng: expected a numpy Generator"):
        env.vector(2, rng=4)
