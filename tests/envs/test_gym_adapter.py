"""The gym:<id> adapter: the contract, true rewards recomputed, typed parameters, starts,
declared success and infinite bounds (issue 14, item 2)."""

import json

import numpy as np
import pytest

from armrl.envs import check_env, make_env
from armrl.envs.gym_adapter import typed_value
from armrl.errors import ParameterError
from armrl.rl.rollout import checked_act

gymnasium = pytest.importorskip("gymnasium")

UNBOUNDED = "ArmrlTestUnbounded-v0"  # an id armrl knows nothing of, with infinite bounds


class Unbounded(gymnasium.Env):
    """x' = x + a on an unbounded line; terminated beyond |x| = 3."""

    observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(-1, 1, 2)
        return self.x.copy(), {}

    def step(self, action):
        self.x = self.x + float(action[0])
        return self.x.copy(), -float(abs(self.x[0])), bool(abs(self.x[0]) > 3), False, {}


if UNBOUNDED not in gymnasium.registry:
    gymnasium.register(UNBOUNDED, entry_point=Unbounded, max_episode_steps=20)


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


def test_a_task_whose_package_is_missing_names_the_extra_to_install(monkeypatch, tmp_path):
    """Without ``mujoco`` Gymnasium's MuJoCo tasks raise DependencyNotInstalled when made:
    one line naming the task and ``armrl[mujoco]``, exit 2, nothing written."""
    def missing(env_id, **kwargs):
        raise gymnasium.error.DependencyNotInstalled('MuJoCo is not installed, run `pip '
                                                     'install "gymnasium[mujoco]"`')

    monkeypatch.setattr(gymnasium, "make", missing)
    with pytest.raises(ParameterError, match=r"gym:Reacher-v5: needs a package .*armrl\[mujoco\]"):
        make_env("gym:Reacher-v5")
    result = _invoke("learn", "--env", "gym:Reacher-v5", "-o", tmp_path / "out")
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert result.stderr.strip().splitlines()[-1].startswith("armrl: error: gym:Reacher-v5: ")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("box", [("nan,0", "1,1"), ("-inf,0", "1,1"), ("0,0", "1"),
                                 ("1,0", "0,1")])
def test_a_bad_box_on_the_command_line_is_one_line_and_writes_nothing(box, tmp_path):
    result = _invoke("learn", "--env", f"gym:{UNBOUNDED}", "--learners", 1, "--cycles", 1,
                     "--box-low", box[0], "--box-high", box[1], "-o", tmp_path / "out")
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armrl: error: ") and "box" in lines[0]
    assert not (tmp_path / "out").exists()


def test_unknown_gymnasium_id_is_a_parameter_error():
    with pytest.raises(ParameterError, match="cannot make it"):
        make_env("gym:NoSuchEnv-v0")


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "MountainCarContinuous-v0", UNBOUNDED])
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


def _wrapped_transitions(env, seed, steps=300):
    """(s, a, s2, reward, terminated) of the wrapped step from wide random starts."""
    rng = np.random.default_rng(seed)
    batch = env.vector(6, rng=rng)
    s = batch.reset(start="sampling")
    rows = []
    for _ in range(steps // 6):
        a = env.sample_actions(rng, 6) * 1.5  # beyond the bounds too: clipped
        s2, r, term, trunc, applied = batch.step(a)
        rows.append((s.copy(), a, s2.copy(), r, term))  # a reset writes into s2
        s = batch.reset(mask=batch.done, start="sampling") if batch.done.any() else s2
    return [np.concatenate(x) for x in zip(*rows, strict=True)]


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "MountainCarContinuous-v0"])
def test_the_true_reward_is_the_wrapped_steps_reward_recomputed_from_s_a_s2(env_id):
    env = make_env(f"gym:{env_id}")
    s, a, s2, r, term = _wrapped_transitions(env, 0)
    reward, terminated = env.outcome(s, a, s2)
    np.testing.assert_allclose(reward, r, rtol=0, atol=2e-5)  # float32 observations
    np.testing.assert_array_equal(terminated, term)
    if env_id == "MountainCarContinuous-v0":
        assert term.any() and not term.all()  # both kinds of rows were checked


def test_the_mountain_cars_true_reward_follows_its_goal_velocity():
    env = make_env("gym:MountainCarContinuous-v0", goal_velocity="0.05")
    s2 = np.array([[0.5, 0.01], [0.5, 0.06]])
    reward, terminated = env.outcome(s2, np.zeros((2, 1)), s2)
    assert terminated.tolist() == [False, True] and reward.tolist() == [0.0, 100.0]


