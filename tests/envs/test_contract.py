"""The environment contract (ArmrlEnv's docstring) over every registered environment:
``check_env`` on each, its single checks over many seeds, and broken environments it
must catch."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.envs import ENVS, STARTS, ArmEnv, Box, EnvContractError, MountainCarEnv, make_env
from armrl.envs.check import check_batch_equals_singles, check_bounds, check_env
from armrl.errors import ArmrlError, ParameterError

CONFIGS = [
    ("arm", {"resistance": 3.0, "goal": 0.0792, "start": "random"}),
    ("arm", {"resistance": 0.0, "goal": 0.1081, "start": "zero"}),
    ("cartpole", {"pole_mass": 1.0, "discrete": False}),
    ("cartpole", {"pole_mass": 0.1, "discrete": True}),
    ("mountaincar", {}),
    ("pendulum", {"g": 10.0}),
    ("pendulum", {"g": 9.81}),
    ("reach", {"resistance": 1.5, "goal": (0.06, 0.03), "start": "random"}),
    ("reach", {"resistance": 0.0, "goal": (0.1, -0.02, 0.05), "start": "zero"}),
]
IDS = [f"{n}-{'-'.join(map(str, p.values()))}" for n, p in CONFIGS]


def test_every_registered_environment_is_covered():
    assert {name for name, _ in CONFIGS} == set(ENVS)


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_every_registered_environment_keeps_the_contract(name, params):
    check_env(make_env(name, **params))


def test_the_start_vocabulary_is_exported_once():
    from armrl.envs import core

    assert STARTS == ("eval", "sampling", "zero") and core.STARTS is STARTS


@pytest.mark.parametrize(("name", "dt"), [("arm", 0.005), ("cartpole", 0.02),
                                          ("mountaincar", None), ("pendulum", 0.05)])
def test_every_environment_declares_its_time_step(name, dt):
    assert ENVS[name].load().dt == dt and make_env(name).dt == dt


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
def test_another_seed_gives_another_rollout(name, params):
    """check_env checks that the same seed repeats; here another seed must not."""
    env = make_env(name, **params)
    rollouts = []
    for seed in (7, 8):
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(60):
            obs, reward, terminated, truncated, _ = env.step(env.sample_actions(rng, 1)[0])
            out.append(np.r_[obs, reward])
            if terminated or truncated:
                break
        rollouts.append(np.concatenate(out))
    assert not np.array_equal(*rollouts)


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(0.0, 50.0))
def test_states_stay_in_bounds_for_any_seed(name, params, seed, scale):
    check_bounds(make_env(name, **params), seed, scale=scale)


@pytest.mark.parametrize(("name", "params"), CONFIGS, ids=IDS)
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_batch_equals_n_single_environments_for_any_seed(name, params, seed):
    check_batch_equals_singles(make_env(name, **params), seed)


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


@pytest.mark.parametrize(("name", "params"), CONFIGS[:3], ids=IDS[:3])
def test_a_reset_leaves_the_states_the_last_step_returned_alone(name, params):
    """Restarting some episodes writes new states, not into the array a step gave out
    (a hook or a caller may still hold it)."""
    batch = make_env(name, **params).vector(4, rng=np.random.default_rng(0))
    batch.reset()
    s2 = batch.step(np.zeros((4, 1)))[0]
    kept = s2.copy()
    new = batch.reset(mask=np.array([True, False, True, False]))
    np.testing.assert_array_equal(s2, kept)
    np.testing.assert_array_equal(new[[1, 3]], kept[[1, 3]])


# -- broken environments check_env must catch -------------------------------------------
class WrongObsShape(ArmEnv):
    """reset returns one entry too many."""

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        return np.r_[obs, 0.0], info


class LeavesBounds(MountainCarEnv):
    """Neither the action nor the velocity is clipped: an action far outside the action
    bounds pushes the state out of the state bounds."""

    def control(self, a):
        return a

    def dynamics(self, s, a):
        p, v = s[:, 0], s[:, 1]
        v2 = v + a[:, 0] * self.power - self.hill * np.cos(3 * p)
        return np.column_stack([np.clip(p + v2, self.p_min, self.p_max), v2])


class BatchDiffers(ArmEnv):
    """The dynamics depend on how many rows are stepped together."""

    def dynamics(self, s, a):
        return self.observation_space.clip(super().dynamics(s, a) + 1e-4 * (len(s) - 1))


class NoTimeStep(MountainCarEnv):
    """Declares no dt (the base class has none)."""

    def __getattribute__(self, name):
        if name == "dt":
            raise AttributeError(name)
        return super().__getattribute__(name)


class IgnoresTheSeed(ArmEnv):
    """Draws its starts from a fresh generator whatever the seed."""

    def reset(self, *, seed=None, options=None):
        return super().reset(seed=None, options=options)


class NumpyBools(ArmEnv):
    """step returns numpy bools, not Python bools."""

    def step(self, action):
        obs, r, term, trunc, info = super().step(action)
        return obs, r, np.bool_(term), np.bool_(trunc), info


class StartOutside(ArmEnv):
    """Evaluation starts wider than the sampling starts."""

    def __init__(self):
        super().__init__()
        self.sampling_space = Box([0.0, 0.0], [0.1, 0.1])


@pytest.mark.parametrize(("broken", "message"), [
    (WrongObsShape, r"reset and step: reset's obs has shape \(3,\), expected \(2,\)"),
    (LeavesBounds, r"bounds: the states after step 1 .* outside Box"),
    (BatchDiffers, r"batch equals singles: row 0 of the batch differs"),
    (NoTimeStep, r"declarations: declares no dt"),
    (IgnoresTheSeed, r"same seed: two rollouts after reset\(seed=0\)"),
    (NumpyBools, r"reset and step: step's terminated and truncated must be bool"),
    (StartOutside, r"start boxes: start_space .* is not inside sampling_space"),
])
def test_check_env_names_what_a_broken_environment_breaks(broken, message):
    with pytest.raises(EnvContractError, match=message) as caught:
        check_env(broken())
    assert isinstance(caught.value, ArmrlError) and broken.__name__ in str(caught.value)


def test_an_exception_inside_the_environment_is_named_and_chained():
    class Crashes(ArmEnv):
        def outcome(self, s, a, s2):
            raise RuntimeError("boom")

    with pytest.raises(EnvContractError, match="reset and step: the environment raised "
                                               "RuntimeError: boom") as caught:
        check_env(Crashes())
    assert isinstance(caught.value.__cause__, RuntimeError)


class ClaimsNoSuccess(ArmEnv):
    """Declares no success, yet counts terminated episodes as successes."""

    has_success = False


class RefusesSampling(ArmEnv):
    """Starts from given states but refuses the sampling starts."""

    def start_box(self, start):
        if start == "sampling":
            raise ParameterError("no sampling starts")
        return super().start_box(start)


@pytest.mark.parametrize(("broken", "message"), [
    (ClaimsNoSuccess, r"reset and step: declares no success \(has_success False\) but "
                      r"is_success gives True"),
    (RefusesSampling, r"start 'sampling' is refused"),
])
def test_check_env_catches_a_broken_success_or_start_declaration(broken, message):
    with pytest.raises(EnvContractError, match=message):
        check_env(broken())
