"""synth_logs and preprocess as manifest stages and commands."""

import numpy as np
import yaml
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.transitions import read_transitions
from armrl.pipeline import run


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def test_each_task_synthesises_and_preprocesses_its_own_trials(tmp_path):
    doc = {"run": "raw", "seed": 3, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "a", "params": {"resistance": 0.0, "goal": 0.0528}},
                     {"name": "b", "params": {"resistance": 3.0, "goal": 0.1081}}],
           "stages": [{"name": "raw", "uses": "synth_logs", "params": {"trials": 2}},
                      {"name": "demos", "uses": "preprocess", "inputs": {"raw": "raw.raw"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.exit_code == 0, report.failed
    for task, k, g in (("a", 0.0, 0.0528), ("b", 3.0, 0.1081)):
        tr = read_transitions(tmp_path / f"artifacts/raw/{task}/demos/transitions.parquet")
        assert tr.n_episodes == 2 and tr.params == {"resistance": k, "goal": g}
        assert np.all(tr.extra["goal"] == g)


def test_preprocess_selects_the_tasks_trials_from_a_whole_collection(tmp_path):
    assert invoke("synth-logs", "-o", tmp_path / "raw", "--goals", "0.0528,0.1081",
                  "--resistances", "1.5", "--trials", 2).exit_code == 0
    doc = {"run": "sel", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "far", "params": {"resistance": 1.5, "goal": 0.1081},
                      "inputs": {"raw": "raw"}},
                     {"name": "none", "params": {"resistance": 0.5, "goal": 0.1081},
                      "inputs": {"raw": "raw"}}],
           "stages": [{"name": "demos", "uses": "preprocess", "inputs": {"raw": "input:raw"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.ran == ["far/demos"]
    assert "no trial with resistance 0.5 and goal 0.1081" in report.failed["none/demos"]
    tr = read_transitions(tmp_path / "artifacts/sel/far/demos/transitions.parquet")
    assert set(tr.extra["goal"]) == {0.1081}


def test_synth_logs_will_not_replace_a_folder_of_other_data(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "precious.csv").write_text("keep me")
    result = invoke("synth-logs", "-o", tmp_path / "data", "--trials", 1)
    assert result.exit_code == 2 and "not a synth-logs folder" in result.stderr
    assert (tmp_path / "data" / "precious.csv").read_text() == "keep me"


def test_preprocess_command_prints_the_summary_and_splits_by_task(tmp_path):
    invoke("synth-logs", "-o", tmp_path / "raw", "--goals", "0.0528", "--resistances",
           "0.0,3.0", "--trials", 2)
    result = invoke("preprocess", tmp_path / "raw", "-o", tmp_path / "demos", "--split-by",
                    "resistance,goal")
    assert result.exit_code == 0, result.output
    assert "wrote 2 files" in result.output
    assert sorted(p.name for p in (tmp_path / "demos").iterdir()) == [
        ".armrl-output.json",  # the marker: armrl wrote this folder and may replace it
        "resistance=0.0_goal=0.0528.parquet", "resistance=3.0_goal=0.0528.parquet"]
    bad = invoke("preprocess", tmp_path / "nowhere", "-o", tmp_path / "x.parquet")
    assert bad.exit_code == 2 and "nowhere" in bad.stderr
    assert not (tmp_path / "x.parquet").exists()