def test_an_unknown_ids_true_reward_is_a_one_line_parameter_error():
    env = make_env(f"gym:{UNBOUNDED}")
    with pytest.raises(ParameterError, match=r"reward 'true': gym:ArmrlTestUnbounded-v0: "
                                             r"armrl cannot recompute .* give 'own'"):
        env.outcome(np.zeros((1, 2)), np.zeros((1, 1)), np.zeros((1, 2)))


@pytest.mark.parametrize(("text", "value"), [
    ("50", 50), ("-3", -3), ("9.81", 9.81), ("1e-3", 0.001), ("true", True),
    ("False", False), ("none", None), ("rgb_array", "rgb_array"), ("inf", "inf"),
    ("nan", "nan"), (2.5, 2.5), (None, None)])
def test_command_line_strings_become_typed_gym_keyword_values(text, value):
    assert typed_value(text) == value and type(typed_value(text)) is type(value)


def test_typed_parameters_reach_gymnasium_make():
    env = make_env("gym:Pendulum-v1", g="9.81", max_episode_steps="50")
    assert env.gym_env.unwrapped.g == 9.81 and env.max_episode_steps == 50
    assert env.params == {"gamma": 0.99, "success": "auto", "g": 9.81, "max_episode_steps": 50}
    env.reset(seed=0)
    steps = 1
    while not env.step([0.0])[3]:
        steps += 1
    assert steps == 50


def test_sampling_starts_are_wide_and_differ_from_the_wrapped_reset():
    env = make_env("gym:Pendulum-v1")
    wide = env.vector(400, rng=np.random.default_rng(0)).reset(start="sampling")
    own = env.vector(400, rng=np.random.default_rng(0)).reset(start="eval")
    assert np.abs(own[:, 2]).max() <= 1.0  # Pendulum's own reset: |thetadot| <= 1
    assert np.abs(wide[:, 2]).max() > 7.0 and wide[:, 2].std() > 4.0  # uniform over [-8, 8]
    np.testing.assert_allclose(np.hypot(wide[:, 0], wide[:, 1]), 1.0, atol=1e-6)


@pytest.mark.parametrize(("env_id", "state", "wrapped"), [
    ("Pendulum-v1", [np.cos(2.5), np.sin(2.5), -4.0], [2.5, -4.0]),
    ("MountainCarContinuous-v0", [0.3, 0.02], [0.3, 0.02])])
def test_a_given_start_steps_as_gymnasium_does_from_that_state(env_id, state, wrapped):
    env = make_env(f"gym:{env_id}")
    obs, _ = env.reset(seed=1, options={"state": state})
    np.testing.assert_array_equal(obs, state)
    reference = gymnasium.make(env_id)
    reference.reset(seed=1)
    reference.unwrapped.state = np.array(wrapped, dtype=env.task.state_dtype)
    for a in (0.7, -1.0, 0.2):
        mine, want = env.step([a]), reference.step(np.array([a], dtype=np.float32))
        np.testing.assert_allclose(mine[0], want[0], rtol=0, atol=1e-6)
        assert mine[1] == pytest.approx(float(want[1]), abs=1e-5)


def test_a_start_that_observes_no_state_is_refused():
    env = make_env("gym:Pendulum-v1")
    with pytest.raises(ParameterError, match="is the observation of no state"):
        env.reset(options={"state": [0.5, 0.5, 0.0]})


def test_an_unknown_id_refuses_sampling_and_given_starts_rather_than_ignoring_them():
    env = make_env(f"gym:{UNBOUNDED}")
    with pytest.raises(ParameterError, match="start 'sampling': armrl cannot set"):
        env.vector(2).reset(start="sampling")
    with pytest.raises(ParameterError, match="cannot start from a given state"):
        env.reset(options={"state": [0.0, 0.0]})


def test_success_is_declared_per_task_and_none_where_there_is_none():
    term, trunc = np.array([True, False]), np.array([False, True])
    pendulum, car = make_env("gym:Pendulum-v1"), make_env("gym:MountainCarContinuous-v0")
    assert not pendulum.has_success and not pendulum.is_success(term, trunc).any()
    assert car.has_success and car.is_success(term, trunc).tolist() == [True, False]
    unknown = make_env(f"gym:{UNBOUNDED}")
    assert not unknown.has_success  # nothing known: no success unless the user says one
    told = make_env(f"gym:{UNBOUNDED}", success="truncated")
    assert told.has_success and told.is_success(term, trunc).tolist() == [False, True]
    with pytest.raises(ParameterError, match="'success': expected one of"):
        make_env("gym:Pendulum-v1", success="upright")


