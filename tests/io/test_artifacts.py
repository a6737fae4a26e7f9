import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis.extra import numpy as hnp

from armrl.errors import ArtifactError
from armrl.io.artifacts import load_artifact, save_artifact, sidecar_path


def test_round_trip_records_kind_params_and_hash(tmp_path):
    path = tmp_path / "tree.joblib"
    sha = save_artifact(path, {"w": np.arange(4.0), "name": "x"}, "tree", {"depth": 3})
    art = load_artifact(path, kind="tree")
    np.testing.assert_array_equal(art.data["w"], np.arange(4.0))
    assert (art.kind, art.params, art.sha256) == ("tree", {"depth": 3}, sha)
    side = json.loads(sidecar_path(path).read_text())
    assert side["sha256"] == sha and side["schema_version"] == 1 and "armrl_version" in side


@settings(max_examples=30, deadline=None)
@given(arr=hnp.arrays(np.float64, hnp.array_shapes(max_dims=2, max_side=20)))
def test_save_load_is_exact_and_deterministic(tmp_path_factory, arr):
    d = tmp_path_factory.mktemp("a")
    sha1 = save_artifact(d / "a.joblib", {"x": arr}, "blob")
    sha2 = save_artifact(d / "b.joblib", {"x": arr}, "blob")
    assert sha1 == sha2  # same data, same bytes
    np.testing.assert_array_equal(load_artifact(d / "a.joblib").data["x"], arr)


def test_a_corrupt_file_fails_its_hash_check(tmp_path):
    path = tmp_path / "p.joblib"
    save_artifact(path, {"x": 1}, "policy")
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="sha256 does not match"):
        load_artifact(path)


def test_missing_sidecar_means_incomplete(tmp_path):
    path = tmp_path / "p.joblib"
    save_artifact(path, {"x": 1}, "policy")
    sidecar_path(path).unlink()
    with pytest.raises(ArtifactError, match=r"sidecar .* is missing"):
        load_artifact(path)


def test_wrong_kind_is_refused(tmp_path):
    path = tmp_path / "p.joblib"
    save_artifact(path, {"x": 1}, "tree")
    with pytest.raises(ArtifactError, match="is a 'tree' artifact, expected 'policy'"):
        load_artifact(path, kind="policy")


def test_missing_file(tmp_path):
    with pytest.raises(ArtifactError, match="not found"):
        load_artifact(tmp_path / "nope.joblib")


def test_a_failed_write_leaves_the_old_artifact(tmp_path, monkeypatch):
    path = tmp_path / "p.joblib"
    save_artifact(path, {"x": 1}, "policy")

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("armrl.io.atomic.os.replace", boom)
    with pytest.raises(OSError):
        save_artifact(path, {"x": 2}, "policy")
    monkeypatch.undo()
    assert load_artifact(path).data == {"x": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.joblib", "p.joblib.json"]


def test_an_equal_dtype_of_another_origin_gives_the_same_bytes(tmp_path):
    """A pickle memoises dtypes by identity: an array whose float64 dtype is an equal
    object of another origin (unpickled here; numba's cold cache made such arrays) must
    not change the artifact's bytes (FQI's ensemble pi_tree differed between the first and
    later runs of the same command)."""
    import pickle

    other = pickle.loads(pickle.dumps(np.dtype("f8")))
    assert other == np.dtype("f8") and other is not np.dtype("f8")
    shared = np.arange(3.0)
    plain = {"a": np.arange(4.0), "b": [np.ones(2), (np.zeros(1),)], "s": shared, "t": shared}
    odd = {"a": np.arange(4.0).view(other), "b": [np.ones(2).view(other),
                                                 (np.zeros(1).view(other),)],
           "s": shared, "t": shared}
    sha_plain = save_artifact(tmp_path / "plain.joblib", plain, "test")
    sha_odd = save_artifact(tmp_path / "odd.joblib", odd, "test")
    assert sha_plain == sha_odd
    back = load_artifact(tmp_path / "odd.joblib", "test").data
    np.testing.assert_array_equal(back["b"][1][0], np.zeros(1))
