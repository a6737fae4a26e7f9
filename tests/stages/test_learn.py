import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.tables import read_table
from armrl.io.transitions import read_transitions
from armrl.pipeline import run


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


@pytest.mark.slow
def test_learn_command_writes_curve_policies_and_trajectories(tmp_path):
    out = tmp_path / "out"
    result = invoke("learn", "--env", "arm", "--param", "resistance=0.0", "--param",
                    "goal=0.0528", "--reward", "true", "--learners", 3, "--cycles", 4,
                    "--eval-episodes", 2, "--start", "zero", "--seed", 0, "-o", out)
    assert result.exit_code == 0, result.output
    cols, meta = read_table(out / "curve.parquet", required=("learner", "cycle", "mean_return"))
    assert len(cols["learner"]) == 12 and sorted(set(cols["cycle"])) == [0, 1, 2, 3]
    assert meta["settings"]["alpha_theta"] == 0.003 and meta["domain"] == "arm"
    traj = read_transitions(out / "trajectories.parquet")
    assert traj.extra["label"][0] == "after_first_episode"
    assert np.all(traj.s[traj.step == 0] == 0)  # from the zero state
    ev = invoke("evaluate", "--env", "arm", "--param", "resistance=0.0", "--param",
                "goal=0.0528", "--policy", out / "policy_best.joblib", "--episodes", 5,
                "--json", "-o", tmp_path / "traj.parquet")
    summary = json.loads(ev.output)
    assert set(summary) >= {"mean_return", "success_rate", "mean_steps"}
    assert read_transitions(tmp_path / "traj.parquet").n_episodes == 5


def test_learn_overrides_domain_defaults_and_rejects_bad_values(tmp_path):
    result = invoke("learn", "--env", "cartpole", "--cycles", 2, "--learners", 2,
                    "--eval-episodes", 1, "--bins", "4,10", "--alpha-theta", 0.1, "-o",
                    tmp_path / "o")
    assert result.exit_code == 0, result.output
    _, meta = read_table(tmp_path / "o" / "curve.parquet")
    assert meta["settings"]["bins"] == [4, 10] and meta["settings"]["alpha_theta"] == 0.1
    bad = invoke("learn", "--env", "cartpole", "--bins", "4,x", "-o", tmp_path / "p")
    assert bad.exit_code == 2 and "bins" in bad.stderr and "expected an integer" in bad.stderr
    bad = invoke("learn", "--env", "cartpole", "--gamma", 1.5, "-o", tmp_path / "p")
    assert bad.exit_code == 2 and "must be <= 1.0" in bad.stderr
    bad = invoke("learn", "--env", "cartpole", "--bins", "4,0", "-o", tmp_path / "p")
    assert bad.exit_code == 2 and "option --bins: must be >= 1, got 0" in bad.stderr
    assert not (tmp_path / "p").exists()


@pytest.mark.slow
def test_a_manifest_chains_learn_expert_samples_and_evaluation(tmp_path):
    doc = {
        "run": "chain", "seed": 0, "domain": "cartpole", "artifacts": "artifacts",
        "tasks": [{"name": "m1", "params": {"pole_mass": 1.0}}],
        "stages": [
            {"name": "expert", "uses": "learn",
             "params": {"learners": 4, "cycles": 8, "eval_episodes": 2}},
            {"name": "demos", "uses": "sample", "params": {"n": 300},
             "inputs": {"policy": "expert.policy_best"}},
            {"name": "check", "uses": "evaluate", "params": {"episodes": 10},
             "inputs": {"policy": "expert.policy_best"}},
        ],
    }
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.ran == ["m1/expert", "m1/demos", "m1/check"], report.failed
    demos = read_transitions(tmp_path / "artifacts/chain/m1/demos/transitions.parquet")
    assert len(demos) == 300
    evaluation = json.loads((tmp_path / "artifacts/chain/m1/check/evaluation.json").read_text())
    assert evaluation["mean_return"] > 40  # better than a zero policy's ~33
    assert run(tmp_path / "m.yaml").ran == []


@pytest.mark.slow
def test_learn_actor_warmup_keeps_the_actor_still(tmp_path):
    from armrl.rl.policies import load_policy

    thetas = {}
    for warmup in (0, 10**6):  # 10**6 steps: longer than the whole run
        out = tmp_path / str(warmup)
        result = invoke("learn", "--env", "arm", "--reward", "true", "--learners", 2,
                        "--cycles", 2, "--eval-episodes", 1, "--actor-warmup", warmup,
                        "--seed", 0, "-o", out)
        assert result.exit_code == 0, result.output
        thetas[warmup] = load_policy(out / "policy_final.joblib").theta
    assert np.abs(thetas[0]).max() > 0 and not thetas[10**6].any()


@pytest.mark.slow
def test_learn_with_a_library_and_the_learners_own_reward(tmp_path):
    invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--n", 600, "--seed", 1,
           "-o", tmp_path / "train.parquet")
    added = invoke("models", "add", tmp_path / "lib", "--samples", tmp_path / "train.parquet",
                   "--reward", "true", "--name", "k3")
    assert added.exit_code == 0, added.output
    bad = invoke("learn", "--env", "arm", "--models", tmp_path / "lib", "--world-reward",
                 "mine", "-o", tmp_path / "bad")
    assert bad.exit_code == 2 and "mine" in bad.output
    out = tmp_path / "out"
    result = invoke("learn", "--env", "arm", "--param", "resistance=3.0", "--reward", "true",
                    "--models", tmp_path / "lib", "--world-reward", "own", "--learners", 2,
                    "--cycles", 1, "--eval-episodes", 1, "--seed", 0, "-o", out)
    assert result.exit_code == 0, result.output
    bias, _ = read_table(out / "bias.parquet")
    assert len(bias["step"]) > 0 and set(bias["transition_model"]) <= {"k3", ""}
