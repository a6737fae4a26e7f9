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
