"""Demonstrations in the plane and in space (issue 25, item 2): synth-logs to goal points,
the index's goal columns, preprocess on the reach task's axes, and the manifest stages."""

import json

import numpy as np
import pytest
import yaml

from armrl.envs import make_env
from armrl.errors import ArmrlWarning, InputDataError, ParameterError
from armrl.haptics.demonstrations import PreprocessParams, preprocess
from armrl.io.rawlogs import INDEX_NAME, TrialData, TrialEntry, read_index, write_index, write_trial
from armrl.io.transitions import read_transitions
from armrl.pipeline import run
from armrl.stages.synth_logs import (
    LABEL_NAME,
    SynthLogsParams,
    read_truth,
    synth_logs,
    truth_path,
)
from tests.io.helpers import invoke, one_line_error, shrunk_manifest

L1, M = 0.215, 0.0843
SMALL = {"trials": 2, "cycles": 2, "learners": 2, "eval_episodes": 1, "n": 300}
POINTS = dict(goals=(0.06, 0.1), goal_y=(0.03, -0.05), goal_z=(-0.02, 0.04))


@pytest.fixture(scope="module")
def raw3d(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reach") / "RAW3D"
    synth_logs(folder, SynthLogsParams(**POINTS, resistances=(0.0, 3.0), trials=2), seed=2)
    return folder


@pytest.fixture(scope="module")
def demos3d(raw3d):
    return preprocess(raw3d)


def test_the_index_holds_each_goal_point_and_the_files_are_named_by_it(raw3d):
    entries, skipped = read_index(raw3d)
    assert not skipped and len(entries) == 8
    assert {e.goal_point for e in entries} == {(0.06, 0.03, -0.02), (0.1, -0.05, 0.04)}
    assert entries[0].file == "s01_k0_g0.06_0.03_-0.02_t01.csv"
    header = (raw3d / INDEX_NAME).read_text().splitlines()[0]
    assert header == '"file","subject","resistance","goal","trial","goal_y","goal_z"'
    label = json.loads((raw3d / LABEL_NAME).read_text())
    assert label["params"]["goal_z"] == [-0.02, 0.04]


def test_a_1d_collection_writes_no_goal_point_columns(tmp_path):
    synth_logs(tmp_path / "raw", SynthLogsParams(goals=(0.0528,), resistances=(0.0,), trials=1))
    assert (tmp_path / "raw" / INDEX_NAME).read_text().splitlines()[0] == \
        '"file","subject","resistance","goal","trial"'
    assert "goal_y" not in json.loads((tmp_path / "raw" / LABEL_NAME).read_text())["params"]


def test_a_trial_to_a_point_does_not_change_when_another_point_is_added(raw3d, tmp_path):
    more = dict(goals=(0.06, 0.1, 0.08), goal_y=(0.03, -0.05, 0.0), goal_z=(-0.02, 0.04, 0.0))
    synth_logs(tmp_path / "more", SynthLogsParams(**more, resistances=(0.0, 3.0), trials=2),
               seed=2)
    name = "s01_k3_g0.1_-0.05_0.04_t02.csv"
    assert (tmp_path / "more" / name).read_bytes() == (raw3d / name).read_bytes()


def test_preprocess_keeps_the_goals_axes_as_reach_transitions(demos3d):
    tr, report = demos3d
    assert tr.domain == "reach" and tr.n_episodes == 8
    assert tr.state_names == ("x", "y", "z", "xdot", "ydot", "zdot")
    assert tr.action_names == ("fx", "fy", "fz")
    assert {(t["resistance"], tuple(t["goal"])) for t in tr.params["tasks"]} == {
        (k, g) for k in (0.0, 3.0) for g in ((0.06, 0.03, -0.02), (0.1, -0.05, 0.04))}
    assert sorted(tr.extra) == ["goal", "goal_y", "goal_z", "resistance", "subject", "t",
                                "trial"]
    assert all(np.isfinite(s.time_to_goal) for s in report.trials)  # each one stops there
    assert "0.1,-0.05,0.04" in report.render()


def test_the_recovered_path_matches_the_simulated_one_on_every_axis(demos3d, raw3d):
    tr, report = demos3d
    errors = {name: [] for name in ("x", "y", "z", "xdot", "ydot", "zdot", "f", "fy", "fz")}
    for ep in range(tr.n_episodes):
        m = tr.episode == ep
        truth = read_truth(truth_path(raw3d / report.trials[ep].file))
        rows = np.rint(tr.extra["t"][m] * 1000).astype(int)
        for j, name in enumerate(("x", "y", "z", "xdot", "ydot", "zdot")):
            errors[name].append(tr.s[m, j] - truth[name][rows])
        for j, name in enumerate(("f", "fy", "fz")):
            errors[name].append(tr.a[m, j] - truth[name][rows])
    rms = {k: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for k, v in errors.items()}
    assert max(rms[a] for a in "xyz") < 0.001, rms  # bench/preprocess.py prints the figure
    assert max(rms[a + "dot"] for a in "xyz") < 0.005, rms
    assert max(rms[f] for f in ("f", "fy", "fz")) < 0.05, rms  # N


def test_replaying_the_actions_in_the_reach_simulator_tracks_the_states(demos3d):
    tr, report = demos3d
    assert np.abs(tr.a).max() < 1.0 and np.abs(tr.s[:, 3:]).max() < 0.5  # nothing clipped
    for ep in range(tr.n_episodes):
        m = tr.episode == ep
        s = report.trials[ep]
        env = make_env("reach", resistance=s.resistance, goal=s.goal, start="zero")
        obs, _ = env.reset(options={"state": tr.s[m][0]})
        for a in tr.a[m][:50]:
            obs, *_ = env.step(a)
        assert np.abs(obs[:3] - tr.s2[m][49, :3]).max() < 0.002
        np.testing.assert_allclose(obs[3:], tr.s2[m][49, 3:], atol=1e-9)


def test_a_base_rotation_read_in_space_gives_the_hand_computed_states(tmp_path):
    """Only the base turns: x = l1 sin(wt), z = l1 (cos(wt) - 1), y = 0."""
    omega, k, n = 0.5, 2.0, 1000
    t = np.arange(n) / 1000.0
    dq = np.column_stack([np.full(n, omega), np.zeros(n), np.zeros(n)])
    write_trial(tmp_path / "rot.csv", TrialData(t, dq, (np.arange(n) >= 800).astype(np.int8)))
    write_index(tmp_path, [TrialEntry("rot.csv", "s07", k, 0.1, 3, goal_yz=(0.0, -0.02))])
    tr, _ = preprocess(tmp_path, PreprocessParams(window=1, drop=30))
    tt = tr.extra["t"]
    np.testing.assert_allclose(tr.s[:, 0], L1 * np.sin(omega * tt), atol=1e-9)
    np.testing.assert_allclose(tr.s[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(tr.s[:, 2], L1 * (np.cos(omega * tt) - 1), atol=1e-9)
    np.testing.assert_allclose(tr.s[:, 5], -L1 * omega * np.sin(omega * tt), rtol=1e-12)
    v, v2 = tr.s[:, 3:], tr.s2[:, 3:]
    np.testing.assert_allclose(tr.a, M * (v2 - v) / 0.005 + k * v, rtol=1e-9, atol=1e-15)
    assert tr.params == {"resistance": k, "goal": [0.1, 0.0, -0.02]}


def test_axes_choose_the_projection_or_the_plane_of_a_1d_log(raw3d, tmp_path):
    with pytest.warns(ArmrlWarning, match="projection on x, y"):
        tr, _ = preprocess(raw3d, PreprocessParams(axes="xy"))
    assert tr.state_names == ("x", "y", "xdot", "ydot") and "goal_z" not in tr.extra
    with pytest.warns(ArmrlWarning, match="projection on x"):
        tr, _ = preprocess(raw3d, PreprocessParams(axes="x"))
    assert tr.domain == "arm" and tr.state_names == ("x", "xdot")
    synth_logs(tmp_path / "raw1", SynthLogsParams(goals=(0.0792,), resistances=(1.5,),
                                                  trials=1))
    flat, _ = preprocess(tmp_path / "raw1")
    plane, _ = preprocess(tmp_path / "raw1", PreprocessParams(axes="xy"))
    assert plane.params == {"resistance": 1.5, "goal": [0.0792, 0.0]}
    np.testing.assert_array_equal(plane.s[:, [0, 2]], flat.s)  # x is x on any axes
    assert np.abs(plane.s[:, 1]).max() < 0.003  # y: the wall wobble of the 1-D trial


def drop_goal_y(header, rows):
    """goal_z without goal_y: the y column removed from the header and every row."""
    cut = [",".join(r.split(",")[:5] + r.split(",")[6:]) for r in rows]
    return header.replace(',"goal_y"', ""), cut


@pytest.mark.parametrize(("edit", "where"), [
    (drop_goal_y, "header (line 1), column 'goal_y'"),
    (lambda h, r: (h, [r[0].replace(",0.03,", ",0.5,"), *r[1:]]),
     "row 0 (line 2), column 'goal_y'"),
    (lambda h, r: (h, [r[0].replace(",-0.02", ",x"), *r[1:]]), "row 0 (line 2), column 'goal_z'"),
])
def test_a_bad_goal_point_in_the_index_names_row_and_column(raw3d, tmp_path, edit, where):
    import shutil

    folder = tmp_path / "raw"
    shutil.copytree(raw3d, folder)
    header, *rows = (folder / INDEX_NAME).read_text().splitlines()
    header, rows = edit(header, rows)
    (folder / INDEX_NAME).write_text("\n".join([header, *rows]) + "\n")
    with pytest.raises(InputDataError, match="goal") as info:
        preprocess(folder)
    assert where in str(info.value) and INDEX_NAME in str(info.value)


def test_goals_of_different_dimensions_cannot_share_an_index(tmp_path):
    entries = [TrialEntry("a.csv", "s", 0.0, 0.05, 1), TrialEntry("b.csv", "s", 0.0, 0.05, 2,
                                                                   goal_yz=(0.01,))]
    with pytest.raises(InputDataError, match="one folder per dimension"):
        write_index(tmp_path, entries)


@pytest.mark.parametrize(("values", "message"), [
    (dict(goals=(0.06, 0.08), goal_y=(0.03,)), "goal_y': one per goal"),
    (dict(goals=(0.06,), goal_z=(0.03,)), "needs its goal_y"),
    (dict(goals=(0.06,), goal_y=(0.09,)), "goal_y"),
])
def test_bad_goal_points_name_the_parameter(values, message):
    with pytest.raises(ParameterError, match=message):
        SynthLogsParams(**values)


def test_the_commands_write_and_read_goal_points(tmp_path):
    result = invoke("synth-logs", "-o", tmp_path / "raw", "--goals", "0.06,0.1", "--goal-y",
                    "0.03,-0.05", "--resistances", "1.5", "--trials", 1)
    assert result.exit_code == 0, result.output
    result = invoke("preprocess", tmp_path / "raw", "-o", tmp_path / "d.parquet")
    assert result.exit_code == 0, result.output
    assert "0.1,-0.05" in result.stdout
    assert read_transitions(tmp_path / "d.parquet").state_names == ("x", "y", "xdot", "ydot")
    result = invoke("preprocess", tmp_path / "raw", "-o", tmp_path / "e.parquet", "--axes", "xz")
    one_line_error(result, "axes")
    assert not (tmp_path / "e.parquet").exists()


def test_a_reach_manifest_synthesises_and_preprocesses_each_tasks_point(tmp_path):
    doc = {"run": "r", "seed": 3, "domain": "reach", "artifacts": "artifacts",
           "tasks": [{"name": "near", "params": {"resistance": 0.0, "goal": [0.06, 0.03]}},
                     {"name": "space", "params": {"resistance": 3.0,
                                                  "goal": [0.08, -0.02, 0.03]}}],
           "stages": [{"name": "raw", "uses": "synth_logs", "params": {"trials": 2}},
                      {"name": "demos", "uses": "preprocess", "inputs": {"raw": "raw.raw"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert report.exit_code == 0, report.failed
    for task, k, goal in (("near", 0.0, [0.06, 0.03]), ("space", 3.0, [0.08, -0.02, 0.03])):
        tr = read_transitions(tmp_path / f"artifacts/r/{task}/demos/transitions.parquet")
        assert tr.domain == "reach" and tr.n_episodes == 2
        assert tr.params == {"resistance": k, "goal": goal}
        assert len(tr.state_names) == 2 * len(goal)


def test_split_by_goal_splits_by_the_whole_point(tmp_path):
    """Two points that share their x are two tasks."""
    synth_logs(tmp_path / "raw", SynthLogsParams(goals=(0.06, 0.06), goal_y=(0.03, -0.03),
                                                 resistances=(1.5,), trials=1))
    tr, _ = preprocess(tmp_path / "raw")
    from armrl.stages.preprocess import split_transitions

    groups = split_transitions(tr, ("resistance", "goal"))
    assert list(groups) == ["resistance=1.5_goal=0.06,0.03", "resistance=1.5_goal=0.06,-0.03"]
    assert groups["resistance=1.5_goal=0.06,0.03"].params == {"resistance": 1.5,
                                                              "goal": [0.06, 0.03]}
    assert list(split_transitions(tr, ("subject",))) == ["subject=s01"]


@pytest.mark.slow
def test_the_reach_manifest_runs_its_task_sequence(tmp_path):
    """configs/reach.yaml, shrunk (2 trials, 2 cycles, few transitions): four reaches in
    space, each learner biased by the library of the tasks before."""
    from armrl.models import open_library

    tasks = [{"name": "near_a", "params": {"resistance": 3.0, "goal": [0.06, 0.03, -0.02]}},
             {"name": "near_b", "params": {"resistance": 3.0, "goal": [0.065, 0.033, -0.017]}}]
    path = shrunk_manifest("reach.yaml", tmp_path, SMALL, tasks=tasks)
    report = run(path)
    assert report.exit_code == 0, report.failed
    runs = tmp_path / "artifacts" / "reach"
    library = open_library(runs / "near_b" / "models" / "library")
    assert len(library.entries["transition"]) == 2  # near_a's and near_b's
    assert (runs / "near_b" / "learn" / "bias.parquet").exists()


@pytest.mark.parametrize(("goal", "params", "message"), [
    ([0.06, 0.03, -0.02], {"axes": "xy"}, "task t moves on xyz, not xy"),
    ([0.06, 0.03], {}, "its goals have 3 coordinates, task t moves on xy"),
])
def test_a_manifest_task_and_its_demonstrations_move_on_the_same_axes(raw3d, tmp_path, goal,
                                                                       params, message):
    doc = {"run": "r", "seed": 0, "domain": "reach", "artifacts": "artifacts",
           "tasks": [{"name": "t", "params": {"resistance": 0.0, "goal": goal},
                      "inputs": {"raw": str(raw3d)}}],
           "stages": [{"name": "demos", "uses": "preprocess", "params": params,
                       "inputs": {"raw": "input:raw"}}]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    report = run(tmp_path / "m.yaml")
    assert message in report.failed["t/demos"] and "\n" not in report.failed["t/demos"]
    assert not (tmp_path / "artifacts/r/t/demos/transitions.parquet").exists()


@pytest.mark.slow
def test_the_quickstart_stage_list_runs_unchanged_on_reach_tasks(tmp_path):
    """configs/quickstart.yaml with domain reach and goals in space (shrunk): the IRL
    reward's learners, the library and its models, as on the arm."""
    tasks = [{"name": "a", "params": {"resistance": 3.0, "goal": [0.06, 0.03, -0.02]}},
             {"name": "b", "params": {"resistance": 3.0, "goal": [0.065, 0.03, -0.02]}}]
    path = shrunk_manifest("quickstart.yaml", tmp_path, SMALL, domain="reach", tasks=tasks)
    report = run(path)
    assert report.exit_code == 0, report.failed
    assert (tmp_path / "artifacts/quickstart/b/learn/bias.parquet").exists()


def test_a_1d_library_is_refused_by_a_task_in_space(tmp_path):
    arm = ["--env", "arm", "--param", "goal=0.06"]
    assert invoke("sample", *arm, "--n", 300, "-o", tmp_path / "s1.parquet").exit_code == 0
    assert invoke("models", "add", tmp_path / "lib", "--samples", tmp_path / "s1.parquet",
                  "--name", "a1").exit_code == 0
    reach = ["--env", "reach", "--param", "goal=0.06,0.03,-0.02"]
    result = invoke("learn", *reach, "--models", tmp_path / "lib", "--learners", 2,
                    "--cycles", 2, "-o", tmp_path / "out")
    one_line_error(result, "made on domain 'arm'; this command's domain is 'reach'")
    assert not (tmp_path / "out").exists()
