"""Minari datasets in and out (issue 14 item 1): a dataset made by minari imports to the
exact arrays, export -> import gives the same bytes, every refusal is one line."""

import json
import shutil
import sys

import numpy as np
import pytest

from armrl.io.transitions import Transitions, read_transitions, write_transitions

minari = pytest.importorskip("minari")
gymnasium = pytest.importorskip("gymnasium")
from tests.io.helpers import episodes, invoke, make_dataset, one_line_error  # noqa: E402


@pytest.mark.parametrize("data_format", ["arrow", "parquet", "hdf5"])
def test_a_dataset_made_by_minari_imports_to_the_exact_arrays(datasets, tmp_path, data_format):
    if data_format == "hdf5":
        pytest.importorskip("h5py")
    eps = episodes()
    make_dataset("test/pend-v0", eps, data_format)
    out = tmp_path / "t.parquet"
    result = invoke("import", "test/pend-v0", "-o", out)  # an id under MINARI_DATASETS_PATH
    assert result.exit_code == 0, result.output
    assert "imported 10 transitions (2 episodes) of gym:Pendulum-v1" in result.output
    tr = read_transitions(out)
    assert tr.domain == "gym:Pendulum-v1" and tr.params == {}
    assert tr.state_names == ("o0", "o1", "o2") and tr.action_names == ("u0",)
    np.testing.assert_array_equal(tr.s, np.vstack([ep["observations"][:-1] for ep in eps]))
    np.testing.assert_array_equal(tr.s2, np.vstack([ep["observations"][1:] for ep in eps]))
    np.testing.assert_array_equal(tr.a, np.vstack([ep["actions"] for ep in eps]))
    np.testing.assert_array_equal(tr.r, np.concatenate([ep["rewards"] for ep in eps]))
    np.testing.assert_array_equal(tr.terminated, np.concatenate([ep["terminations"]
                                                                  for ep in eps]))
    np.testing.assert_array_equal(tr.truncated, np.concatenate([ep["truncations"]
                                                                 for ep in eps]))
    assert tr.episode.tolist() == [0] * 4 + [1] * 6
    assert tr.step.tolist() == [0, 1, 2, 3, 0, 1, 2, 3, 4, 5]
    again = tmp_path / "again.parquet"  # the dataset folder itself, and its data/ folder
    assert invoke("import", datasets / "test" / "pend-v0", "-o", again).exit_code == 0
    assert again.read_bytes() == out.read_bytes()
    assert invoke("import", datasets / "test" / "pend-v0" / "data", "--format", "minari",
                  "-o", again).exit_code == 0


@pytest.mark.parametrize("data_format", ["arrow", "parquet", "hdf5"])
@pytest.mark.parametrize(("env", "params"), [("pendulum", []), ("arm", ["resistance=3.0"]),
                                             ("gym:Pendulum-v1", ["g=9.81"])])
def test_export_loads_in_minari_and_imports_back_to_the_same_bytes(datasets, tmp_path, env,
                                                                   params, data_format):
    if data_format == "hdf5":
        pytest.importorskip("h5py")
    original = tmp_path / "t.parquet"
    args = [a for p in params for a in ("--param", p)]
    assert invoke("sample", "--env", env, *args, "--n", 60, "--episode-steps", 7, "-o",
                  original).exit_code == 0
    result = invoke("export", original, "--dataset-id", "armrl/t-v0", "--format", data_format)
    assert result.exit_code == 0, result.output
    assert f"exported 60 transitions (9 episodes) of {env} to {datasets}/armrl/t-v0" \
        in result.output
    dataset = minari.load_dataset("armrl/t-v0")
    tr = read_transitions(original)
    assert dataset.total_steps == 60 and dataset.total_episodes == 9
    for i, episode in enumerate(dataset.iterate_episodes()):  # every one, as minari reads it
        rows = np.flatnonzero(tr.episode == i)
        np.testing.assert_array_equal(episode.observations,
                                      np.vstack([tr.s[rows], tr.s2[rows[-1:]]]))
        np.testing.assert_array_equal(episode.actions, tr.a[rows])
        np.testing.assert_array_equal(episode.rewards, tr.r[rows])
        np.testing.assert_array_equal(episode.truncations, tr.truncated[rows])
    assert i == 8
    if env.startswith("gym:"):
        assert dataset.spec.env_spec.id == "Pendulum-v1"
        assert dataset.spec.env_spec.kwargs == {"g": 9.81}
    back = tmp_path / "back.parquet"
    assert invoke("import", "armrl/t-v0", "-o", back).exit_code == 0
    assert back.read_bytes() == original.read_bytes()


