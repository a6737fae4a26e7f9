"""Raw haptic log folders (docs/design.md §3.2): round trips, each kind of bad input."""

import numpy as np
import pytest

from armrl.errors import InputDataError
from armrl.io.rawlogs import (
    INDEX_NAME,
    LogChecks,
    TrialData,
    TrialEntry,
    read_index,
    read_raw_logs,
    read_trial,
    write_index,
    write_trial,
)


def make_data(n=200, with_q=False, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    dq = rng.uniform(-1.0, 1.0, (n, 3))
    button = (t >= t[n // 2]).astype(np.int8)
    q = rng.uniform(-0.5, 0.5, (n, 3)) if with_q else None
    return TrialData(t, dq, button, q)


def make_folder(folder, n_trials=2, suffix=".csv"):
    entries = []
    for i in range(n_trials):
        name = f"trial{i}{suffix}"
        write_trial(folder / name, make_data(seed=i))
        entries.append(TrialEntry(name, "s01", 0.5 * i, 0.0528, i + 1))
    write_index(folder, entries)
    return entries


def rewrite_csv(path, edit):
    """Apply ``edit(lines)`` to a CSV file's lines (header is lines[0])."""
    lines = path.read_text().splitlines()
    edit(lines)
    path.write_text("\n".join(lines) + "\n")


def set_cell(path, row, column, value):
    def edit(lines):
        header = [h.strip('"') for h in lines[0].split(",")]
        cells = lines[row + 1].split(",")
        cells[header.index(column)] = value
        lines[row + 1] = ",".join(cells)
    rewrite_csv(path, edit)


def error_of(call):
    with pytest.raises(InputDataError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message  # one line
    assert info.value.exit_code == 2
    return message


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("with_q", [False, True])
def test_trial_round_trip(tmp_path, suffix, with_q):
    data = make_data(with_q=with_q)
    write_trial(tmp_path / f"a{suffix}", data)
    got = read_trial(tmp_path, TrialEntry(f"a{suffix}", "s", 0.0, 0.05, 1)).data
    np.testing.assert_array_equal(got.t, data.t)
    np.testing.assert_array_equal(got.dq, data.dq)  # CSV floats are written exactly
    np.testing.assert_array_equal(got.button, data.button)
    if with_q:
        np.testing.assert_array_equal(got.q, data.q)
    else:
        assert got.q is None


def test_folder_round_trip_keeps_index_values_and_order(tmp_path):
    entries = make_folder(tmp_path, 3)
    logs = read_raw_logs(tmp_path)
    assert [t.entry.file for t in logs.trials] == [e.file for e in entries]
    assert [(t.entry.subject, t.entry.resistance, t.entry.goal, t.entry.trial, t.entry.row)
            for t in logs.trials] == [("s01", 0.0, 0.0528, 1, 0), ("s01", 0.5, 0.0528, 2, 1),
                                      ("s01", 1.0, 0.0528, 3, 2)]
    assert logs.skipped == []


def test_extra_index_columns_and_other_files_are_ignored(tmp_path):
    make_folder(tmp_path, 1)
    rewrite_csv(tmp_path / INDEX_NAME, lambda lines: [
        lines.__setitem__(0, lines[0] + ",note"), lines.__setitem__(1, lines[1] + ",ok")])
    (tmp_path / "notes.txt").write_text("hello")
    assert len(read_raw_logs(tmp_path).trials) == 1


# -- bad input: one test each ---------------------------------------------------------------

def test_missing_column(tmp_path):
    make_folder(tmp_path, 1)
    path = tmp_path / "trial0.csv"
    rewrite_csv(path, lambda lines: lines.__setitem__(
        slice(None), [",".join(c for j, c in enumerate(line.split(",")) if j != 2)
                      for line in lines]))
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert "trial0.csv" in msg and "header" in msg and "'dq2'" in msg and "missing column" in msg


def test_nan_value(tmp_path):
    make_folder(tmp_path, 1)
    set_cell(tmp_path / "trial0.csv", 17, "dq3", "nan")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert "trial0.csv: row 17 (line 19), column 'dq3': missing or NaN value" in msg


def test_inf_value(tmp_path):
    make_folder(tmp_path, 1)
    set_cell(tmp_path / "trial0.csv", 5, "dq1", "-inf")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert "trial0.csv: row 5 (line 7), column 'dq1': non-finite value -inf" in msg


def test_text_in_a_number_column(tmp_path):
    make_folder(tmp_path, 1)
    set_cell(tmp_path / "trial0.csv", 9, "dq2", "fast")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert "row 9 (line 11), column 'dq2': 'fast' is not a number" in msg


def test_non_monotonic_time(tmp_path):
    make_folder(tmp_path, 1)
    set_cell(tmp_path / "trial0.csv", 40, "t", "0.038")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert "row 40 (line 42), column 't': time not increasing" in msg


def test_irregular_time(tmp_path):
    data = make_data()
    data.t[60:] += 0.001  # one sample missing
    write_trial(tmp_path / "trial0.parquet", data)
    write_index(tmp_path, [TrialEntry("trial0.parquet", "s01", 0.0, 0.05, 1)])
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert ("trial0.parquet: row 60, column 't': irregular time step 0.002 s, "
            "expected 0.001 s") in msg


def test_time_regularity_follows_the_sample_rate(tmp_path):
    make_folder(tmp_path, 1)
    msg = error_of(lambda: read_raw_logs(tmp_path, checks=LogChecks(sample_rate=500.0)))
    assert "row 1 (line 3), column 't'" in msg and "500 Hz" in msg


def test_index_row_naming_a_missing_file(tmp_path):
    make_folder(tmp_path, 2)
    (tmp_path / "trial1.csv").unlink()
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert f"{INDEX_NAME}: row 1 (line 3), column 'file': 'trial1.csv' not found" in msg


def test_resistance_not_a_number(tmp_path):
    make_folder(tmp_path, 2)
    set_cell(tmp_path / INDEX_NAME, 0, "resistance", "high")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert (f"{INDEX_NAME}: row 0 (line 2), column 'resistance': 'high' is not a finite "
            "number") in msg


def test_goal_not_a_number(tmp_path):
    make_folder(tmp_path, 2)
    set_cell(tmp_path / INDEX_NAME, 1, "goal", "")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert f"{INDEX_NAME}: row 1 (line 3), column 'goal': '' is not a finite number" in msg


def test_joint_velocities_in_degrees(tmp_path):
    data = make_data()
    data.dq[:] = np.degrees(data.dq)
    write_trial(tmp_path / "deg.csv", data)
    write_index(tmp_path, [TrialEntry("deg.csv", "s01", 0.0, 0.05, 1)])
    msg = error_of(lambda: read_raw_logs(tmp_path))
    row = int(np.argmax(np.abs(data.dq[:, 0])))
    assert f"deg.csv: row {row} (line {row + 2}), column 'dq1'" in msg and "degrees" in msg


def test_joint_angles_in_degrees(tmp_path):
    data = make_data(with_q=True)
    data.q[:] = np.degrees(data.q) + 10.0
    write_trial(tmp_path / "deg.csv", data)
    write_index(tmp_path, [TrialEntry("deg.csv", "s01", 0.0, 0.05, 1)])
    assert "column 'q1'" in error_of(lambda: read_raw_logs(tmp_path))


def test_empty_folder(tmp_path):
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert str(tmp_path / INDEX_NAME) in msg and "empty folder" in msg


def test_missing_folder(tmp_path):
    assert "not found" in error_of(lambda: read_raw_logs(tmp_path / "nope"))


def test_index_without_rows(tmp_path):
    write_index(tmp_path, [])
    assert "lists no trial" in error_of(lambda: read_raw_logs(tmp_path))


def test_index_missing_a_column(tmp_path):
    make_folder(tmp_path, 1)
    (tmp_path / INDEX_NAME).write_text("file,subject,resistance,trial\ntrial0.csv,s01,0,1\n")
    msg = error_of(lambda: read_raw_logs(tmp_path))
    assert f"{INDEX_NAME}: header (line 1), column 'goal': missing column" in msg


def test_trial_file_without_rows(tmp_path):
    make_folder(tmp_path, 1)
    rewrite_csv(tmp_path / "trial0.csv", lambda lines: lines.__delitem__(slice(1, None)))
    assert "trial0.csv: no data rows" in error_of(lambda: read_raw_logs(tmp_path))


def test_button_value_other_than_0_or_1(tmp_path):
    make_folder(tmp_path, 1)
    set_cell(tmp_path / "trial0.csv", 3, "button", "2")
    assert "row 3 (line 5), column 'button': value 2" in error_of(lambda: read_raw_logs(tmp_path))


def test_file_listed_twice(tmp_path):
    make_folder(tmp_path, 1)
    rewrite_csv(tmp_path / INDEX_NAME, lambda lines: lines.append(lines[1]))
    assert "already listed in row 0" in error_of(lambda: read_raw_logs(tmp_path))


def test_unreadable_parquet(tmp_path):
    (tmp_path / "bad.parquet").write_bytes(b"not parquet")
    write_index(tmp_path, [TrialEntry("bad.parquet", "s01", 0.0, 0.05, 1)])
    assert "not a readable Parquet file" in error_of(lambda: read_raw_logs(tmp_path))


# -- on_error="skip" ------------------------------------------------------------------------

def test_skip_keeps_good_trials_and_lists_each_bad_one_with_its_reason(tmp_path):
    make_folder(tmp_path, 4)
    set_cell(tmp_path / "trial1.csv", 2, "dq1", "nan")
    (tmp_path / "trial3.csv").unlink()
    logs = read_raw_logs(tmp_path, on_error="skip")
    assert [t.entry.file for t in logs.trials] == ["trial0.csv", "trial2.csv"]
    assert sorted(s.file for s in logs.skipped) == ["trial1.csv", "trial3.csv"]
    reasons = {s.file: s.reason for s in logs.skipped}
    assert "column 'dq1': missing or NaN value" in reasons["trial1.csv"]
    assert "'trial3.csv' not found" in reasons["trial3.csv"]


def test_skip_still_fails_on_a_broken_folder(tmp_path):
    error_of(lambda: read_raw_logs(tmp_path, on_error="skip"))


def test_read_index_skips_bad_rows(tmp_path):
    make_folder(tmp_path, 2)
    set_cell(tmp_path / INDEX_NAME, 0, "trial", "first")
    entries, skipped = read_index(tmp_path, on_error="skip")
    assert [e.file for e in entries] == ["trial1.csv"]
    assert "column 'trial': 'first' is not an integer" in skipped[0].reason
