"""Whole compiled episodes (armrl.rl.fused) against the numpy loops they stand in for."""

import warnings

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.envs import make_env
from armrl.envs.arm import ArmEnv
from armrl.envs.core import control_row
from armrl.errors import InputDataError, ParameterError
from armrl.irl import IRLParams, fit_irl
from armrl.rl import fused
from armrl.rl.hooks import Hook
from armrl.rl.learn import _compiled, learn
from armrl.rl.params import LearnParams
from armrl.rl.reward import LinearReward
from armrl.rl.rollout import rollout_policy, sample_random
from armrl.transfer.biasing import Biasing


class NumpyLoopArm(ArmEnv):
    """The arm without its compiled step: learning and evaluation run the numpy loops."""

    def step_kernel(self) -> None:
        return None


TASK = {"resistance": 3.0, "goal": 0.0726}


@pytest.fixture(scope="module")
def tree_reward():
    """A small linear-leaf reward tree on the arm (CT-CSIRL on a few expert-like rows)."""
    env = make_env("arm", **TASK)
    rng = np.random.default_rng(0)
    random = sample_random(env, 600, rng)
    expert = rollout_policy(env, _Push(), 300, rng)
    fit = fit_irl(expert, random, env, IRLParams(algorithm="ct-csirl", max_depth=6,
                                                 absorbing="zero"), rng)
    assert fit.reward.kernel() is not None
    return fit.reward


class _Push:
    """Full force toward the goal, then brake: reaches it now and then."""

    def act(self, s):
        return np.where(s[:, :1] < TASK["goal"] - 0.01, 1.0, -5.0 * s[:, 1:2])


def good_basis(env, params=None):
    from armrl.rl.basis import make_basis
    from armrl.rl.params import DPGParams

    return make_basis((params or DPGParams()).resolve(env))


def results(res) -> dict:
    out = {k: getattr(res, k) for k in ("theta_final", "theta_best", "mean_return",
                                          "success_rate", "mean_steps", "zero_return",
                                          "learn_steps", "zero_success")}
    out.update(w=res.critic_final["w"], v=res.critic_final["v"])
    return {k: np.ascontiguousarray(v).tobytes() for k, v in out.items()} | {
        "champion": res.champion}


@pytest.mark.parametrize("basis", [{"basis": "tiles"}, {"basis": "tiles", "trace_decay": 0.0},
                                   {"basis": "tabular"},
                                   {"basis": "tabular", "trace_decay": 0.5, "actor_warmup": 3}])
@pytest.mark.parametrize("use_tree", [False, True])
def test_compiled_learning_gives_the_numpy_loops_bytes(basis, use_tree, tree_reward):
    params = LearnParams(learners=4, cycles=4, eval_episodes=3, final_episodes=3, **basis)
    reward = tree_reward if use_tree else None
    fast = learn(make_env("arm", **TASK), params, np.random.default_rng(11), reward=reward)
    slow = learn(NumpyLoopArm(**TASK), params, np.random.default_rng(11), reward=reward)
    assert results(fast) == results(slow)
    assert np.nansum(fast.learn_steps) > 4 * 4 * 10  # the episodes ran


@pytest.mark.parametrize("absorbing", ["worst", "best"])
def test_a_mapped_reward_learns_compiled_with_the_numpy_loops_bytes(absorbing, tree_reward):
    """A reward tree mapped for its episode ends (AbsorbingReward) runs the compiled
    episodes, its map applied after the tree's query as numpy applies it; a map that
    changes nothing would not change the learners (checked against the tree alone)."""
    from armrl.rl.reward import AbsorbingReward

    reward = AbsorbingReward(tree_reward, absorbing, -0.7, 0.4)
    assert fused.reward_tables(reward) is not None
    params = LearnParams(learners=4, cycles=4, eval_episodes=3, final_episodes=3)
    fast = learn(make_env("arm", **TASK), params, np.random.default_rng(11), reward=reward)
    slow = learn(NumpyLoopArm(**TASK), params, np.random.default_rng(11), reward=reward)
    assert results(fast) == results(slow)
    plain = learn(make_env("arm", **TASK), params, np.random.default_rng(11), reward=tree_reward)
    assert results(fast) != results(plain)


@pytest.mark.parametrize(("name", "params"), [("cartpole", {"pole_mass": 0.1}),
                                              ("cartpole", {"discrete": True}),
                                              ("mountaincar", {})])
