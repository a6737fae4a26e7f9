import copy

import pytest
from click.testing import CliRunner

from armrl.cli import cli
from tests.pipeline.helpers import QUICK, write_manifest
from tests.reliability.helpers import assert_refused, invoke


def broken(mutate):
    doc = copy.deepcopy(QUICK)
    mutate(doc)
    return doc


def _set(path, value):
    def mutate(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return mutate


CASES = [
    ("unknown top key", _set(["sede"], 1), "sede: unknown key"),
    ("unknown stage key", _set(["stages", 0, "parms"], {}), "stages[0].parms: unknown key"),
    ("unknown task key", _set(["tasks", 1, "goal"], 0.1), "tasks[1].goal: unknown key"),
    ("wrong type", _set(["seed"], "zero"), "seed: expected int, got str"),
    ("wrong type bool for int", _set(["seed"], True), "seed: expected int, got bool"),
    ("missing key", lambda d: d.pop("domain"), "domain: missing required key"),
    ("unknown domain", _set(["domain"], "acrobot"), "domain: unknown environment"),
    ("bad task param", _set(["tasks", 0, "params", "goal"], "far"),
     "tasks[0].params: arm: parameter 'goal': expected a number"),
    ("unknown stage kind", _set(["stages", 0, "uses"], "smaple"),
     "stages[0].uses: unknown stage kind 'smaple'"),
    ("unknown stage param", _set(["stages", 0, "params", "m"], 3),
     "stages[0].params: unknown parameter 'm'"),
    ("bad stage param value", _set(["stages", 0, "params", "n"], -5),
     "stages[0].params: parameter 'n': must be >= 1"),
    ("bad per-task override", _set(["tasks", 0, "stages"], {"random": {"n": "many"}}),
     "tasks[0].stages.random: parameter 'n': expected an integer"),
    ("override of no stage", _set(["tasks", 0, "stages"], {"expert": {"n": 3}}),
     "tasks[0].stages.expert: no stage named 'expert'"),
    ("unknown input", _set(["stages", 0, "inputs"], {"polcy": "x.y"}),
     "stages[0].inputs.polcy: stage kind 'sample' has no such input"),
    ("input from no stage", _set(["stages", 0, "inputs"], {"policy": "expert.policy"}),
     "stages[0].inputs.policy: no stage named 'expert'"),
    ("input from no output", _set(["stages", 0, "inputs"], {"policy": "random.policy"}),
     "stage 'random' has no output 'policy'"),
    ("bad binding", _set(["stages", 0, "inputs"], {"policy": "random"}),
     "is not STAGE.OUTPUT"),
    ("missing file", _set(["stages", 0, "inputs"], {"policy": "file:nope.joblib"}),
     "file 'nope.joblib' does not exist"),
    ("missing task input", _set(["stages", 0, "inputs"], {"policy": "input:expert"}),
     "tasks[0].inputs has no 'expert'"),
    ("escaping run name", _set(["run"], "../../etc"), "run: '../../etc' is not a safe name"),
    ("escaping task name", _set(["tasks", 0, "name"], "../x"), "tasks[0].name: '../x'"),
    ("escaping stage name", _set(["stages", 0, "name"], "a/b"), "stages[0].name: 'a/b'"),
    ("duplicate task", _set(["tasks", 1, "name"], "near"), "tasks: duplicate name 'near'"),
    ("no tasks", _set(["tasks"], []), "tasks: needs at least one entry"),
    ("not a mapping", _set(["tasks", 0], "near"), "tasks[0]: expected a mapping"),
    ("seed of no stage", _set(["stages", 0, "seed_from"], "plain"),
     "stages[0].seed_from: no stage named 'plain'"),
    ("negative seed", _set(["seed"], -1), "seed: must be >= 0, got -1"),
]


@pytest.mark.parametrize(("label", "mutate", "message"), CASES, ids=[c[0] for c in CASES])
def test_bad_manifest_is_a_one_line_error_naming_the_key(tmp_path, label, mutate, message):
    m = write_manifest(tmp_path, broken(mutate))
    for command in ("run", "status"):
        result = CliRunner().invoke(cli, [command, str(m)])
        assert result.exit_code == 2, result.output
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("armrl: error: ")
        assert message in lines[0] and str(m) in lines[0]
    assert not (tmp_path / "artifacts").exists()


def test_a_cycle_is_refused(tmp_path, count_stage):
    doc = copy.deepcopy(QUICK)
    doc["stages"][0]["inputs"] = {"policy": "count.count"}
    doc["stages"].append({"name": "count", "inputs": {"transitions": "random.transitions"}})
    m = write_manifest(tmp_path, doc)
    result = CliRunner().invoke(cli, ["run", str(m)])
    assert result.exit_code == 2
    assert "stages form a cycle: near/random -> near/count -> near/random" in result.stderr


def test_prev_is_only_for_optional_inputs(tmp_path, count_stage):
    doc = copy.deepcopy(QUICK)
    doc["stages"].append({"name": "count", "inputs": {"transitions": "prev/random.transitions"}})
    result = CliRunner().invoke(cli, ["run", str(write_manifest(tmp_path, doc))])
    assert result.exit_code == 2 and "only optional inputs may use it" in result.stderr


def test_required_input_missing(tmp_path, count_stage):
    doc = copy.deepcopy(QUICK)
    doc["stages"].append({"name": "count"})
    result = CliRunner().invoke(cli, ["run", str(write_manifest(tmp_path, doc))])
    assert result.exit_code == 2
    assert "stages[1].inputs.transitions: missing required input" in result.stderr


def test_yaml_syntax_error_names_the_line(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("run: demo\nseed: [0\n")
    result = CliRunner().invoke(cli, ["run", str(m)])
    assert result.exit_code == 2 and "invalid YAML" in result.stderr and "line" in result.stderr


def test_yaml_is_read_safely(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("run: !!python/object/apply:os.system ['echo pwned']\n")
    result = CliRunner().invoke(cli, ["run", str(m)])
    assert result.exit_code == 2 and "invalid YAML" in result.stderr


def test_missing_manifest(tmp_path):
    result = CliRunner().invoke(cli, ["status", str(tmp_path / "none.yaml")])
    assert result.exit_code == 2 and "manifest not found" in result.stderr


def test_seed_from_gives_a_stage_the_seed_of_another_stage_of_the_same_task(tmp_path):
    """A paired comparison: two sample stages, the second drawing the first's seed,
    write the same transitions; without seed_from they differ."""
    from armrl.pipeline import run

    doc = copy.deepcopy(QUICK)
    doc["stages"] += [{"name": "twin", "uses": "sample", "seed_from": "random",
                       "params": {"n": 400, "episode_steps": 10}},
                      {"name": "other", "uses": "sample",
                       "params": {"n": 400, "episode_steps": 10}}]
    assert run(write_manifest(tmp_path, doc)).exit_code == 0
    folder = tmp_path / "artifacts" / "demo" / "near"

    def data(stage):
        return (folder / stage / "transitions.parquet").read_bytes()

    assert data("twin") == data("random") != data("other")


@pytest.mark.parametrize("kind", ["synth_logs", "preprocess"])
def test_a_raw_log_stage_in_a_manifest_of_another_domain_is_one_line_before_anything_runs(
        tmp_path, kind):
    doc = {"run": "r", "seed": 0, "domain": "cartpole",
           "tasks": [{"name": "t", "params": {"pole_mass": 1.0}}],
           "stages": [{"name": "random", "uses": "sample", "params": {"n": 50}},
                      {"name": "logs", "uses": kind}]}
    if kind == "preprocess":
        doc["stages"][1]["inputs"] = {"raw": "file:raw"}
        (tmp_path / "raw").mkdir()
    path = write_manifest(tmp_path, doc)
    for command in ("run", "status"):
        assert_refused(invoke(command, path), "stages[1] ('logs')", repr(kind), "'cartpole'")
    assert not (tmp_path / "artifacts").exists()


def test_status_with_no_task_selected_says_so_in_one_line(tmp_path):
    doc = copy.deepcopy(QUICK)
    doc["stages"][0]["tasks"] = []
    result = invoke("status", write_manifest(tmp_path, doc))
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines() == [
        "no stage runs on any task: every stage's 'tasks:' selects none"]