def test_episode_ids_other_than_0_to_n_survive_the_round_trip(datasets, tmp_path):
    original, back = tmp_path / "t.parquet", tmp_path / "back.parquet"
    invoke("sample", "--env", "mountaincar", "--n", 30, "-o", original)
    tr = read_transitions(original)
    tr.episode = tr.episode * 10 + 5
    write_transitions(original, tr)
    assert invoke("export", original, "--dataset-id", "armrl/ids-v0").exit_code == 0
    assert invoke("import", "armrl/ids-v0", "-o", back).exit_code == 0
    assert back.read_bytes() == original.read_bytes()


def _edit(path, **changes):
    meta = json.loads(path.read_text())
    meta.update(changes)
    path.write_text(json.dumps(meta))


def _space(kind="Box", **extra):
    return json.dumps({"type": kind, "dtype": "float64", "shape": [3], "low": [-1] * 3,
                       "high": [1] * 3, **extra})


@pytest.mark.parametrize(("spoil", "message"), [
    (lambda d: _edit(d / "metadata.json", observation_space=_space("Dict")),
     "Dict observations are not supported"),
    (lambda d: _edit(d / "metadata.json", observation_space=_space(
        dtype="uint8", shape=[8, 8, 3])), "image observations (uint8 (8, 8, 3)) are not supported"),
    (lambda d: _edit(d / "metadata.json", action_space=_space("Discrete")),
     "Discrete actions are not supported"),
    (lambda d: _edit(d / "1" / "metadata.json", total_steps=5),
     "episode 1: 7 observations for 5 steps (expected steps + 1"),
    (lambda d: _edit(d / "metadata.json", env_spec=json.dumps({"id": "evil:Env-v0"})),
     "environment 'gym:evil:Env-v0': expected a registered environment"),
    (lambda d: shutil.rmtree(d / "0") or shutil.rmtree(d / "1"), "no episodes"),
])
def test_what_does_not_fit_is_refused_in_one_line_and_writes_nothing(datasets, tmp_path,
                                                                    spoil, message):
    make_dataset("test/bad-v0", episodes())
    spoil(datasets / "test" / "bad-v0" / "data")
    out = tmp_path / "t.parquet"
    one_line_error(invoke("import", "test/bad-v0", "-o", out), message)
    assert not out.exists()


@pytest.mark.parametrize("where", ["observations", "actions"])
def test_non_finite_values_are_refused_naming_episode_and_step(datasets, tmp_path, where):
    eps = episodes()
    eps[1][where][2, 0] = np.inf if where == "actions" else np.nan
    make_dataset("test/nan-v0", eps)
    out = tmp_path / "t.parquet"
    one_line_error(invoke("import", "test/nan-v0", "-o", out),
                   f"episode 1, step 2, '{where}': non-finite value")
    assert not out.exists()


def test_a_folder_that_is_no_dataset_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    one_line_error(invoke("import", tmp_path / "empty", "-o", tmp_path / "t.parquet"),
                   "not a Minari dataset (folder or id) or an imitation trajectory folder")
    one_line_error(invoke("import", "no/such-v0", "--format", "minari", "-o",
                          tmp_path / "t.parquet"), "not a Minari dataset folder")


def test_a_datasets_root_holding_one_dataset_imports_it_and_one_holding_two_is_refused(
        datasets, tmp_path):
    make_dataset("test/one-v0", episodes())
    out = tmp_path / "t.parquet"
    assert invoke("import", datasets, "-o", out).exit_code == 0
    np.testing.assert_array_equal(read_transitions(out).s[:4], episodes()[0]["observations"][:4])
    out.unlink()
    make_dataset("test/two-v0", episodes())
    one_line_error(invoke("import", datasets, "-o", out),
                   "a datasets folder holding 2 datasets (test/one-v0, test/two-v0): name one")
    assert not out.exists()


def _sampled(tmp_path, n=40):
    path = tmp_path / "t.parquet"
    invoke("sample", "--env", "pendulum", "--n", n, "--episode-steps", 10, "-o", path)
    return path, read_transitions(path)


