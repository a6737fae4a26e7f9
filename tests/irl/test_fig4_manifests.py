"""The thesis's Ch. 4 manifests: they plan, and Fig. 4.2's runs end to end when shrunk."""

import json
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from armrl.cli import cli

REPO = Path(__file__).resolve().parents[2]
THESIS = REPO / "configs" / "thesis"


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def moved(doc: dict, folder: Path) -> Path:
    doc["artifacts"] = "artifacts"
    path = folder / "m.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.parametrize("name, nodes", [("fig4_1_cartpole", 3 * 9), ("fig4_2_arm", 27 * 6)])
def test_chapter_4_manifests_plan(tmp_path, name, nodes):
    doc = yaml.safe_load((THESIS / f"{name}.yaml").read_text())
    result = invoke("run", moved(doc, tmp_path), "--dry-run")
    assert result.exit_code == 0, result.output
    assert f"{nodes} would run, 0 up to date" in result.output


@pytest.mark.slow
def test_fig4_2_manifest_covers_every_task_and_runs_shrunk(tmp_path):
    doc = yaml.safe_load((THESIS / "fig4_2_arm.yaml").read_text())
    random_tasks = [t for t in doc["tasks"] if "start" not in t["params"]]
    assert len({(t["params"]["resistance"], t["params"]["goal"]) for t in random_tasks}) == 25
    zero = next(t for t in doc["tasks"] if t["name"] == "zero_k3.0_g0.1017")
    assert zero["stages"]["learn_ct"] == {"learners": 2, "cycles": 1000, "eval_episodes": 3,
                                          "start": "zero"}
    tiny = {"raw": {"trials": 2}, "random": {"n": 400}, "irl": {"max_depth": 4},
            "learn_ct": {"learners": 2, "cycles": 2, "eval_episodes": 1, "final_episodes": 2},
            "learn_true": {"learners": 2, "cycles": 2, "eval_episodes": 1, "final_episodes": 2}}
    for stage in doc["stages"]:
        stage["params"] = {**(stage.get("params") or {}), **tiny.get(stage["name"], {})}
    doc["tasks"] = [random_tasks[0], zero]
    for name, values in zero["stages"].items():
        zero["stages"][name] = {**values, **tiny[name]}
    result = invoke("run", moved(doc, tmp_path))
    assert result.exit_code == 0, result.output
    assert "12 run, 0 up to date, 0 failed" in result.output
    run = tmp_path / "artifacts" / "fig4_2_arm"
    for task in (random_tasks[0]["name"], zero["name"]):
        report = json.loads((run / task / "irl" / "report.json").read_text())
        assert report["algorithm"] == "ct-csirl" and report["preference"] is False
        stage = json.loads((run / task / "learn_ct" / "stage.json").read_text())
        reward = run / task / "learn_ct" / stage["inputs"]["reward"]["path"]  # relative
        assert reward.resolve() == (run / task / "irl" / "reward.joblib").resolve()
        truth = json.loads((run / task / "learn_true" / "stage.json").read_text())
        assert truth["inputs"]["reward"]["path"] is None
    stage = json.loads((run / zero["name"] / "learn_ct" / "stage.json").read_text())
    assert stage["params"]["start"] == "zero" and stage["env"]["params"]["start"] == "zero"