def test_compiled_learning_on_the_other_domains_gives_the_numpy_loops_bytes(name, params):
    """Cart-pole (continuous and discrete actions: the nearest allowed value) and
    mountain car, each on its default basis."""
    fast_env, slow_env = make_env(name, **params), make_env(name, **params)
    slow_env.step_kernel = lambda: None
    assert fast_env.step_kernel() is not None
    shape = LearnParams(learners=3, cycles=3, eval_episodes=2, final_episodes=2)
    fast = learn(fast_env, shape, np.random.default_rng(5))
    slow = learn(slow_env, shape, np.random.default_rng(5))
    assert results(fast) == results(slow)


@pytest.mark.parametrize("goal", [(0.06, 0.03), (0.06, 0.03, -0.02)])
def test_compiled_learning_on_the_reach_gives_the_numpy_loops_bytes(goal):
    """The reach in the plane and in space, on a coarse tile grid (its default linear
    basis has no compiled form yet: the learners run the numpy loop there)."""
    fast_env, slow_env = (make_env("reach", resistance=1.5, goal=goal) for _ in range(2))
    slow_env.step_kernel = lambda: None
    assert fast_env.step_kernel() is not None
    shape = LearnParams(learners=3, cycles=3, eval_episodes=2, final_episodes=2,
                        basis="tiles", bins=(3,) * (2 * len(goal)), tilings=2)
    assert fused.kernels(fast_env, good_basis(fast_env, shape)) is not None
    fast = learn(fast_env, shape, np.random.default_rng(5))
    slow = learn(slow_env, shape, np.random.default_rng(5))
    assert results(fast) == results(slow)


def test_a_kernel_that_is_not_numpys_is_not_used(monkeypatch):
    """A compiled step whose bits differ from the numpy dynamics (here: another mass)
    is refused, once per task, and the learners run the numpy loop."""
    from armrl.envs.core import StepKernel, verified

    monkeypatch.setattr("armrl.envs.core._VERIFIED", {})
    env = make_env("arm", resistance=1.5, goal=0.0528)
    good = env.step_kernel()
    constants = good.constants.copy()
    constants[1] *= 1.01
    monkeypatch.setattr(ArmEnv, "step_kernel",
                        lambda self: verified(self, StepKernel(good.step, constants)))
    odd = make_env("arm", resistance=1.25, goal=0.0528)
    assert odd.step_kernel() is None and fused.kernels(odd, good_basis(odd)) is None
    assert verified(env, good) is good  # checked before: kept


def test_compiled_learning_from_the_zero_start_and_with_a_time_limit_cut(tree_reward):
    """Zero starts (Fig. 4.2(b)) and episodes cut at the limit: still the same bytes."""
    params = LearnParams(learners=3, cycles=3, eval_episodes=2, final_episodes=2,
                         start="zero", sigma=0.05)
    fast = learn(make_env("arm", **TASK), params, np.random.default_rng(2), reward=tree_reward)
    slow = learn(NumpyLoopArm(**TASK), params, np.random.default_rng(2), reward=tree_reward)
    assert results(fast) == results(slow)
    assert (fast.learn_steps == ArmEnv.max_episode_steps).any()


