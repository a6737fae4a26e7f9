"""A Minari HDF5 file is read as data only (docs/security.md): links, virtual and
external datasets, stray objects and odd attributes are refused in one line naming the
file and the object, before any data is read."""

import numpy as np
import pytest

from tests.io.helpers import episodes, invoke, make_dataset, one_line_error

h5py = pytest.importorskip("h5py")
pytest.importorskip("minari")


def _hdf5(datasets):
    make_dataset("test/h5-v0", episodes(), data_format="hdf5")
    return datasets / "test" / "h5-v0" / "data" / "main_data.hdf5"


def _outside(tmp_path):
    """A file outside the dataset that an external link could name."""
    other = tmp_path / "outside.h5"
    with h5py.File(other, "w") as f:
        f["secret"] = np.arange(5.0)
        g = f.create_group("episode_9")
        for key in ("observations", "actions", "rewards", "terminations", "truncations"):
            g[key] = np.zeros((3, 1))
    return other


def _external_group(f, tmp):
    f["episode_5"] = h5py.ExternalLink(str(_outside(tmp)), "/episode_9")


def _external_dataset(f, tmp):
    del f["episode_0/observations"]
    f["episode_0/observations"] = h5py.ExternalLink(str(_outside(tmp)), "/secret")


def _soft(f, tmp):
    f["episode_7"] = h5py.SoftLink("/episode_0")


def _virtual(f, tmp):
    other = _outside(tmp)
    layout = h5py.VirtualLayout(shape=(5,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(other), "secret", shape=(5,))
    del f["episode_0/rewards"]
    f["episode_0"].create_virtual_dataset("rewards", layout)


def _raw_external(f, tmp):
    raw = tmp / "raw.bin"
    raw.write_bytes(np.zeros(4).tobytes())
    del f["episode_0/rewards"]
    f["episode_0"].create_dataset("rewards", shape=(4,), dtype="f8",
                                  external=[(str(raw), 0, 32)])


def _stray(f, tmp):
    f["notes"] = np.arange(3)


def _odd_name(f, tmp):
    f.create_group("episode_x")


def _string_attr(f, tmp):
    f["episode_0"].attrs["total_steps"] = "four"


def _text(f, tmp):
    del f["episode_0/rewards"]
    f["episode_0/rewards"] = np.array([b"a", b"b", b"c", b"d"])


@pytest.mark.parametrize(("spoil", "message"), [
    (_external_group, "/episode_5 is an external link"),
    (_external_dataset, "/episode_0/observations is an external link"),
    (_soft, "/episode_7 is a soft link"),
    (_virtual, "episode_0/rewards: its data lives in other files"),
    (_raw_external, "episode_0/rewards: its data lives in other files"),
    (_stray, "/notes: expected only groups named episode_<id>"),
    (_odd_name, "/episode_x: expected only groups named episode_<id>"),
    (_string_attr, "episode_0 attribute 'total_steps' is 'four', not an integer"),
    (_text, "episode_0/rewards: |S1 of shape (4,), not numbers"),
])
def test_what_an_hdf5_file_must_not_hold_is_refused_in_one_line(datasets, tmp_path, spoil,
                                                                message):
    path = _hdf5(datasets)
    with h5py.File(path, "a") as f:
        spoil(f, tmp_path)
    out = tmp_path / "t.parquet"
    one_line_error(invoke("import", "test/h5-v0", "-o", out), message)
    assert not out.exists()


def test_an_untouched_hdf5_dataset_still_imports(datasets, tmp_path):
    _hdf5(datasets)
    result = invoke("import", "test/h5-v0", "-o", tmp_path / "t.parquet")
    assert result.exit_code == 0, result.output
