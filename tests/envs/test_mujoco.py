"""Gymnasium's MuJoCo tasks through the adapter (issue 24): the contract, and the commands
that used to refuse them.  Skipped without ``mujoco`` (``pip install 'armrl[mujoco]'``)."""

import json

import numpy as np
import pytest

from armrl.envs import check_env, make_env
from tests.reliability.helpers import invoke

pytest.importorskip("mujoco", reason="needs mujoco: pip install 'armrl[mujoco]'")

TASKS = ["InvertedPendulum-v5", "Reacher-v5", "HalfCheetah-v5"]


@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes_on_a_mujoco_task(task):
    env = make_env(f"gym:{task}")
    check_env(env)
    assert not np.isfinite(env.observation_space.low).any()  # the case boxes from data serve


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
