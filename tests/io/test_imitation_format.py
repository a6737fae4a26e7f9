"""imitation's saved trajectory folders (a HuggingFace ``datasets`` folder of Arrow stream
files, one row per trajectory) as demonstrations (issue 14 item 1)."""

import json
import shutil

import numpy as np
import pyarrow as pa
import pytest
from click.testing import CliRunner

from armrl.cli import cli
from armrl.io.transitions import read_transitions
from tests.io.helpers import save_trajectories, trajectories


def invoke(*args):
    return CliRunner().invoke(cli, list(map(str, args)), prog_name="armrl")


def test_imitation_trajectories_import_to_the_exact_arrays(tmp_path):
    trajs = trajectories()
    save_trajectories(tmp_path / "rollouts", trajs, files=1)
    out = tmp_path / "demos.parquet"
    result = invoke("import", tmp_path / "rollouts", "--domain", "gym:Pendulum-v1", "-o", out)
    assert result.exit_code == 0, result.output
    tr = read_transitions(out)
    assert tr.domain == "gym:Pendulum-v1" and tr.state_names == ("o0", "o1", "o2")
    np.testing.assert_array_equal(tr.s, np.vstack([t["obs"][:-1] for t in trajs]))
    np.testing.assert_array_equal(tr.s2, np.vstack([t["obs"][1:] for t in trajs]))
    np.testing.assert_array_equal(tr.a, np.vstack([t["acts"] for t in trajs]))
    np.testing.assert_array_equal(tr.r, np.concatenate([t["rews"] for t in trajs]))
    assert tr.episode.tolist() == [0] * 3 + [1] * 5 + [2] * 2
    assert tr.step.tolist() == [0, 1, 2, 0, 1, 2, 3, 4, 0, 1]
    assert np.flatnonzero(tr.terminated).tolist() == [7]  # the terminal trajectory's end
    assert np.flatnonzero(tr.truncated).tolist() == [2, 9]


def test_trajectories_without_rewards_are_demonstrations_with_unknown_rewards(tmp_path):
    save_trajectories(tmp_path / "rollouts", trajectories(rews=False))
    out = tmp_path / "demos.parquet"
    assert invoke("import", tmp_path / "rollouts", "--format", "imitation", "--domain",
                  "gym:Pendulum-v1", "-o", out).exit_code == 0
    tr = read_transitions(out)
    assert len(tr) == 10 and np.isnan(tr.r).all()


def _refused(result, message):
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1 and message in lines[0], result.output


def test_what_does_not_fit_is_refused_in_one_line(tmp_path):
    trajs = trajectories()
    save_trajectories(tmp_path / "ok", trajs)
    out = tmp_path / "demos.parquet"
    _refused(invoke("import", tmp_path / "ok", "-o", out),
             "names no environment; give --domain NAME")
    trajs[1]["obs"] = trajs[1]["obs"][:-1]
    save_trajectories(tmp_path / "short", trajs, files=1)
    _refused(invoke("import", tmp_path / "short", "--domain", "gym:Pendulum-v1", "-o", out),
             "trajectory 1: 5 observations for 5 actions (expected actions + 1")
    trajs = trajectories()
    trajs[2]["acts"][0, 0] = np.inf
    save_trajectories(tmp_path / "inf", trajs, files=1)
    _refused(invoke("import", tmp_path / "inf", "--domain", "gym:Pendulum-v1", "-o", out),
             "column 'acts', value 8: non-finite")
    _refused(invoke("import", tmp_path / "ok", "--format", "minari", "-o", out),
             "not a Minari dataset folder")
    assert not out.exists()


def _rewrite(folder, **columns):
    """The saved folder ``folder`` (one data file) with ``columns`` replaced."""
    name = json.loads((folder / "state.json").read_text())["_data_files"][0]["filename"]
    table = pa.ipc.open_stream((folder / name).read_bytes()).read_all()  # not mapped
    for key, value in columns.items():
        table = table.set_column(table.column_names.index(key), key, value)
    with pa.ipc.new_stream(folder / name, table.schema) as writer:
        writer.write_table(table)


@pytest.mark.parametrize(("columns", "message"), [
    ({"rews": pa.array([[0.0, 1.0], [0.0] * 5, [0.0, 0.0]])},
     "column 'rews', trajectory 0: not one reward per action"),
    ({"rews": pa.array([[0.0, None, 1.0], [0.0] * 5, [0.0, 0.0]])},
     "column 'rews': missing rewards inside a trajectory"),
    ({"rews": pa.array([None, [0.0] * 5, [0.0, 0.0]], pa.list_(pa.float64()))},
     "column 'rews': 1 missing trajectories"),
    ({"rews": pa.array([1.0, 2.0, 3.0])}, "column 'rews', trajectory 0: not one reward"),
    ({"terminal": pa.array(["yes", "no", "no"])},
     "column 'terminal' is string, not one bool per trajectory"),
])
def test_columns_of_the_wrong_shape_or_with_holes_are_refused_in_one_line(tmp_path, columns,
                                                                         message):
    save_trajectories(tmp_path / "t", trajectories(), files=1)
    _rewrite(tmp_path / "t", **columns)
    out = tmp_path / "demos.parquet"
    _refused(invoke("import", tmp_path / "t", "--domain", "gym:Pendulum-v1", "-o", out),
             message)
    assert not out.exists()


