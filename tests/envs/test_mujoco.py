"""Gymnasium's MuJoCo tasks through the adapter (issue 24): the contract, and the commands
that used to refuse them.  Skipped without ``mujoco`` (``pip install 'armrl[mujoco]'``)."""

import json

import numpy as np
import pytest

from armrl.envs import check_env, make_env
from tests.reliability.helpers import invoke

pytest.importorskip("mujoco", reason="needs mujoco: pip install 'armrl[mujoco]'")

TASKS = ["InvertedPendulum-v5", "Reacher-v5", "HalfCheetah-v5"]


@pytest.fixture(autouse=True)
def _mujoco_log_elsewhere(tmp_path, monkeypatch):
    """MuJoCo writes MUJOCO_LOG.TXT (HalfCheetah's model warnings) into the working
    folder: keep it out of the repository."""
    monkeypatch.chdir(tmp_path)


@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes_on_a_mujoco_task(task):
    env = make_env(f"gym:{task}")
    check_env(env)
    assert not np.isfinite(env.observation_space.low).any()  # the case boxes from data serve


def test_mujoco_warnings_are_one_line_per_kind_and_no_log_file(tmp_path, monkeypatch):
    """HalfCheetah-v5's model file warns each time a copy is compiled; MuJoCo printed it
    and wrote MUJOCO_LOG.TXT into the working folder: now one ArmrlWarning."""
    import warnings

    import mujoco

    from armrl.envs.gym_adapter import mujoco_warnings_once
    from armrl.errors import ArmrlWarning

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(None)
    try:
        mujoco_warnings_once()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for _ in range(3):
                make_env("gym:HalfCheetah-v5")
    finally:
        mujoco.set_mju_user_warning(previous)
    assert [w.category for w in caught] == [ArmrlWarning]
    assert "settotalmass" in str(caught[0].message)
    assert not any(tmp_path.iterdir())


def test_sample_fqi_and_learn_run_on_inverted_pendulum(tmp_path):
    """Each was refused before: sample (no 'sampling' start), fqi after its fits and learn
    (infinite bounds).  The true reward is the one the environment returned."""
    env = ["--env", "gym:InvertedPendulum-v5"]
    samples = tmp_path / "s.parquet"
    result = invoke("sample", *env, "--n", 600, "-o", samples)
    assert result.exit_code == 0, result.output
    result = invoke("fqi", "--samples", samples, "--n-init", 2, "--n-fqi", 1, "-o",
                    tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    assert "rewards the environment returned" in result.stderr
    summary = json.loads((tmp_path / "fqi/summary.json").read_text())
    assert summary["box_from"] == "0.01-0.99 quantiles of the samples"
    for name in ("pi_tree", "pi_linear"):
        ev = invoke("evaluate", *env, "--policy", tmp_path / f"fqi/{name}.joblib",
                    "--episodes", 2, "--json")
        assert ev.exit_code == 0, ev.output
    result = invoke("learn", *env, "--basis", "linear", "--learners", 2, "--cycles", 2,
                    "--eval-episodes", 1, "--final-episodes", 1, "-o", tmp_path / "learn")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("task", TASKS)
def test_sampling_starts_perturb_the_reset_through_the_simulator_state(task):
    """'sampling' on a MuJoCo task: its own reset with qpos / qvel moved within
    MUJOCO_SPREAD, the same under a seed; a given start state stays refused."""
    from armrl.envs.gym_adapter import MUJOCO_SPREAD
    from armrl.errors import ParameterError

    env = make_env(f"gym:{task}")
    assert env.random_start == "sampling"
    a = env.vector(3, np.random.default_rng(1)).reset(start="sampling")
    b = env.vector(3, np.random.default_rng(1)).reset(start="sampling")
    evals = env.vector(3, np.random.default_rng(1)).reset(start="eval")
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, evals)
    nudge = env.draw_starts(np.random.default_rng(2), 1)[0]
    nq = len(env.gym_env.unwrapped.init_qpos)
    assert np.all(np.abs(nudge[:nq]) <= MUJOCO_SPREAD[0])
    assert np.all(np.abs(nudge[nq:]) <= MUJOCO_SPREAD[1])
    env.start_at(5, None)
    data = env.gym_env.unwrapped.data
    qpos, qvel = data.qpos.copy(), data.qvel.copy()
    env.start_at(5, nudge)  # the same reset, moved
    np.testing.assert_allclose(data.qpos, qpos + nudge[:nq])
    np.testing.assert_allclose(data.qvel, qvel + nudge[nq:])
    with pytest.raises(ParameterError, match="given state"):
        env.reset(options={"state": a[0]})


def test_sample_defaults_to_the_sampling_starts_on_a_mujoco_task(tmp_path):
    result = invoke("sample", "--env", "gym:InvertedPendulum-v5", "--n", 100, "-o",
                    tmp_path / "s.parquet")
    assert result.exit_code == 0 and result.stderr == "", result.output