def test_infinite_bounds_are_never_probed_and_the_basis_box_comes_from_data():
    """checked_act never calls a policy at infinite states; the learner's box, where the
    bounds are infinite, is the 1-99% quantiles of a fixed-seed random-action probe (the
    same every time), or the options' (issue 24, item 2)."""
    from armrl.rl.params import BOX_QUANTILES, DPGParams, _probe_states

    env = make_env(f"gym:{UNBOUNDED}")
    seen = []

    class Probe:
        def act(self, s):
            seen.append(s)
            return np.zeros((len(s), 1))

    checked_act(env, Probe())
    assert np.isfinite(seen[0]).all()
    assert not np.isfinite(env.dpg_defaults()["basis_low"]).any()
    cfg = DPGParams().resolve(env)
    assert cfg == DPGParams().resolve(make_env(f"gym:{UNBOUNDED}"))
    states = _probe_states(env)
    low, high = np.asarray(cfg["basis_low"]), np.asarray(cfg["basis_high"])
    np.testing.assert_allclose(low, np.quantile(states, BOX_QUANTILES[0], axis=0))
    inside = np.mean(np.all((states >= low) & (states <= high), axis=1))
    assert 0.9 < inside < 1.0 and cfg["box_from"].endswith("quantiles of a probe")
    given = DPGParams(box_low=(-1.0, -2.0), box_high=(1.0, 2.0)).resolve(env)
    assert (given["basis_low"], given["basis_high"], given["box_from"]) == (
        (-1.0, -2.0), (1.0, 2.0), "option")


@pytest.mark.parametrize(("low", "high", "message"), [
    ((-1.0,), (1.0,), "need 2 finite values each"),
    ((1.0, 0.0), (-1.0, 1.0), "each low < high"),
    ((-1.0, -1.0), None, "give both or neither"),
    ((np.nan, -1.0), (1.0, 1.0), "need 2 finite values each"),
    ((-np.inf, -1.0), (1.0, 1.0), "need 2 finite values each"),
    ((), (), "need 2 finite values each"),
])
def test_a_bad_box_option_is_refused_naming_it(low, high, message):
    from armrl.rl.params import DPGParams

    with pytest.raises(ParameterError, match=message):
        DPGParams(box_low=low, box_high=high).resolve(make_env(f"gym:{UNBOUNDED}"))


def test_a_box_from_samples_refuses_a_constant_dimension_naming_the_file_and_state():
    from armrl.rl.params import DPGParams

    states = np.column_stack([np.linspace(-1, 1, 50), np.full(50, 0.5)])
    with pytest.raises(ParameterError, match=r"s.parquet: state o1 is constant .*--box-low"):
        DPGParams().resolve(make_env(f"gym:{UNBOUNDED}"), states, "s.parquet")


def _invoke(*args):
    from click.testing import CliRunner

    from armrl.cli import cli

    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def test_the_command_line_recomputes_a_known_ids_reward_and_refuses_an_unknown_ones(tmp_path):
    pend = tmp_path / "pend.parquet"
    out = _invoke("sample", "--env", "gym:Pendulum-v1", "--param", "g=9.81", "--param",
                  "max_episode_steps=50", "--n", "60", "-o", pend)
    assert out.exit_code == 0, out.output
    out = _invoke("fqi", "--samples", pend, "--reward", "true", "--n-init", "2", "--n-fqi",
                  "1", "--max-depth", "3", "-o", tmp_path / "fqi")
    assert out.exit_code == 0, out.output
    out = _invoke("evaluate", "--policy", tmp_path / "fqi" / "pi_tree.joblib", "--env",
                  "gym:Pendulum-v1", "--episodes", "2", "--json")
    assert out.exit_code == 0 and '"success_rate": null' in out.output, out.output
    out = _invoke("evaluate", "--policy", tmp_path / "fqi" / "pi_tree.joblib", "--env",
                  "gym:Pendulum-v1", "--episodes", "2")
    assert "no success declared" in out.output and "success 0%" not in out.output
    other = tmp_path / "other.parquet"
    assert _invoke("sample", "--env", f"gym:{UNBOUNDED}", "--start", "eval", "--n", "30",
                   "-o", other).exit_code == 0
    out = _invoke("fqi", "--samples", other, "--reward", "true", "--n-init", "1", "--n-fqi",
                  "1", "-o", tmp_path / "recorded")  # the rewards its step returned
    assert out.exit_code == 0, out.output
    assert out.stderr.strip().splitlines() == [
        f"armrl: warning: {other}: gym:{UNBOUNDED}'s true reward cannot be recomputed from "
        "(s, a, s'): the rewards the environment returned while armrl sampled this file are "
        "used"]
    from armrl.io.transitions import read_transitions, write_transitions

    relabelled = tmp_path / "relabelled.parquet"  # e.g. an import: no record of its rewards
    tr = read_transitions(other)
    tr.reward_source = ""
    write_transitions(relabelled, tr)
    out = _invoke("fqi", "--samples", relabelled, "--reward", "true", "-o", tmp_path / "bad")
    lines = out.stderr.strip().splitlines()
    assert out.exit_code == 2 and len(lines) == 1 and "Traceback" not in out.output
    assert lines[0].startswith(f"armrl: error: {relabelled}: reward 'true': "
                               f"gym:{UNBOUNDED}'s reward cannot be recomputed")
    assert not (tmp_path / "bad").exists()
    out = _invoke("sample", "--env", f"gym:{UNBOUNDED}", "--start", "sampling", "--n", "30",
                  "-o", tmp_path / "x.pq")
    assert out.exit_code == 2 and "start 'sampling': armrl cannot set" in out.stderr


