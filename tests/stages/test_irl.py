import pytest
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.artifacts import load_artifact


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


@pytest.mark.slow
def test_irl_command_then_learning_on_its_reward(tmp_path):
    env = ["--env", "cartpole", "--param", "pole_mass=1.0", "--param", "discrete=true"]
    assert invoke("sample", *env, "--n", 800, "-o", tmp_path / "random.parquet").exit_code == 0
    assert invoke("learn", *env, "--learners", 4, "--cycles", 6, "--eval-episodes", 2,
                  "-o", tmp_path / "expert").exit_code == 0
    assert invoke("sample", *env, "--policy", tmp_path / "expert/policy_best.joblib", "--n",
                  800, "-o", tmp_path / "expert.parquet").exit_code == 0
    result = invoke("irl", "--expert", tmp_path / "expert.parquet", "--random",
                    tmp_path / "random.parquet", "--algorithm", "t-csirl", "--max-depth", 8,
                    "-o", tmp_path / "reward.joblib")
    assert result.exit_code == 0, result.output
    assert "score held-out log-likelihood" in result.output and "reward tree" in result.output
    meta = load_artifact(tmp_path / "reward.joblib", kind="reward").params
    assert meta["algorithm"] == "t-csirl" and meta["report"]["expert_transitions"] == 800
    learned = invoke("learn", *env, "--reward", tmp_path / "reward.joblib", "--learners", 2,
                     "--cycles", 2, "--eval-episodes", 1, "-o", tmp_path / "learners")
    assert learned.exit_code == 0, learned.output


def test_irl_refuses_mismatched_files(tmp_path):
    invoke("sample", "--env", "arm", "--n", 50, "-o", tmp_path / "arm.parquet")
    invoke("sample", "--env", "cartpole", "--n", 50, "-o", tmp_path / "cp.parquet")
    result = invoke("irl", "--expert", tmp_path / "arm.parquet", "--random",
                    tmp_path / "cp.parquet", "-o", tmp_path / "r.joblib")
    assert result.exit_code == 2 and "domain 'arm' differs" in result.stderr
    assert not (tmp_path / "r.joblib").exists()
    result = invoke("learn", "--env", "arm", "--reward", tmp_path / "arm.parquet", "-o",
                    tmp_path / "l")
    assert result.exit_code == 2 and "sidecar" in result.stderr


def test_irl_screen_is_one_option_away_and_checked(tmp_path):
    """``--screen 0`` is the thesis's search over every candidate (recorded only when set);
    a negative screen is one line, nothing written."""
    assert invoke("sample", "--env", "arm", "--n", 400, "-o", tmp_path / "r.parquet").exit_code == 0
    assert invoke("sample", "--env", "arm", "--n", 400, "--seed", 3,
                  "-o", tmp_path / "e.parquet").exit_code == 0
    files = ["--expert", tmp_path / "e.parquet", "--random", tmp_path / "r.parquet",
             "--max-depth", 4]
    for screen, out in ((None, "default.joblib"), (0, "every.joblib")):
        extra = [] if screen is None else ["--screen", screen]
        result = invoke("irl", *files, *extra, "-o", tmp_path / out)
        assert result.exit_code == 0, result.output
        params = load_artifact(tmp_path / out, kind="reward").params
        assert params.get("screen") == screen and ("screen" in params) == (screen is not None)
    result = invoke("irl", *files, "--screen", -1, "-o", tmp_path / "bad.joblib")
    assert result.exit_code == 2 and "--screen" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "bad.joblib").exists()


def _arm_files(tmp_path) -> list:
    """Two sets of 300 random arm transitions as ``irl``'s expert and random files."""
    for seed, name in ((0, "r"), (3, "e")):
        assert invoke("sample", "--env", "arm", "--n", 300, "--seed", seed,
                      "-o", tmp_path / f"{name}.parquet").exit_code == 0
    return ["--expert", tmp_path / "e.parquet", "--random", tmp_path / "r.parquet",
            "--max-depth", 3]


def test_irl_score_q_option(tmp_path):
    files = _arm_files(tmp_path)
    result = invoke("irl", *files, "--score-q", "density", "-o", tmp_path / "density.joblib")
    assert result.exit_code == 0, result.output
    assert load_artifact(tmp_path / "density.joblib", kind="reward").params["score_q"] == "density"
    bad = invoke("irl", *files, "--score-q", "logit", "-o", tmp_path / "bad.joblib")
    assert bad.exit_code == 2 and "--score-q" in bad.stderr
    assert not (tmp_path / "bad.joblib").exists()
    other = invoke("irl", *files, "--algorithm", "t-csirl", "--score-q", "density",
                   "-o", tmp_path / "t.joblib")
    assert other.exit_code == 2 and "only CT-CSIRL" in other.stderr


def test_irl_absorbing_option_is_recorded_printed_and_learned_on(tmp_path):
    """``--absorbing worst``: the reward artifact maps the fitted one onto [0, 1], says so
    in one line and in its params, and learners run on it; ``zero``: the fitted reward,
    no line; a word outside the choices: exit 2, nothing written."""
    from armrl.rl.reward import AbsorbingReward, load_reward

    files = _arm_files(tmp_path)
    worst = invoke("irl", *files, "--absorbing", "worst", "-o", tmp_path / "w.joblib")
    assert worst.exit_code == 0, worst.output
    assert "mapped onto [0, 1] (an episode's end the worst step)" in worst.output
    meta = load_artifact(tmp_path / "w.joblib", kind="reward").params
    assert meta["absorbing"] == "worst" and meta["report"]["absorbing"] == "worst"
    assert isinstance(load_reward(tmp_path / "w.joblib"), AbsorbingReward)
    zero = invoke("irl", *files, "--absorbing", "zero", "-o", tmp_path / "z.joblib")
    assert zero.exit_code == 0 and "mapped onto" not in zero.output
    assert not isinstance(load_reward(tmp_path / "z.joblib"), AbsorbingReward)
    learned = invoke("learn", "--env", "arm", "--reward", tmp_path / "w.joblib", "--learners",
                     2, "--cycles", 2, "--eval-episodes", 1, "-o", tmp_path / "learners")
    assert learned.exit_code == 0, learned.output
    bad = invoke("irl", *files, "--absorbing", "never", "-o", tmp_path / "bad.joblib")
    assert bad.exit_code == 2 and "--absorbing" in bad.stderr
    assert not (tmp_path / "bad.joblib").exists()