@pytest.mark.parametrize(("spoil", "message"), [
    (lambda tr: setattr(tr, "s2", tr.s2 + (np.arange(len(tr)) == 3)[:, None]),
     "row 3: s2 is not the next row's s"),
    (lambda tr: setattr(tr, "episode", np.r_[np.full(5, 2), tr.episode[5:]]),
     "the rows of episode 2 are not together"),
])
def test_export_refuses_rows_minari_cannot_store(datasets, tmp_path, spoil, message):
    path, tr = _sampled(tmp_path)
    spoil(tr)
    write_transitions(path, tr)
    one_line_error(invoke("export", path, "--dataset-id", "armrl/x-v0"), message)
    assert not (datasets / "armrl" / "x-v0").exists()


def test_export_refuses_a_bad_id_an_existing_dataset_extra_columns_and_no_minari(
        datasets, tmp_path, monkeypatch):
    path, tr = _sampled(tmp_path)
    for bad in ("../x-v0", "/abs/x-v0", "x", "a/b/c/d-v0"):
        one_line_error(invoke("export", path, "--dataset-id", bad), "expected NAMESPACE/NAME-vN")
    one_line_error(invoke("export", path), "parameter 'dataset_id': required")
    assert invoke("export", path, "--dataset-id", "armrl/x-v0").exit_code == 0
    one_line_error(invoke("export", path, "--dataset-id", "armrl/x-v0"), "x-v0: exists")
    tr.extra = {"subject": np.zeros(len(tr), dtype=np.int64)}
    extra = tmp_path / "extra.parquet"
    write_transitions(extra, tr)
    one_line_error(invoke("export", extra, "--dataset-id", "armrl/y-v0"),
                   "column 'subject': extra columns cannot be exported")
    monkeypatch.setitem(sys.modules, "minari", None)
    one_line_error(invoke("export", path, "--dataset-id", "armrl/z-v0"),
                   "armrl export needs the minari package")
    assert not (datasets / "armrl" / "y-v0").exists() and not (datasets / "armrl" / "z-v0"
                                                                ).exists()


def test_demonstrations_with_unknown_rewards_round_trip(datasets, tmp_path):
    path, tr = _sampled(tmp_path)
    tr.r = np.full(len(tr), np.nan)  # as preprocess stores them
    write_transitions(path, tr)
    back = tmp_path / "back.parquet"
    assert invoke("export", path, "--dataset-id", "armrl/demos-v0").exit_code == 0
    assert invoke("import", "armrl/demos-v0", "-o", back).exit_code == 0
    assert back.read_bytes() == path.read_bytes()
    assert np.isnan(read_transitions(back).r).all()


def test_a_dataset_naming_no_environment_needs_a_domain(datasets, tmp_path):
    make_dataset("test/anon-v0", episodes(d_s=2), env=None)
    out = tmp_path / "t.parquet"
    one_line_error(invoke("import", "test/anon-v0", "-o", out),
                   "names no environment; give --domain NAME")
    one_line_error(invoke("import", "test/anon-v0", "--domain", "gym:Pendulum-v1", "-o", out),
                   "2 observations and 1 actions do not fit gym:Pendulum-v1's")
    assert not out.exists()
    result = invoke("import", "test/anon-v0", "--domain", "mountaincar", "-o", out)
    assert result.exit_code == 0, result.output
    tr = read_transitions(out)
    assert tr.domain == "mountaincar" and tr.state_names == ("p", "v")
    assert isinstance(tr, Transitions) and tr.params == {}


@pytest.mark.parametrize(("key", "value", "message"), [
    ("armrl", "{not json", "metadata 'armrl' is not a JSON object"),
    ("armrl", json.dumps({"domain": "pendulum", "state_names": ["a"], "action_names": ["u"]}),
     "metadata 'armrl' does not fit the spaces"),
    ("armrl", json.dumps({"domain": "pendulum", "state_names": ["a", "b", "c"],
                          "action_names": ["u"], "episodes": [0]}),
     "'episodes' must list 2 distinct episode ids"),
    ("env_spec", "[1, 2]", "metadata 'env_spec' is not a JSON object"),
    ("observation_space", json.dumps({"type": "Box"}), "no numeric 'low' bounds"),
])
def test_malformed_metadata_is_refused_in_one_line(datasets, tmp_path, key, value, message):
    make_dataset("test/meta-v0", episodes())
    _edit(datasets / "test" / "meta-v0" / "data" / "metadata.json", **{key: value})
    one_line_error(invoke("import", "test/meta-v0", "-o", tmp_path / "t.parquet"), message)