def test_learn_and_fqi_run_where_the_bounds_are_infinite_and_record_their_box(tmp_path):
    """Before, both were refused ('observation bounds are infinite'), fqi after its fits:
    now learn's box comes from the probe, fqi's from the samples' quantiles, recorded in
    the outputs and the policies' sidecars; an option overrides it."""
    from armrl.io.tables import read_table

    env = ["--env", f"gym:{UNBOUNDED}"]
    result = _invoke("learn", *env, "--learners", 2, "--cycles", 2, "--eval-episodes", 1,
                     "--final-episodes", 1, "-o", tmp_path / "learn")
    assert result.exit_code == 0, result.output
    _, meta = read_table(tmp_path / "learn/curve.parquet")
    sidecar = json.loads((tmp_path / "learn/policy_best.joblib.json").read_text())
    assert meta["settings"]["box_from"].endswith("quantiles of a probe")
    assert sidecar["params"]["basis_low"] == meta["settings"]["basis_low"]
    assert np.isfinite(sidecar["params"]["basis_high"]).all()

    samples = tmp_path / "s.parquet"
    assert _invoke("sample", *env, "--n", 300, "--start", "eval", "-o", samples).exit_code == 0
    result = _invoke("fqi", "--samples", samples, "--reward", "own", "--n-init", 1,
                     "--n-fqi", 1, "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "fqi/summary.json").read_text())
    assert summary["box_from"] == "0.01-0.99 quantiles of the samples"
    assert json.loads((tmp_path / "fqi/pi_linear.joblib.json").read_text())["params"][
        "basis_low"] == summary["basis_low"]
    result = _invoke("fqi", "--samples", samples, "--reward", "own", "--n-init", 1,
                     "--n-fqi", 1, "--box-low", "-5,-5", "--box-high", "5,5",
                     "-o", tmp_path / "fqi2")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "fqi2/summary.json").read_text())
    assert (summary["basis_low"], summary["box_from"]) == ([-5.0, -5.0], "option")


def test_sample_start_auto_takes_the_wrapped_reset_where_no_state_can_be_set(tmp_path):
    """``sample`` on an id armrl cannot set (every MuJoCo task): the default start is the
    wrapped reset, said in one warning line (before, 'sampling' was refused)."""
    result = _invoke("sample", "--env", f"gym:{UNBOUNDED}", "--n", 50, "-o",
                     tmp_path / "s.parquet")
    assert result.exit_code == 0, result.output
    assert result.stderr.strip().splitlines() == [
        f"armrl: warning: gym:{UNBOUNDED}: random samples start from the evaluation starts "
        "(start 'eval'): armrl cannot set this environment's state"]
    assert make_env(f"gym:{UNBOUNDED}").random_start == "eval"
    assert make_env("gym:Pendulum-v1").random_start == "sampling"


def test_beyond_two_dimensions_a_wrapped_task_learns_on_the_unclamped_linear_basis():
    """gym:Pendulum-v1 (3-D observation) defaults to the linear basis and its step sizes,
    theta unclamped there; a 2-D task (MountainCarContinuous-v0) keeps the one-hot grid,
    and --basis tabular the generic step sizes."""
    from armrl.envs.gym_adapter import LINEAR_STEPS
    from armrl.rl.basis import make_basis
    from armrl.rl.dpg import CopdacQ
    from armrl.rl.params import DPGParams

    env = make_env("gym:Pendulum-v1")
    cfg = DPGParams().resolve(env)
    assert cfg["basis"] == "linear"
    assert {k: cfg[k] for k in LINEAR_STEPS} == LINEAR_STEPS
    assert DPGParams(basis="tabular").resolve(env)["alpha_theta"] == 0.003
    assert DPGParams().resolve(make_env("gym:MountainCarContinuous-v0"))["basis"] == "tabular"
    agent = CopdacQ(make_basis(cfg), 1, env.action_space.low, env.action_space.high,
                    gamma=0.9, alpha_theta=1.0, alpha_w=1.0, alpha_v=1.0)
    big = np.full_like(agent.theta, 50.0)
    np.testing.assert_array_equal(agent.feasible(big), big)  # never clamped