def test_a_minari_mujoco_dataset_imports_and_fqi_runs_on_it(tmp_path):
    """A Minari-format dataset of InvertedPendulum-v5 (the layout of mujoco/
    invertedpendulum/expert-v0, made here by armrl export) -> armrl import -> fqi: on
    its stored rewards ('own'); 'true' is refused, the import being no armrl sampling."""
    pytest.importorskip("minari")
    from tests.reliability.helpers import assert_refused

    samples, root = tmp_path / "s.parquet", tmp_path / "datasets"
    assert invoke("sample", "--env", "gym:InvertedPendulum-v5", "--n", 300, "-o",
                  samples).exit_code == 0
    result = invoke("export", samples, "--dataset-id", "mujoco/invertedpendulum/test-v0",
                    "--root", root)
    assert result.exit_code == 0, result.output
    imported = tmp_path / "imported.parquet"
    result = invoke("import", root / "mujoco/invertedpendulum/test-v0", "-o", imported)
    assert result.exit_code == 0, result.output
    result = invoke("fqi", "--samples", imported, "--reward", "own", "--n-init", 1,
                    "--n-fqi", 1, "-o", tmp_path / "fqi")
    assert result.exit_code == 0, result.output
    assert_refused(invoke("fqi", "--samples", imported, "-o", tmp_path / "fqi2"),
                   str(imported), "reward 'true'", "give 'own'")


def test_the_mujoco_manifest_runs_its_chain(tmp_path):
    """configs/gym_mujoco.yaml, shrunk (2 cycles, few transitions): expert -> random ->
    CT-CSIRL -> learners on the learned and the true reward, on InvertedPendulum-v5."""
    from armrl.pipeline import run
    from tests.io.helpers import shrunk_manifest

    path = shrunk_manifest("gym_mujoco.yaml", tmp_path, {
        "cycles": 2, "learners": 2, "final_episodes": 1, "eval_episodes": 1, "n": 200})
    report = run(path)
    assert report.exit_code == 0, report.lines(False)
    assert (tmp_path / "artifacts/gym_mujoco/inverted_pendulum/learn/policy_best.joblib").exists()


def test_the_mujoco_library_manifest_runs_and_an_unmatched_library_changes_nothing(tmp_path):
    """configs/gym_mujoco_library.yaml, shrunk: two InvertedPendulum-v5 variants, the
    second task's library learners decide at their schedule (bias.parquet) and, matching
    nothing, learn exactly what their paired plain learners learn."""
    import pyarrow.parquet as pq

    from armrl.pipeline import run
    from tests.io.helpers import shrunk_manifest

    path = shrunk_manifest("gym_mujoco_library.yaml", tmp_path, {
        "cycles": 3, "learners": 2, "final_episodes": 1, "eval_episodes": 1, "n": 300})
    report = run(path)
    assert report.exit_code == 0, report.lines(False)
    second = tmp_path / "artifacts/gym_mujoco_library/noise_0.05"
    bias = pq.read_table(second / "learn/bias.parquet").to_pydict()
    assert len(bias["learner"]) > 0 and not any(bias["transition_model"])
    assert (second / "learn/curve.parquet").read_bytes() == \
        (second / "plain/curve.parquet").read_bytes()
    assert (second / "models/library").exists()


def test_a_mujoco_tasks_irl_defaults_map_the_density_agreement_with_the_end_the_worst():
    """CT-CSIRL on a MuJoCo task, fields unset: the score's agreement under the density Q,
    mapped onto [0, 1] (its end, a fall, the worst); set fields win; a classic-control id
    keeps the thesis's."""
    from armrl.irl import IRLParams, fit_irl
    from armrl.irl.csirl import resolved
    from armrl.rl.reward import AbsorbingReward, AgreementReward
    from armrl.rl.rollout import sample_random

    env = make_env("gym:InvertedPendulum-v5")
    params = resolved(IRLParams(), env)
    assert (params.reward_model, params.score_q, params.absorbing) == \
        ("score", "density", "worst")
    assert resolved(IRLParams(absorbing="zero"), env).absorbing == "zero"
    other = resolved(IRLParams(algorithm="t-csirl"), env)  # the ends' worth: every variant
    assert other.absorbing == "worst" and other.reward_model is None and other.score_q is None
    assert resolved(IRLParams(), make_env("gym:Pendulum-v1")) == IRLParams()
    rng = np.random.default_rng(0)
    demos, random = sample_random(env, 300, rng), sample_random(env, 300, rng)
    fit = fit_irl(demos, random, env, IRLParams(max_depth=3), rng)
    assert isinstance(fit.reward, AbsorbingReward) and fit.report["absorbing"] == "worst"
    assert isinstance(fit.reward.inner, AgreementReward) and fit.reward.inner.bounds is not None
    r = fit.reward(np.concatenate([demos.s, random.s]), np.concatenate([demos.a, random.a]))
    assert r.min() == 0.0 and r.max() == 1.0  # the range it was fitted on
