import os

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import InputDataError
from armrl.io.transitions import Transitions, read_transitions, write_transitions


def make(n=5, r=None, extra=None):
    rng = np.random.default_rng(0)
    return Transitions(
        episode=np.repeat([0, 1], [3, n - 3]), step=np.r_[0:3, 0:n - 3],
        s=rng.normal(size=(n, 2)), a=rng.normal(size=(n, 1)), s2=rng.normal(size=(n, 2)),
        r=np.full(n, np.nan) if r is None else r, terminated=np.arange(n) == n - 1,
        truncated=np.arange(n) == 2, state_names=("x", "xdot"), action_names=("f",),
        domain="arm", params={"goal": 0.0792, "resistance": 3.0}, extra=extra or {})


def assert_same(a, b):
    for f in ("episode", "step", "s", "a", "s2", "r", "terminated", "truncated"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert (a.state_names, a.action_names, a.domain, a.params) == \
        (b.state_names, b.action_names, b.domain, b.params)


def test_round_trip_keeps_unknown_rewards_as_null(tmp_path):
    tr = make()
    write_transitions(tmp_path / "t.parquet", tr)
    table = pq.read_table(tmp_path / "t.parquet")
    assert table.column("r").null_count == 5
    assert table.schema.field("episode").type == pa.int64()
    assert table.schema.field("step").type == pa.int32()
    assert table.schema.metadata[b"armrl.domain"] == b"arm"
    assert_same(read_transitions(tmp_path / "t.parquet"), tr)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(4, 40), seed=st.integers(0, 1000))
def test_round_trip_is_exact(tmp_path_factory, n, seed):
    rng = np.random.default_rng(seed)
    tr = make(n, r=np.where(rng.random(n) < 0.3, np.nan, rng.normal(size=n)),
              extra={"trial": np.arange(n)})
    path = tmp_path_factory.mktemp("t") / "t.parquet"
    write_transitions(path, tr)
    back = read_transitions(path)
    assert_same(back, tr)
    np.testing.assert_array_equal(back.extra["trial"], np.arange(n))


def _rewrite(path, fn):
    table = pq.read_table(path)
    pq.write_table(fn(table), path)


@pytest.mark.parametrize(("mutate", "message"), [
    (lambda t: t.drop_columns(["s2_xdot"]), "missing column 's2_xdot'"),
    (lambda t: t.set_column(t.column_names.index("step"), "step",
                            pa.array(np.arange(5, dtype=np.float64))),
     "column 'step' has type double, expected int32"),
    (lambda t: t.set_column(t.column_names.index("s_x"), "s_x",
                            pa.array([0.0, np.inf, 0.0, 0.0, 0.0])),
     "row 1, column 's_x': non-finite"),
    (lambda t: t.set_column(t.column_names.index("a_f"), "a_f",
                            pa.array([0.0, 1.0, None, 0.0, 0.0], pa.float64())),
     "row 2, column 'a_f': null"),
    (lambda t: t.set_column(t.column_names.index("episode"), "episode",
                            pa.array([0, 0, -1, 1, 1], pa.int64())),
     "row 2, column 'episode': negative"),
    (lambda t: t.replace_schema_metadata({}), "not an armrl transitions file"),
    (lambda t: t.replace_schema_metadata({**t.schema.metadata,
                                          b"armrl.state_names": b"[not json"}),
     "malformed armrl schema metadata"),
    (lambda t: t.replace_schema_metadata({**t.schema.metadata,
                                          b"armrl.schema_version": b"99"}),
     "schema version 99 is newer"),
])
def test_bad_files_are_refused_naming_file_and_column(tmp_path, mutate, message):
    path = tmp_path / "t.parquet"
    write_transitions(path, make())
    _rewrite(path, mutate)
    with pytest.raises(InputDataError, match=message) as info:
        read_transitions(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_not_parquet_and_missing(tmp_path):
    (tmp_path / "x.parquet").write_text("hello")
    with pytest.raises(InputDataError, match="not a readable Parquet file"):
        read_transitions(tmp_path / "x.parquet")
    with pytest.raises(InputDataError, match="not found"):
        read_transitions(tmp_path / "nope.parquet")


@pytest.mark.slow
def test_joined_extra_columns_keep_the_first_files_order_in_every_process(tmp_path):
    """Their order followed a set's (PYTHONHASHSEED), so the bytes changed per process."""
    import subprocess
    import sys

    code = ("import numpy as np; from armrl.io.transitions import Transitions, "
            "concat_transitions\n"
            "def t(): return Transitions(episode=np.zeros(2, int), step=np.arange(2), "
            "s=np.zeros((2, 1)), a=np.zeros((2, 1)), s2=np.zeros((2, 1)), r=np.zeros(2), "
            "terminated=np.zeros(2, bool), truncated=np.zeros(2, bool), state_names=('x',), "
            "action_names=('f',), extra={k: np.zeros(2) for k in "
            "('subject', 'goal', 'resistance', 'trial', 't')})\n"
            "print(list(concat_transitions([t(), t()]).extra))")
    orders = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, "PYTHONHASHSEED": str(seed)},
                             check=True).stdout for seed in range(6)}
    assert orders == {"['subject', 'goal', 'resistance', 'trial', 't']\n"}


def test_the_reward_source_round_trips_and_is_absent_unless_set(tmp_path):
    from armrl.io.transitions import REWARD_SOURCE

    write_transitions(tmp_path / "a.parquet", make())
    assert read_transitions(tmp_path / "a.parquet").reward_source == ""
    assert REWARD_SOURCE.encode() not in pq.read_schema(tmp_path / "a.parquet").metadata
    tr = make()
    tr.reward_source = "environment"
    write_transitions(tmp_path / "b.parquet", tr)
    assert read_transitions(tmp_path / "b.parquet").reward_source == "environment"
    table = pq.read_table(tmp_path / "b.parquet")
    meta = {**table.schema.metadata, REWARD_SOURCE.encode(): b"made up"}
    pq.write_table(table.replace_schema_metadata(meta), tmp_path / "c.parquet")
    with pytest.raises(InputDataError, match=r"c\.parquet: metadata 'armrl\.reward_source'"):
        read_transitions(tmp_path / "c.parquet")
