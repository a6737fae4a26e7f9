"""The reach (``armrl.envs.reach``): the arm's pen on two or three axes."""

import re

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.cli import cli
from armrl.envs import make_env
from armrl.envs.registry import ARM_WORKSPACE, REACH_WORKSPACE
from armrl.errors import ParameterError


def test_one_step_from_rest_by_hand():
    """f = (1, -0.5, 0) N, k = 0: each axis accelerates at f / m (eq. 3.1-3.4)."""
    env = make_env("reach", goal=(0.06, 0.03, -0.02))
    s2 = env.dynamics(np.zeros((1, 6)), np.array([[1.0, -0.5, 0.0]]))[0]
    m, dt = 0.0843, 0.005
    v = np.array([1.0, -0.5, 0.0]) / m * dt
    np.testing.assert_allclose(s2[3:], v)
    np.testing.assert_allclose(s2[:3], np.array([1.0, -0.5, 0.0]) / m * dt**2 / 2 + v * dt)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31), k=st.floats(0.0, 3.0), d=st.sampled_from([2, 3]))
def test_the_x_axis_is_the_arm_to_the_bit(seed, k, d):
    """Along x the reach is the arm (same bounds); y and z follow the same equations
    inside their own bounds."""
    rng = np.random.default_rng(seed)
    reach = make_env("reach", resistance=k, goal=(0.06, 0.0, 0.0)[:d])
    arm = make_env("arm", resistance=k)
    s = rng.uniform(reach.observation_space.low * 1.2, reach.observation_space.high * 1.2,
                    (64, 2 * d))
    a = rng.uniform(-1, 1, (64, d))
    s2 = reach.dynamics(s, a)
    np.testing.assert_array_equal(s2[:, [0, d]], arm.dynamics(s[:, [0, d]], a[:, :1]))
    for i, (lo, hi) in enumerate(REACH_WORKSPACE[:d]):
        assert (s2[:, i] >= lo).all() and (s2[:, i] <= hi).all()
    assert REACH_WORKSPACE[0] == ARM_WORKSPACE


def test_the_goal_is_a_ball_and_stopped_means_speed():
    env = make_env("reach", goal=(0.06, 0.03, -0.02))
    goal = np.array([0.06, 0.03, -0.02])
    diagonal = np.ones(3) / np.sqrt(3)
    rows = np.array([
        [*(goal + 0.005 * diagonal), 0.009, 0.0, 0.0],   # inside, slow: reached
        [*(goal + 0.0055 * diagonal), 0.0, 0.0, 0.0],    # 5.5 mm away: not
        [*goal, 0.0071, 0.0071, 0.0],                    # speed 0.01004: not stopped
        [*(goal + np.array([0.005, 0.0, 0.0])), 0.0, 0.0, 0.0],  # one axis, inside: reached
    ])
    reward, terminated = env.outcome(rows, np.zeros((4, 3)), rows)
    np.testing.assert_array_equal(terminated, [True, False, False, True])
    np.testing.assert_array_equal(reward, [0.0, -1.0, -1.0, 0.0])


def test_names_spaces_and_parameters_follow_the_goals_length():
    plane = make_env("reach", goal="0.06,0.03")
    space = make_env("reach", goal=[0.06, 0.03, -0.02], start="zero")
    assert plane.state_names == ("x", "y", "xdot", "ydot")
    assert space.action_names == ("fx", "fy", "fz")
    assert space.params == {"resistance": 0.0, "goal": (0.06, 0.03, -0.02), "start": "zero"}
    np.testing.assert_array_equal(space.start_space.high, np.zeros(6))
    np.testing.assert_array_equal(plane.observation_space.low, [-0.02, -0.08, -0.5, -0.5])


@pytest.mark.parametrize(("goal", "message"), [
    ("0.06", "expected 2 or 3 coordinates"), ("0.06,0,0,0", "expected 2 or 3 coordinates"),
    ("0.06,0.2", "y = 0.2 m is outside the workspace [-0.08, 0.08]"),
    ("0.2,0", "x = 0.2 m is outside the workspace"), ("0.06,nan", "expected a number"),
])
def test_a_bad_goal_is_refused_naming_the_parameter(goal, message):
    with pytest.raises(ParameterError, match=f"reach: parameter 'goal'.*{re.escape(message)}"):
        make_env("reach", goal=goal)


def test_sample_fqi_learn_and_evaluate_run_on_the_reach(tmp_path):
    def invoke(*args):
        return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")

    task = ["--env", "reach", "--param", "goal=0.06,0.03,-0.02", "--param", "resistance=1.5"]
    for args in (["sample", *task, "--n", 400, "-o", tmp_path / "r.parquet"],
                 ["fqi", "--samples", tmp_path / "r.parquet", "--n-init", 2, "--n-fqi", 1,
                  "-o", tmp_path / "fqi"],
                 ["learn", *task, "--learners", 2, "--cycles", 2, "--eval-episodes", 1,
                  "--final-episodes", 1, "-o", tmp_path / "learn"],
                 ["evaluate", "--policy", tmp_path / "learn/policy_best.joblib", *task,
                  "--episodes", 2]):
        result = invoke(*args)
        assert result.exit_code == 0, (args[0], result.output)
    bad = invoke("sample", "--env", "reach", "--param", "goal=0.06,0.5", "--n", 10, "-o",
                 tmp_path / "x.parquet")
    assert bad.exit_code == 2 and "y = 0.5 m is outside" in bad.stderr
    assert not (tmp_path / "x.parquet").exists()
