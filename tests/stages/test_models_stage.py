import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from armrl.cli import cli
from armrl.pipeline import run


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def test_models_commands_add_show_and_match(tmp_path):
    for k in ("0.0", "3.0"):
        for part, seed in (("train", 1), ("test", 2)):
            invoke("sample", "--env", "arm", "--param", f"resistance={k}", "--n", 600,
                   "--seed", seed, "-o", tmp_path / f"{part}_k{k}.parquet")
        added = invoke("models", "add", tmp_path / "lib", "--samples",
                       tmp_path / f"train_k{k}.parquet", "--reward", "true", "--name", f"k{k}")
        assert added.exit_code == 0, added.output
        assert f"transition list: added k{k}" in added.output
    shown = invoke("models", "show", tmp_path / "lib")
    assert "k0.0: lg-tree" in shown.output and "transition list: 2/10" in shown.output
    matched = invoke("models", "match", tmp_path / "lib", "--samples",
                     tmp_path / "test_k0.0.parquet", "--samples", tmp_path / "test_k3.0.parquet",
                     "--json")
    doc = json.loads(matched.output)
    assert doc["models"] == ["k0.0", "k3.0"] and doc["best"] == ["k0.0", "k3.0"]
    assert set(doc) >= {"models", "batches", "scores", "best", "rejected"}
    table = invoke("models", "match", tmp_path / "lib", "--samples",
                   tmp_path / "test_k0.0.parquet")
    assert "baseline-adjusted log-likelihood per sample" in table.output
    assert "margins (below 0: rejected)" in table.output
    bad = invoke("models", "match", tmp_path / "nolib", "--samples",
                 tmp_path / "test_k0.0.parquet")
    assert bad.exit_code == 2 and "not a model library" in bad.stderr


def test_models_match_all_shows_every_list_and_the_decision(tmp_path):
    """Two sources of the same resistance whose demonstrations end at 0.02 and 0.10 m:
    for a new task whose demonstrations end at 0.10, the demonstration list admits only
    the second, so the decision is that one whatever the transition list prefers."""
    from armrl.io.transitions import write_transitions
    from tests.straight_demos import episodes

    for name, end in (("a", 0.02), ("b", 0.10)):
        invoke("sample", "--env", "arm", "--param", "resistance=3.0", "--n", 400,
               "--seed", 1 if name == "a" else 2, "-o", tmp_path / f"{name}.parquet")
        write_transitions(tmp_path / f"{name}_demos.parquet",
                          episodes([end - 0.001, end + 0.001], steps=20))
        added = invoke("models", "add", tmp_path / "lib", "--samples",
                       tmp_path / f"{name}.parquet", "--reward", "true", "--name", name,
                       "--expert", tmp_path / f"{name}_demos.parquet", "--max-depth", 1)
        assert added.exit_code == 0, added.output
        assert f"demonstration list: added {name}" in added.output
    write_transitions(tmp_path / "new_demos.parquet", episodes([0.099, 0.1], steps=20))
    args = ["models", "match", tmp_path / "lib", "--samples", tmp_path / "a.parquet",
            "--expert", tmp_path / "new_demos.parquet", "--kind", "all"]
    doc = json.loads(invoke(*args, "--json").output)
    assert set(doc) == {"transition", "reward", "demonstration", "decisions"}
    assert doc["demonstration"]["best"] == ["b"]
    assert doc["demonstration"]["margins"][0][0] < 0 < doc["demonstration"]["margins"][0][1]
    assert doc["decisions"] == [{"batch": "a", "admissible": ["b"], "transition": "b",
                                 "reward": doc["decisions"][0]["reward"],
                                 "biases": doc["decisions"][0]["biases"]}]
    text = invoke(*args).output
    assert "demonstration models: minus the median end-state distance" in text
    assert "decision for a: admitted by the demonstrations: b;" in text
    shown = invoke("models", "show", tmp_path / "lib").output
    assert "demonstration list: 2/10" in shown and "b: ends at s_x 0.1 +-" in shown
    missing = invoke("models", "match", tmp_path / "lib", "--samples", tmp_path / "a.parquet",
                     "--kind", "demonstration")
    assert missing.exit_code == 2 and "--expert" in missing.stderr


@pytest.mark.slow
def test_a_library_grows_along_a_task_sequence_and_the_next_task_uses_it(tmp_path):
    doc = {"run": "seq", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "a", "params": {"resistance": 3.0, "goal": 0.0792}},
                     {"name": "b", "params": {"resistance": 3.0, "goal": 0.0726}}],
           "stages": [
               {"name": "random", "uses": "sample", "params": {"n": 600}},
               {"name": "learn", "params": {"learners": 2, "cycles": 2, "eval_episodes": 1,
                                            "final_episodes": 2, "fqi_n_init": 2,
                                            "fqi_n_fqi": 1},
                "inputs": {"library": "prev/models.library"}},
               {"name": "models", "params": {"max_depth": 2},
                "inputs": {"library": "prev/models.library", "samples": "random.transitions",
                           "policy": "learn.policy_best"}},
               {"name": "match", "inputs": {"library": "b/models.library",
                                            "samples": "random.transitions"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.exit_code == 0, report.failed
    base = tmp_path / "artifacts/seq"
    index = json.loads((base / "b/models/library/index.json").read_text())
    assert [e["name"] for e in index["lists"]["transition"]] == ["a", "b"]
    matching = json.loads((base / "b/models/matching.json").read_text())
    assert matching["transition"]["models"] == ["a"]
    from armrl.io.tables import read_table

    bias, _ = read_table(base / "b/learn/bias.parquet")
    assert len(bias["step"]) > 0 and set(bias["transition_model"]) <= {"a", ""}
    # the logged rejection margins agree with the decisions (§7.2: below 0 rejects)
    tested = np.isfinite(bias["reward_margin"])
    assert (bias["biasing"] == (tested & (bias["reward_margin"] >= -1e-9))).all()
    assert (bias["transition_margin"][~bias["biasing"] & ~tested] < 0).all()
    first, _ = read_table(base / "a/learn/bias.parquet")
    assert len(first["step"]) == 0  # the first task has no library
    row = json.loads((base / "a/match/matching.json").read_text())
    assert row["models"] == ["a", "b"] and row["batches"] == ["a"]
