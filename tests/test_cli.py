"""The command line: help, version, errors as one line with exit code 2, a real subprocess."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import click
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from armrl import __version__
from armrl.cli import cli
from armrl.envs import make_env
from armrl.io.transitions import read_transitions
from armrl.rl.basis import TabularBasis
from armrl.rl.policies import LinearPolicy, save_policy

REPO = Path(__file__).resolve().parents[1]
COMMANDS = ["sample", "run", "status", "show", "envs", "learn", "evaluate", "irl", "fqi",
            "report", "synth-logs", "preprocess", "import", "export"]


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def quickstart_copy(folder):
    """configs/quickstart.yaml with its artifacts folder moved inside ``folder`` and tiny
    budgets (the same stages and bindings, a few seconds instead of minutes)."""
    doc = yaml.safe_load((REPO / "configs" / "quickstart.yaml").read_text())
    doc["artifacts"] = "artifacts"
    tiny = {"raw": {"trials": 2}, "random": {"n": 400}, "irl": {"max_depth": 6},
            "learn": {"learners": 2, "cycles": 2, "eval_episodes": 1, "final_episodes": 2,
                      "fqi_n_init": 3, "fqi_n_fqi": 1},
            "learn_plain": {"learners": 2, "cycles": 2, "eval_episodes": 1,
                            "final_episodes": 2},
            "rollout": {"n": 200}}
    for stage in doc["stages"]:
        stage["params"] = {**(stage.get("params") or {}), **tiny.get(stage["name"], {})}
    path = folder / "quickstart.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_help_lists_every_command_and_each_has_help():
    result = invoke("--help")
    assert result.exit_code == 0
    for name in COMMANDS:
        assert name in result.output
        sub = invoke(name, "--help")
        assert sub.exit_code == 0 and "Usage: armrl" in sub.output


def test_version():
    assert invoke("--version").output.strip() == f"armrl, version {__version__}"


def test_sample_writes_random_transitions(tmp_path):
    out = tmp_path / "random.parquet"
    result = invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--param",
                    "goal=0.0792", "--n", 3000, "--episode-steps", 10, "--seed", 0, "-o", out)
    assert result.exit_code == 0, result.output
    assert "wrote 3000 transitions" in result.output
    tr = read_transitions(out)
    assert len(tr) == 3000 and tr.params["resistance"] == 3.0 and tr.step.max() == 9
    again = tmp_path / "again.parquet"
    invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792",
           "--n", 3000, "--episode-steps", 10, "--seed", 0, "-o", again)
    assert out.read_bytes() == again.read_bytes()  # same seed, same bytes


def test_sample_rolls_out_a_policy(tmp_path):
    env = make_env("cartpole", pole_mass=0.1, discrete=True)
    basis = TabularBasis((-0.21, -4.0), (0.21, 4.0), (4, 20))
    save_policy(tmp_path / "p.joblib", LinearPolicy(basis, np.full((80, 1), -0.3)))
    out = tmp_path / "expert.parquet"
    result = invoke("sample", "--env", "cartpole", "--param", "pole_mass=0.1", "--param",
                    "discrete=true", "--policy", tmp_path / "p.joblib", "--n", 500, "-o", out)
    assert result.exit_code == 0, result.output
    tr = read_transitions(out)
    assert set(np.unique(tr.a)) == {-1.0}
    assert env.start_space.contains(tr.s[tr.step == 0])


@pytest.mark.parametrize(("args", "message"), [
    (["sample", "--env", "arm", "--param", "resistance=heavy"], "expected a number"),
    (["sample", "--env", "arm", "--param", "goal"], "expected KEY=VALUE"),
    (["sample", "--env", "nope"], "unknown environment 'nope'"),
    (["sample", "--env", "arm", "--n", "-3"], "option --n: must be >= 1"),
    (["sample", "--env", "arm", "--n", "lots"], "'lots' is not a valid integer"),
    (["sample", "--env", "arm", "--policy", "missing.joblib"], "artifact not found"),
    (["sample", "--env", "arm"], "Missing option '-o'"),
    (["show", "missing.parquet"], "not found"),
    (["run", "missing.yaml"], "manifest not found"),
    (["frobnicate"], "No such command"),
])
def test_user_errors_are_one_line_with_exit_code_2(tmp_path, args, message):
    if args[0] == "sample" and "-o" not in args and "Missing" not in message:
        args = [*args, "-o", str(tmp_path / "out.parquet")]
    result = invoke(*args)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armrl: error: ") and message in lines[0]
    assert "Traceback" not in result.output
    assert not (tmp_path / "out.parquet").exists()


def test_debug_shows_the_traceback(tmp_path):
    result = invoke("--debug", "sample", "--env", "nope", "-o", tmp_path / "x.parquet")
    assert result.exit_code == 2 and "Traceback" in result.stderr


def test_show_describes_transitions_and_artifacts(tmp_path):
    invoke("sample", "--env", "mountaincar", "--n", 50, "-o", tmp_path / "t.parquet")
    save_policy(tmp_path / "p.joblib",
                LinearPolicy(TabularBasis((0.0,), (1.0,), (2,)), np.zeros((2, 1))))
    result = invoke("show", tmp_path / "t.parquet", tmp_path / "p.joblib")
    assert result.exit_code == 0
    assert "50 transitions" in result.output and "domain: mountaincar" in result.output
    assert "policy artifact" in result.output


@pytest.mark.slow
def test_dask_backend_without_scheduler_starts_a_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    doc = {"run": "d", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "a", "params": {"goal": 0.05}}, {"name": "b"}],
           "stages": [{"name": "random", "uses": "sample", "params": {"n": 100}}]}
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(doc))
    result = invoke("run", tmp_path / "d.yaml", "--backend", "dask", "--jobs", 2)
    assert result.exit_code == 0, result.output
    assert "2 run, 0 up to date, 0 failed" in result.output


@pytest.mark.slow
def test_quickstart_through_a_real_subprocess(tmp_path):
    """The README's quickstart command, run twice as a user would: the second run does nothing."""
    manifest = quickstart_copy(tmp_path)
    armrl = shutil.which("armrl") or None
    cmd = [armrl] if armrl else [sys.executable, "-m", "armrl"]
    first = subprocess.run([*cmd, "run", str(manifest)], capture_output=True, text=True,
                           cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "24 run, 0 up to date, 0 failed" in first.stdout
    second = subprocess.run([*cmd, "run", str(manifest)], capture_output=True, text=True)
    assert "0 run, 24 up to date, 0 failed" in second.stdout
    status = subprocess.run([*cmd, "status", str(manifest)], capture_output=True, text=True)
    assert status.returncode == 0 and "all 24 stages up to date" in status.stdout
    report = subprocess.run([*cmd, "report", str(tmp_path / "artifacts" / "quickstart")],
                            capture_output=True, text=True)
    assert report.returncode == 0 and "wrote 11 pictures" in report.stdout
    assert (tmp_path / "artifacts" / "quickstart").is_dir()
    assert (tmp_path / "quickstart.lock").is_file()


def test_a_bad_parquet_file_is_one_line_naming_file_and_column(tmp_path):
    import pyarrow.parquet as pq

    good = tmp_path / "t.parquet"
    invoke("sample", "--env", "arm", "--n", 20, "-o", good)
    table = pq.read_table(good)
    pq.write_table(table.drop_columns(["a_f"]), tmp_path / "nocol.parquet")
    (tmp_path / "cut.parquet").write_bytes(good.read_bytes()[:100])
    for name, message in (("nocol.parquet", "missing column 'a_f'"),
                          ("cut.parquet", "not a readable Parquet file")):
        result = invoke("show", tmp_path / name)
        assert result.exit_code == 2
        line = result.stderr.strip()
        assert "\n" not in line and message in line and name in line


def _stage_commands():
    from armrl.cli import models
    from armrl.stages import STAGES

    for spec in STAGES.values():
        if spec.command:
            group = models if spec.command.name.startswith("models ") else cli
            yield spec, group.get_command(None, spec.command.name.split()[-1])


@pytest.mark.parametrize(("spec", "command"), list(_stage_commands()),
                         ids=lambda x: getattr(x, "name", ""))
def test_each_stage_commands_options_are_its_params_fields_with_no_default_of_their_own(
        spec, command):
    import dataclasses
    import typing

    from armrl.params import field_docs

    hints = typing.get_type_hints(spec.params)
    offered = {f.name: f for f in dataclasses.fields(spec.params)
               if f.name not in spec.command.fixed and not dataclasses.is_dataclass(hints[f.name])}
    options = {p.name[2:]: p for p in command.params if p.name.startswith("p_")}
    assert set(options) == set(offered)
    docs = field_docs(spec.params)
    for name, option in options.items():
        assert option.default is None, name  # absent: the dataclass default, not the CLI's
        assert docs.get(name), f"{spec.params.__name__}.{name} has no docstring entry"
        default = offered[name].default
        if default not in (None, dataclasses.MISSING, ()):
            assert "[default: " in option.help, name
    inputs = {p.name[2:] for p in command.params if p.name.startswith("i_")}
    assert inputs == {k for k, v in spec.inputs.items() if not v.manifest_only}
    rest = {p.name for p in command.params if not p.name.startswith(("p_", "i_"))}
    assert rest <= {"output", "env", "param", "seed", "as_json", "verbose", "quiet"}


def test_quiet_and_verbose_work_before_the_command_too(tmp_path):
    loud = invoke("sample", "--env", "arm", "--n", 10, "-o", tmp_path / "a.parquet")
    quiet = invoke("-q", "sample", "--env", "arm", "--n", 10, "-o", tmp_path / "b.parquet")
    assert loud.exit_code == quiet.exit_code == 0
    assert "wrote 10 transitions" in loud.stdout and quiet.stdout == ""
    assert (tmp_path / "b.parquet").read_bytes() == (tmp_path / "a.parquet").read_bytes()


def test_a_given_option_overrides_the_dataclass_default_and_json_prints_the_summary(tmp_path):
    result = invoke("sample", "--env", "mountaincar", "--n", 25, "--episode-steps", 5,
                    "--json", "-o", tmp_path / "t.parquet")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["transitions"] == 25 and summary["episodes"] == 5


def test_the_env_option_lists_the_registry_s_environments(monkeypatch):
    """--env's help is generated from the registry: a new environment appears in it."""
    from armrl.envs.registry import ENVS, EnvEntry

    monkeypatch.setitem(ENVS, "newenv", EnvEntry("armrl.envs.arm:ArmEnv", (), "test"))
    from armrl.cli import stage_command
    from armrl.stages import STAGES

    text = " ".join(stage_command(STAGES["learn"]).get_help(
        click.Context(cli)).split())
    assert f"Environment: {', '.join(ENVS)} or gym:<id>." in text and "newenv" in text