def test_diverging_learners_are_stopped_alike():
    """Step sizes far too large: the same learners stop at the same cycle, with the same
    warning (or the same error once all have), either way."""
    params = LearnParams(learners=4, cycles=4, eval_episodes=2, final_episodes=2,
                         alpha_w=1e4, alpha_v=1e4, alpha_theta=1e4, clamp_theta=False)
    runs = []
    for env in (make_env("arm", **TASK), NumpyLoopArm(**TASK)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                out = results(learn(env, params, np.random.default_rng(4)))
            except ParameterError as exc:
                out = str(exc)
        runs.append((out, [str(w.message) for w in caught]))
    assert runs[0] == runs[1]
    assert runs[0][1] or isinstance(runs[0][0], str)  # something diverged


def test_a_non_finite_reward_query_is_the_numpy_paths_error(tree_reward, monkeypatch):
    """NaN weights reach the reward tree: the numpy path's one-line error, either way."""
    messages = []
    for env in (make_env("arm", **TASK), NumpyLoopArm(**TASK)):
        monkeypatch.setattr("armrl.rl.learn._agent", _nan_agent)
        with pytest.raises(InputDataError) as err:
            learn(env, LearnParams(learners=2, cycles=1, eval_episodes=1, final_episodes=1),
                  np.random.default_rng(0), reward=tree_reward)
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "non-finite" in messages[0]


def _nan_agent(env, params, cfg):
    from armrl.rl.basis import make_basis
    from armrl.rl.dpg import CopdacQ

    agent = CopdacQ(make_basis(cfg), params.learners, env.action_space.low,
                    env.action_space.high, gamma=cfg["gamma"], alpha_theta=cfg["alpha_theta"],
                    alpha_w=cfg["alpha_w"], alpha_v=cfg["alpha_v"], clamp_theta=False)
    agent.theta[1] = np.nan
    return agent


def test_what_runs_compiled_and_what_runs_the_numpy_loop(tree_reward):
    env = make_env("arm", **TASK)
    basis = learn(env, LearnParams(learners=1, cycles=1, eval_episodes=1, final_episodes=1),
                  np.random.default_rng(0)).basis
    assert _compiled(env, basis, None, ()) is not None
    assert _compiled(env, basis, tree_reward, ()) is not None
    assert _compiled(env, basis, tree_reward, (Hook(),)) is not None  # watches no step

    class Watcher(Hook):
        def on_step(self, step, agent):
            pass

    assert _compiled(env, basis, tree_reward, (Watcher(),)) is None  # no compiled form
    bias = Biasing(1, 0.1, 0.01)
    assert _compiled(env, basis, None, (bias,))[2:] == (None, bias)
    assert _compiled(env, basis, None, (bias, bias)) is None  # two pulls: no compiled form
    assert _compiled(env, basis, lambda s, a: tree_reward(s, a), ()) is None  # any callable
    linear = LinearReward("raw", np.zeros(4))
    assert _compiled(env, basis, linear, ()) is None  # no compiled form
    assert _compiled(make_env("pendulum"), basis, None, ()) is None  # no compiled step


def test_compiled_evaluation_is_the_numpy_evaluation():
    """Many linear policies, one table: returns, successes and lengths as the numpy loop's."""
    env, slow_env = make_env("arm", **TASK), NumpyLoopArm(**TASK)
    res = learn(env, LearnParams(learners=6, cycles=3, eval_episodes=1, final_episodes=1),
                np.random.default_rng(1))
    flat = res.theta_final.reshape(-1, 1)
    offset = np.repeat(np.arange(6), 5) * res.basis.n_features
    s = env.vector(30, rng=np.random.default_rng(3)).reset()
    fast = fused.LinearRows(env, res.basis, flat, offset).outcomes(s, 0)
    assert fused.LinearRows(slow_env, res.basis, flat, offset).outcomes(s, 0) is None
    from armrl.rl.rollout import evaluate_starts

    slow = evaluate_starts(slow_env, fused.LinearRows(slow_env, res.basis, flat, offset),
                           [(30, "eval")], np.random.default_rng(3))[0]
    for got, want in zip(fast, (slow.returns, slow.success, slow.steps), strict=True):
        assert np.asarray(got).tobytes() == np.asarray(want).tobytes()


@settings(max_examples=200, deadline=None)
@given(a=st.floats(allow_nan=True, allow_infinity=True, width=64),
       discrete=st.sampled_from([(), (-1.0, 1.0), (1.0, -1.0, 0.5), (0.0, 2.0, -2.0)]))
def test_the_compiled_control_is_the_numpy_control(a, discrete):
    """Clipped to the bounds, NaN kept, nearest discrete value with numpy's tie rule."""
    env = make_env("arm")
    env.discrete_actions = discrete or None
    want = env.control(np.array([[a]]))[0]
    got = np.empty(1)
    control_row(np.array([a]), env.action_space.low, env.action_space.high,
                np.asarray(discrete, dtype=np.float64), got)
    assert got.tobytes() == want.tobytes()


def test_the_compiled_arm_step_is_dynamics_and_outcome():
    env = make_env("arm", **TASK)
    rng = np.random.default_rng(0)
    s = rng.uniform([-0.03, -0.6], [0.16, 0.6], (500, 2))
    s[:100] = rng.uniform([0.07, -0.01], [0.075, 0.01], (100, 2))  # some reach the goal
    a = rng.uniform(-1, 1, (500, 1))
    s2, (r, terminated) = env.dynamics(s, a), env.outcome(s, a, env.dynamics(s, a))
    kernel = env.step_kernel()
    got_s2, got_r = np.empty_like(s2), np.empty(500)
    got_t = np.array([_one_step(kernel, s[i], a[i], got_s2[i], got_r[i:i + 1])
                      for i in range(500)])
    assert got_s2.tobytes() == s2.tobytes() and got_r.tobytes() == r.tobytes()
    np.testing.assert_array_equal(got_t, terminated)
    assert terminated.any()


@numba.njit
def _call(step, s, a, c, s2, r):
    return step(s, a, c, s2, r)


def _one_step(kernel, s, a, s2, r):
    return _call(kernel.step, np.ascontiguousarray(s), np.ascontiguousarray(a),
                 kernel.constants, s2, r)