def test_a_folder_of_no_trajectories_is_refused(tmp_path):
    save_trajectories(tmp_path / "t", trajectories(), files=1)
    name = json.loads((tmp_path / "t/state.json").read_text())["_data_files"][0]["filename"]
    table = pa.ipc.open_stream(tmp_path / "t" / name).read_all().slice(0, 0)
    with pa.ipc.new_stream(tmp_path / "t" / name, table.schema) as writer:
        writer.write_table(table)
    _refused(invoke("import", tmp_path / "t", "--domain", "gym:Pendulum-v1", "-o",
                    tmp_path / "d.parquet"), "no trajectories")


def imitation_dict(trajs):
    """The dict ``imitation.data.huggingface_utils.trajectories_to_dict`` builds (imitation's
    source, src/imitation/data/huggingface_utils.py): per trajectory ``obs`` (T + 1, d) and
    ``acts`` (T, d_a) numpy arrays, ``infos`` T encoded strings (jsonpickle's encoding of an
    empty info dict is ``"{}"``), ``terminal`` a bool and, with rewards, ``rews`` (T,)."""
    out = {"obs": [t["obs"] for t in trajs], "acts": [t["acts"] for t in trajs],
           "infos": [["{}"] * len(t["acts"]) for t in trajs],
           "terminal": [t["terminal"] for t in trajs]}
    if "rews" in trajs[0]:
        out["rews"] = [t["rews"] for t in trajs]
    return out


@pytest.mark.parametrize("shards,rews", [(1, True), (2, True), (3, False)])
def test_a_real_datasets_folder_saved_as_imitation_saves_it_imports(tmp_path, shards, rews):
    """imitation.data.serialize.save is ``trajectories_to_dataset(trajs).save_to_disk(p)``
    with ``trajectories_to_dataset`` = ``datasets.Dataset.from_dict(trajectories_to_dict(
    trajs))``; the same two calls here, with HuggingFace ``datasets`` itself (imitation is
    not installed: it needs torch)."""
    datasets = pytest.importorskip("datasets")
    trajs = trajectories(rews=rews)
    datasets.Dataset.from_dict(imitation_dict(trajs)).save_to_disk(
        str(tmp_path / "rollouts"), num_shards=shards)
    out = tmp_path / "demos.parquet"
    result = invoke("import", tmp_path / "rollouts", "--domain", "gym:Pendulum-v1", "-o", out)
    assert result.exit_code == 0, result.output
    tr = read_transitions(out)
    np.testing.assert_array_equal(tr.s, np.vstack([t["obs"][:-1] for t in trajs]))
    np.testing.assert_array_equal(tr.s2, np.vstack([t["obs"][1:] for t in trajs]))
    np.testing.assert_array_equal(tr.a, np.vstack([t["acts"] for t in trajs]))
    if rews:
        np.testing.assert_array_equal(tr.r, np.concatenate([t["rews"] for t in trajs]))
    else:
        assert np.isnan(tr.r).all()
    assert tr.episode.tolist() == [0] * 3 + [1] * 5 + [2] * 2
    assert np.flatnonzero(tr.terminated).tolist() == [7]
    assert np.flatnonzero(tr.truncated).tolist() == [2, 9]


@pytest.mark.parametrize("listed", ["outside", "../outside", "{abs}"])
def test_a_data_file_listed_outside_the_folder_is_looked_up_inside_it(tmp_path, listed):
    """state.json names its data files; a name leading out of the folder (absolute, or
    with '..') is reduced to its last part, so a file outside is never opened."""
    save_trajectories(tmp_path / "t", trajectories(), files=1)
    state = tmp_path / "t/state.json"
    name = json.loads(state.read_text())["_data_files"][0]["filename"]
    shutil.copyfile(tmp_path / "t" / name, tmp_path / "outside")  # readable, outside
    listed = listed.format(abs=tmp_path / "outside")
    state.write_text(json.dumps({"_data_files": [{"filename": listed}]}))
    _refused(invoke("import", tmp_path / "t", "--domain", "gym:Pendulum-v1", "-o",
                    tmp_path / "d.parquet"), "outside: not found")
    assert not (tmp_path / "d.parquet").exists()
