"""Item 5 (but the library index): data is data.  A gym id read from a file may not name
a module (gymnasium would import it); raw-log names must resolve inside the log folder;
``armrl show`` does not unpickle an artifact unless ``--load`` is given."""

from __future__ import annotations

import hashlib
import json
import os
import sys

import joblib
import numpy as np
import pyarrow.parquet as pq
import pytest

from armrl.envs import make_env
from armrl.errors import ParameterError
from armrl.io.rawlogs import TrialData, TrialEntry, write_index, write_trial
from tests.reliability.helpers import assert_refused, invoke, tree_digest

EVIL = "gym:armrl_planted_module:Evil-v0"


@pytest.fixture
def planted(tmp_path, monkeypatch):
    """A module on sys.path that leaves a marker file when imported; returns the marker."""
    marker = tmp_path / "planted-module-ran"
    code = f"import pathlib\npathlib.Path({str(marker)!r}).write_text('ran')\n"
    (tmp_path / "armrl_planted_module.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield marker
    sys.modules.pop("armrl_planted_module", None)


def with_domain(src, dst, domain):
    """A copy of transitions file ``src`` whose metadata names ``domain``."""
    table = pq.read_table(src)
    meta = {**table.schema.metadata, b"armrl.domain": domain.encode()}
    pq.write_table(table.replace_schema_metadata(meta), dst)
    return dst


@pytest.mark.parametrize("command", ["show", "fqi", "irl", "models add", "models match"])
def test_a_gym_module_named_by_a_transitions_file_is_not_imported(tmp_path, random_parquet,
                                                                  planted, command):
    bad = with_domain(random_parquet, tmp_path / "bad.parquet", EVIL)
    if command == "models match":  # a real library to match against
        made = invoke("models", "add", tmp_path / "lib", "--samples", random_parquet,
                      "--kind", "transition", "--max-depth", 1)
        assert made.exit_code == 0, made.output
    before = tree_digest(tmp_path)
    out = tmp_path / "out"
    args = {"show": ["show", bad],
            "fqi": ["fqi", "--samples", bad, "-o", out],
            "irl": ["irl", "--expert", bad, "--random", random_parquet, "-o",
                    tmp_path / "r.joblib"],
            "models add": ["models", "add", tmp_path / "lib", "--samples", bad],
            "models match": ["models", "match", tmp_path / "lib", "--samples", bad]}[command]
    assert_refused(invoke(*args), str(bad), "armrl.domain", EVIL, "no 'module:' part")
    assert not planted.exists()
    assert tree_digest(tmp_path) == before  # nothing written, nothing changed


@pytest.mark.parametrize("domain", [EVIL, "gym:armrl_planted_module:Evil", "gym:a/b/c",
                                    "gym:../x", "gym:", "arm:x"])
def test_a_manifest_may_not_name_a_gym_module(tmp_path, planted, domain):
    m = tmp_path / "m.yaml"
    m.write_text(f"run: demo\nseed: 0\ndomain: '{domain}'\ntasks: [{{name: a}}]\n"
                 "stages: [{name: random, uses: sample, params: {n: 10}}]\n")
    for command in ("run", "status"):
        assert_refused(invoke(command, m), str(m), "domain", repr(domain))
    assert not planted.exists() and not (tmp_path / "artifacts").exists()


def test_make_env_refuses_a_module_unless_trusted(planted):
    pytest.importorskip("gymnasium")
    with pytest.raises(ParameterError, match="no 'module:' part"):
        make_env(EVIL)
    assert not planted.exists()
    with pytest.raises(ParameterError, match="cannot make it"):  # imported, not registered
        make_env(EVIL, trusted=True)
    assert planted.exists()


def test_the_command_line_may_name_a_gym_module(tmp_path, planted):
    """What the user types is trusted: --env gym:<module>:<id> imports the module."""
    pytest.importorskip("gymnasium")
    result = invoke("sample", "--env", EVIL, "--n", 10, "-o", tmp_path / "x.parquet")
    assert planted.exists()
    assert_refused(result, "cannot make it")  # the planted module registers nothing


def test_plain_gym_ids_from_files_still_work(tmp_path):
    pytest.importorskip("gymnasium")
    out = tmp_path / "p.parquet"
    assert invoke("sample", "--env", "gym:Pendulum-v1", "--n", 20, "-o", out).exit_code == 0
    result = invoke("show", out)
    assert result.exit_code == 0 and "domain: gym:Pendulum-v1" in result.output


# -- raw logs -----------------------------------------------------------------------------

SECRET = "SECRET-LINE-of-a-file-outside"


def raw_folder(tmp_path, name):
    """A raw log folder whose one trial is listed as ``name``; a secret file beside it."""
    raw = tmp_path / "raw"
    raw.mkdir()
    n = 1000
    t = np.arange(n) / 1000.0
    write_trial(raw / "good.csv", TrialData(t, np.zeros((n, 3)), (t > 0.8).astype(np.int8)))
    (tmp_path / "secret.csv").write_text(f"t,dq1,dq2,dq3,button\n{SECRET},x,x,x,x\n")
    if name == "link.csv":
        os.symlink(tmp_path / "secret.csv", raw / "link.csv")
    if name == "sub/link.csv":
        (raw / "sub").mkdir()
        os.symlink(tmp_path, raw / "sub" / "up", target_is_directory=True)
        name = "sub/up/secret.csv"
    write_index(raw, [TrialEntry(name, "s01", 3.0, 0.0792, 1)])
    return raw


@pytest.mark.parametrize(("name", "culprit"), [
    ("../secret.csv", "no absolute path, no '..'"),
    ("SECRET_ABS", "no absolute path, no '..'"),
    ("link.csv", "symlink leading out of the log folder"),
    ("sub/link.csv", "symlink leading out of the log folder"),
    ("good/../../secret.csv", "no absolute path, no '..'"),
], ids=["dotdot", "absolute", "symlink", "symlinked-folder", "dotdot-inside"])
@pytest.mark.parametrize("on_error", ["fail", "skip"])
def test_raw_log_names_must_stay_inside_the_folder(tmp_path, name, culprit, on_error):
    if name == "SECRET_ABS":
        name = str(tmp_path / "secret.csv")
    raw = raw_folder(tmp_path, name)
    before = tree_digest(tmp_path)
    out = tmp_path / "demos.parquet"
    result = invoke("preprocess", raw, "-o", out, "--on-error", on_error)
    line = assert_refused(result, "trials.csv", "row 0", "column 'file'", culprit)
    assert SECRET not in result.output
    assert ("1 skipped" in line) == (on_error == "skip")
    assert not out.exists() and tree_digest(tmp_path) == before


def test_a_symlink_inside_the_folder_is_fine(tmp_path):
    raw = raw_folder(tmp_path, "alias.csv")
    os.symlink(raw / "good.csv", raw / "alias.csv")
    result = invoke("preprocess", raw, "-o", tmp_path / "demos.parquet")
    assert result.exit_code == 0, result.output


# -- show ---------------------------------------------------------------------------------

class Payload:
    """Unpickling this runs os.mkdir(marker): a stand-in for any code."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def forged_artifact(tmp_path):
    """A joblib file whose unpickling runs code, with a sidecar whose hash matches."""
    marker = tmp_path / "payload-ran"
    path = tmp_path / "policy.joblib"
    joblib.dump(Payload(marker), path)
    sidecar = {"sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "kind": "policy",
               "schema_version": 1, "armrl_version": "0", "params": {"seed": 0}}
    (tmp_path / "policy.joblib.json").write_text(json.dumps(sidecar))
    return path, marker


def test_show_reads_the_sidecar_and_unpickles_nothing(tmp_path):
    path, marker = forged_artifact(tmp_path)
    result = invoke("show", path)
    assert result.exit_code == 0, result.output
    assert "policy artifact" in result.output and "payload not loaded" in result.output
    assert not marker.exists()


def test_show_load_unpickles_and_a_forged_payload_is_one_line(tmp_path):
    """--load is the user's word that the file is trusted: its code runs (docs/security.md);
    a payload that is not armrl's is then refused in one line."""
    path, marker = forged_artifact(tmp_path)
    assert_refused(invoke("show", "--load", path), str(path), "not an armrl artifact payload")
    assert marker.exists()


@pytest.mark.parametrize(("sidecar", "culprit"), [
    (None, "sidecar policy.joblib.json is missing"),
    ("{", "unreadable sidecar"),
    ('{"kind": "policy"}', "lacks the fields"),
    ('{"kind": "policy", "sha256": "00"}', "sha256 does not match"),
    ("SHA_PARAMS", "'params' must be a JSON object"),
], ids=["missing", "not-json", "no-hash", "bad-hash", "bad-params"])
def test_show_checks_the_sidecar_without_loading(tmp_path, sidecar, culprit):
    path, marker = forged_artifact(tmp_path)
    side = tmp_path / "policy.joblib.json"
    if sidecar is None:
        side.unlink()
    elif sidecar == "SHA_PARAMS":
        doc = json.loads(side.read_text())
        side.write_text(json.dumps({**doc, "params": [1, 2]}))
    else:
        side.write_text(sidecar)
    assert_refused(invoke("show", path), culprit)
    assert not marker.exists()


def test_a_one_letter_namespace_is_refused_in_one_line_not_by_minari(tmp_path):
    """Minari needs namespaces of 2 characters or more: armrl's own check said yes to
    'a/b-v0' and Minari then raised a traceback (issue 27)."""
    pytest.importorskip("minari")
    samples = tmp_path / "t.parquet"
    assert invoke("sample", "--env", "arm", "--n", 20, "-o", samples).exit_code == 0
    assert_refused(invoke("export", samples, "--dataset-id", "a/b-v0", "--root",
                          tmp_path / "ds"), "'a/b-v0'", "at least 2 characters")
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize("blocked", ["root", "namespace"])
def test_export_under_a_regular_file_names_it(tmp_path, blocked):
    """`--root` on a regular file (or a file where the namespace folder goes) was a
    NotADirectoryError traceback."""
    pytest.importorskip("minari")
    samples = tmp_path / "t.parquet"
    assert invoke("sample", "--env", "arm", "--n", 20, "-o", samples).exit_code == 0
    root = tmp_path / "ds"
    if blocked == "root":
        root.write_text("mine")
        file = root
    else:
        root.mkdir()
        file = root / "ab"
        file.write_text("mine")
    result = invoke("export", samples, "--dataset-id", "ab/t-v0", "--root", root)
    assert_refused(result, f"{file}: not a folder", "--root")
    assert file.read_text() == "mine"


@pytest.mark.slow
def test_a_fifo_where_a_minari_episode_file_should_be_is_refused_not_waited_on(tmp_path):
    """Before, `armrl import` blocked forever opening the FIFO (run in a subprocess with a
    timeout, so that a regression fails instead of hanging the suite)."""
    import os
    import subprocess
    import sys

    pytest.importorskip("minari")
    samples = tmp_path / "t.parquet"
    assert invoke("sample", "--env", "arm", "--n", 40, "-o", samples).exit_code == 0
    assert invoke("export", samples, "--dataset-id", "ab/t-v0", "--root",
                  tmp_path / "ds").exit_code == 0
    episode = next((tmp_path / "ds/ab/t-v0/data").glob("*/part-0.arrow"))
    episode.unlink()
    os.mkfifo(episode)
    done = subprocess.run([sys.executable, "-m", "armrl", "import", tmp_path / "ds/ab/t-v0",
                           "-o", tmp_path / "imported.parquet"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].endswith("part-0.arrow is a FIFO, not a "
                                                         "regular file")
    assert not (tmp_path / "imported.parquet").exists()


def _exported(tmp_path):
    """A valid Minari dataset (Arrow) of 4 arm episodes, and its folder."""
    pytest.importorskip("minari")
    samples = tmp_path / "t.parquet"
    assert invoke("sample", "--env", "arm", "--n", 40, "-o", samples).exit_code == 0
    assert invoke("export", samples, "--dataset-id", "ab/t-v0", "--root",
                  tmp_path / "ds").exit_code == 0
    return tmp_path / "ds/ab/t-v0"


def _meta(folder, change, episode=None):
    import json

    path = folder / "data" / (f"{episode}/metadata.json" if episode is not None else
                              "metadata.json")
    path.write_text(json.dumps(change(json.loads(path.read_text()))))


def _space(meta, size):
    import json

    space = json.loads(meta["observation_space"])
    meta["observation_space"] = json.dumps({**space, "shape": [size], "low": [0.0] * size,
                                            "high": [1.0] * size})
    return meta


def _dup_ids(meta):
    import json

    known = json.loads(meta["armrl"])
    meta["armrl"] = json.dumps({**known, "episodes": [0, 0, 1, 2]})
    return meta


@pytest.mark.parametrize(("label", "mutate", "message"), [
    ("metadata a JSON list", lambda f: _meta(f, lambda m: [m]),
     "metadata.json: expected a JSON object, got a JSON list"),
    ("an episode's metadata a list", lambda f: _meta(f, lambda m: [m], 0),
     "episode 0: metadata.json: expected a JSON object"),
    ("total_steps a string", lambda f: _meta(f, lambda m: {**m, "total_steps": "ten"}, 0),
     "'total_steps' must be an integer, got 'ten'"),
    ("a declared size the data do not have", lambda f: _meta(f, lambda m: _space(m, 4)),
     "'observations': 2 values per row, where the metadata's space declares 4"),
    ("a garbage main_data.hdf5", lambda f: (_meta(f, lambda m: {**m, "data_format": "hdf5"}),
                                            (f / "data/main_data.hdf5").write_bytes(b"x")),
     "main_data.hdf5: not a readable HDF5 file"),
    ("duplicate episode ids", lambda f: _meta(f, _dup_ids),
     "distinct episode ids"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_a_malformed_minari_dataset_is_one_line_not_a_traceback(tmp_path, label, mutate,
                                                               message):
    """Each of these was a traceback (AttributeError, numpy's UFuncNoLoopError, a reshape
    error, h5py's OSError) or, for repeated episode ids, episodes silently merged."""
    folder = _exported(tmp_path)
    mutate(folder)
    before = tree_digest(folder)
    out = tmp_path / "imported.parquet"
    assert_refused(invoke("import", folder, "-o", out), message)
    assert not out.exists() and tree_digest(folder) == before


def test_a_symlink_leading_out_of_a_minari_dataset_is_refused(tmp_path):
    """Before, a dataset's episode file that was a link to a file outside the dataset was
    followed and imported (raw log folders already refused such links)."""
    folder = _exported(tmp_path)
    episode = next((folder / "data").glob("*/part-0.arrow"))
    outside = tmp_path / "elsewhere.arrow"
    episode.rename(outside)
    episode.symlink_to(outside)
    out = tmp_path / "imported.parquet"
    assert_refused(invoke("import", folder, "-o", out), "part-0.arrow links to a file "
                   "outside")
    assert not out.exists()


@pytest.mark.parametrize("goal", [float("nan"), "near"])
def test_a_task_parameter_armrl_cannot_make_is_refused_at_import(tmp_path, goal):
    """Before, `armrl import` wrote a file whose task (a NaN or a string goal) every later
    command then refused."""
    import json

    folder = _exported(tmp_path)

    def forge(meta):
        known = json.loads(meta["armrl"])
        meta["armrl"] = json.dumps({**known, "params": {**known["params"], "goal": goal}})
        return meta

    _meta(folder, forge)
    out = tmp_path / "imported.parquet"
    assert_refused(invoke("import", folder, "-o", out), "metadata names the task arm",
                   "parameter 'goal'")
    assert not out.exists()
