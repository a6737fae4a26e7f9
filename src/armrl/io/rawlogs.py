"""Raw haptic logs (docs/design.md §3.2): a folder of trial files and a ``trials.csv`` index.

Layout::

    RAW/
      trials.csv            file, subject, resistance, goal, trial (more columns ignored)
      s01_k0.5_g0.0528_t01.csv
      ...

A collection of reaches to goal points (the ``reach`` task) adds the goal's other
coordinates as index columns ``goal_y`` (the plane) and ``goal_z`` (space); ``goal``
is then the point's x.  Every row of such an index gives them.

Each trial file (CSV or Parquet, by its suffix) has columns ``t`` (s),
``dq1, dq2, dq3`` (joint angular velocities, rad/s) and ``button`` (0/1; 1
from the sample where the subject signalled the end), sampled at 1 kHz, and
optionally ``q1, q2, q3`` (joint angles, rad).  Other files in the folder
(ground truth, notes) are ignored.

The reader checks everything once and refuses bad input with an
InputDataError whose one-line message names the file, the row (0-based data
row; for CSV also the line number) and the column.  A trial file must resolve
inside the folder: an absolute name, a ``..`` part or a symlink leading out of
it is refused before anything is read (docs/security.md), so no file outside
the folder is opened and no message quotes one.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armrl.errors import InputDataError
from armrl.io.atomic import atomic_path
from armrl.io.tables import read_parquet
from armrl.lazy import Deferred

# imported on first use (docs/design.md §14, "Start-up")
pa = Deferred("pyarrow")
pq = Deferred("pyarrow.parquet")
pacsv = Deferred("pyarrow.csv")

INDEX_NAME = "trials.csv"
INDEX_COLUMNS = ("file", "subject", "resistance", "goal", "trial")
GOAL_AXIS_COLUMNS = ("goal_y", "goal_z")  # a goal point's other coordinates, when given
VELOCITY_COLUMNS = ("dq1", "dq2", "dq3")
ANGLE_COLUMNS = ("q1", "q2", "q3")
TRIAL_COLUMNS = ("t", *VELOCITY_COLUMNS, "button")
SUFFIXES = (".csv", ".parquet")


@dataclass(frozen=True)
class TrialEntry:
    """One row of ``trials.csv``.

    Attributes
    ----------
    file : trial file name, relative to the folder.
    subject : subject id (text); resistance : k (N s/m); goal : m from home (a goal
    point's x); trial : trial number; row : 0-based data row in the index (-1 if
    unknown); goal_yz : a goal point's y (and z), m; empty for the 1-D task.
    """

    file: str
    subject: str
    resistance: float
    goal: float
    trial: int
    row: int = -1
    goal_yz: tuple[float, ...] = ()

    @property
    def goal_point(self) -> tuple[float, ...]:
        """The goal's coordinates, x first: one for the 1-D task, 2 or 3 for a point."""
        return (self.goal, *self.goal_yz)


@dataclass
class TrialData:
    """The contents of one trial file.

    Attributes
    ----------
    t : (n,) time (s); dq : (n, 3) joint angular velocities (rad/s);
    button : (n,) int8 0/1; q : (n, 3) joint angles (rad) or None.
    """

    t: np.ndarray
    dq: np.ndarray
    button: np.ndarray
    q: np.ndarray | None = None


@dataclass
class RawTrial:
    """A validated trial: its index entry, where it was read from, and its data."""

    entry: TrialEntry
    path: Path
    data: TrialData


@dataclass(frozen=True)
class SkippedTrial:
    """A trial left out under ``on_error="skip"``, and why (the error message)."""

    file: str
    reason: str


@dataclass(frozen=True)
class LogChecks:
    """What a valid trial file looks like.

    Attributes
    ----------
    sample_rate : expected sampling rate of ``t`` (Hz).
    t_tolerance : largest deviation of a time step from ``1/sample_rate``, as a
        fraction of it.
    max_joint_speed : largest plausible |dq| (rad/s); larger values are
        taken for degrees.
    max_joint_angle : largest plausible |q| (rad).
    goal_range : where a trial's goal may lie (m from home; ``preprocess``: the arm's
        workspace); a goal outside is a bad index row.
    side_range : where a goal point's y and z may lie (m; ``preprocess``: the
        reaching workspace).
    """

    sample_rate: float = 1000.0
    t_tolerance: float = 0.1
    max_joint_speed: float = 10.0
    max_joint_angle: float = float(np.pi)
    goal_range: tuple[float, float] = (-float(np.inf), float(np.inf))
    side_range: tuple[float, float] = (-float(np.inf), float(np.inf))


@dataclass
class RawLogs:
    """A read folder: the good trials in index order, and the skipped ones."""

    folder: Path
    trials: list[RawTrial] = field(default_factory=list)
    skipped: list[SkippedTrial] = field(default_factory=list)


# -- writing ------------------------------------------------------------------------------

def write_trial(path: str | os.PathLike, data: TrialData) -> None:
    """Write one trial file (CSV or Parquet by ``path``'s suffix) atomically."""
    path = Path(path)
    columns = {"t": pa.array(data.t, pa.float64())}
    columns.update({c: pa.array(data.dq[:, j], pa.float64())
                    for j, c in enumerate(VELOCITY_COLUMNS)})
    columns["button"] = pa.array(np.asarray(data.button, np.int8), pa.int8())
    if data.q is not None:
        columns.update({c: pa.array(data.q[:, j], pa.float64())
                        for j, c in enumerate(ANGLE_COLUMNS)})
    _write_table(path, pa.table(columns))


def write_index(folder: str | os.PathLike, entries: Sequence[TrialEntry]) -> Path:
    """Write ``trials.csv`` for ``entries`` into ``folder`` atomically; return its path.
    Entries of goal points (all of one dimension) add ``goal_y`` (and ``goal_z``)."""
    sides = {len(e.goal_yz) for e in entries}
    if len(sides) > 1:
        raise InputDataError(f"{folder}: the trials' goals have different numbers of "
                             "coordinates; write one folder per dimension")
    table = pa.table({
        "file": pa.array([e.file for e in entries], pa.string()),
        "subject": pa.array([e.subject for e in entries], pa.string()),
        "resistance": pa.array([e.resistance for e in entries], pa.float64()),
        "goal": pa.array([e.goal for e in entries], pa.float64()),
        "trial": pa.array([e.trial for e in entries], pa.int64()),
        **{col: pa.array([e.goal_yz[j] for e in entries], pa.float64())
           for j, col in enumerate(GOAL_AXIS_COLUMNS[:max(sides, default=0)])},
    })
    path = Path(folder) / INDEX_NAME
    _write_table(path, table)
    return path


def _write_table(path: Path, table: pa.Table) -> None:
    if path.suffix not in SUFFIXES:
        raise InputDataError(f"{path}: a trial file must end in .csv or .parquet")
    with atomic_path(path) as tmp:
        if path.suffix == ".csv":
            pacsv.write_csv(table, tmp)
        else:
            pq.write_table(table, tmp)


# -- reading ------------------------------------------------------------------------------

def read_raw_logs(folder: str | os.PathLike, on_error: str = "fail",
                  checks: LogChecks = LogChecks()) -> RawLogs:
    """Read and validate a raw log folder.

    Parameters
    ----------
    folder : the folder holding ``trials.csv``.
    on_error : ``"fail"``: raise on the first bad trial; ``"skip"``: leave
        bad trials out and list each in ``RawLogs.skipped`` with its reason.
    checks : what valid trial files look like.

    Returns
    -------
    RawLogs

    Raises
    ------
    InputDataError
        A missing or empty folder or index, or a bad index header, always; a
        bad index row or trial file under ``on_error="fail"``.
    """
    entries, skipped = read_index(folder, on_error, checks)
    logs = RawLogs(Path(folder), skipped=skipped)
    for entry in entries:
        try:
            logs.trials.append(read_trial(folder, entry, checks))
        except InputDataError as exc:
            if on_error == "fail":
                raise
            logs.skipped.append(SkippedTrial(entry.file, str(exc)))
    return logs


def read_index(folder: str | os.PathLike, on_error: str = "fail",
               checks: LogChecks = LogChecks()) -> tuple[list[TrialEntry], list[SkippedTrial]]:
    """The entries of ``folder/trials.csv``, checked; bad rows raise or are skipped."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputDataError(f"{folder}: raw log folder not found")
    path = folder / INDEX_NAME
    if not path.is_file():
        what = "empty folder" if not any(folder.iterdir()) else "no index"
        raise InputDataError(f"{path}: {what}: a raw log folder needs "
                             f"{INDEX_NAME} with columns {', '.join(INDEX_COLUMNS)}")
    table = _read_csv(path, {c: pa.string() for c in INDEX_COLUMNS + GOAL_AXIS_COLUMNS})
    _require(path, table, INDEX_COLUMNS, "the index lists no trial")
    sides = _goal_axis_columns(path, table)
    cols = {c: table.column(c).to_pylist() for c in INDEX_COLUMNS + sides}
    entries, skipped, seen = [], [], {}
    for row in range(table.num_rows):  # index rows: a few hundred at most
        try:
            entry = _index_entry(folder, path, row, {c: cols[c][row] for c in cols}, checks)
            if entry.file in seen:
                raise InputDataError(f"{_where(path, row, 'file')}: '{entry.file}' is already "
                                     f"listed in row {seen[entry.file]}")
            seen[entry.file] = row
            entries.append(entry)
        except InputDataError as exc:
            if on_error == "fail":
                raise
            skipped.append(SkippedTrial(str(cols["file"][row]), str(exc)))
    return entries, skipped


def _goal_axis_columns(path: Path, table: pa.Table) -> tuple[str, ...]:
    """The goal-point columns the index has: none, ``goal_y`` or both (z needs y)."""
    have = tuple(c for c in GOAL_AXIS_COLUMNS if c in table.column_names)
    if have == ("goal_z",):
        raise InputDataError(f"{_where(path, None, 'goal_y')}: missing column (a goal "
                             "point's goal_z needs its goal_y)")
    return have


def _index_entry(folder: Path, path: Path, row: int, values: dict, checks: LogChecks
                 ) -> TrialEntry:
    name = (values["file"] or "").strip()
    if not name:
        raise InputDataError(f"{_where(path, row, 'file')}: empty file name")
    if Path(name).suffix not in SUFFIXES:
        raise InputDataError(f"{_where(path, row, 'file')}: '{name}' is not a .csv or "
                             f".parquet file")
    if not trial_path(folder, name, _where(path, row, "file")).is_file():
        raise InputDataError(f"{_where(path, row, 'file')}: '{name}' not found in {folder}")
    numbers = {}
    sides = tuple(c for c in GOAL_AXIS_COLUMNS if c in values)
    for col in ("resistance", "goal", *sides):
        text = (values[col] or "").strip()
        try:
            numbers[col] = float(text)
        except ValueError:
            numbers[col] = float("nan")
        if not np.isfinite(numbers[col]):
            raise InputDataError(f"{_where(path, row, col)}: {text!r} is not a finite number")
    if numbers["resistance"] < 0:
        raise InputDataError(f"{_where(path, row, 'resistance')}: negative resistance "
                             f"{numbers['resistance']}")
    low, high = checks.goal_range
    if not low <= numbers["goal"] <= high:
        raise InputDataError(f"{_where(path, row, 'goal')}: goal {numbers['goal']:g} m lies "
                             f"outside [{low:g}, {high:g}] m (the task's workspace)")
    low, high = checks.side_range
    for col in sides:
        if not low <= numbers[col] <= high:
            raise InputDataError(f"{_where(path, row, col)}: {col} {numbers[col]:g} m lies "
                                 f"outside [{low:g}, {high:g}] m (the task's workspace)")
    try:
        trial = float((values["trial"] or "").strip())
    except ValueError:
        trial = float("nan")
    if not float(trial).is_integer():
        raise InputDataError(f"{_where(path, row, 'trial')}: {values['trial']!r} is not an "
                             f"integer")
    return TrialEntry(file=name, subject=(values["subject"] or "").strip(),
                      resistance=numbers["resistance"], goal=numbers["goal"], trial=int(trial),
                      row=row, goal_yz=tuple(numbers[c] for c in sides))


def read_trial(folder: str | os.PathLike, entry: TrialEntry,
               checks: LogChecks = LogChecks()) -> RawTrial:
    """Read and validate the trial file of ``entry`` (see the module docstring)."""
    path = trial_path(folder, entry.file,
                      _where(Path(folder) / INDEX_NAME, entry.row, "file") if entry.row >= 0
                      else f"{Path(folder) / INDEX_NAME}: file")
    table = _read_csv(path, {}) if path.suffix == ".csv" else _read_parquet(path)
    _require(path, table, TRIAL_COLUMNS, "no data rows")
    has_q = all(c in table.column_names for c in ANGLE_COLUMNS)
    names = TRIAL_COLUMNS + (ANGLE_COLUMNS if has_q else ())
    arrays = {c: _numbers(path, table, c) for c in names}
    t = arrays["t"]
    _check_time(path, t, checks)
    button = arrays["button"]
    bad = np.flatnonzero((button != 0) & (button != 1))
    if bad.size:
        raise InputDataError(f"{_where(path, bad[0], 'button')}: value {button[bad[0]]:g}, "
                             f"expected 0 or 1")
    _check_plausible(path, arrays, VELOCITY_COLUMNS, checks.max_joint_speed, "rad/s")
    if has_q:
        _check_plausible(path, arrays, ANGLE_COLUMNS, checks.max_joint_angle, "rad")
    data = TrialData(t=t, dq=np.column_stack([arrays[c] for c in VELOCITY_COLUMNS]),
                     button=button.astype(np.int8),
                     q=np.column_stack([arrays[c] for c in ANGLE_COLUMNS]) if has_q else None)
    return RawTrial(entry=entry, path=path, data=data)


def trial_path(folder: str | os.PathLike, name: str, where: str) -> Path:
    """``folder / name``, refused (InputDataError at ``where``) unless it stays inside
    ``folder``: ``name`` relative, without ``..``, and no symlink leading out."""
    folder = Path(folder)
    rel = Path(name)
    if rel.is_absolute() or ".." in rel.parts or rel.drive:
        raise InputDataError(f"{where}: '{name}' must be a path inside the log folder "
                             "(no absolute path, no '..')")
    path = folder / rel
    if not path.resolve().is_relative_to(folder.resolve()):
        raise InputDataError(f"{where}: '{name}' is a symlink leading out of the log folder "
                             f"{folder}; copy the file in instead")
    return path


def _require(path: Path, table: pa.Table, columns: tuple[str, ...], empty: str) -> None:
    """The table has every one of ``columns`` and at least one row."""
    for col in columns:
        if col not in table.column_names:
            raise InputDataError(f"{_where(path, None, col)}: missing column (needs "
                                 f"{', '.join(columns)})")
    if table.num_rows == 0:
        raise InputDataError(f"{path}: {empty}")


def _check_time(path: Path, t: np.ndarray, checks: LogChecks) -> None:
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        r = bad[0] + 1
        raise InputDataError(f"{_where(path, r, 't')}: time not increasing ({t[r]:g} s after "
                             f"{t[r - 1]:g} s)")
    period = 1.0 / checks.sample_rate
    bad = np.flatnonzero(np.abs(dt - period) > checks.t_tolerance * period)
    if bad.size:
        r = bad[0] + 1
        raise InputDataError(f"{_where(path, r, 't')}: irregular time step {dt[bad[0]]:g} s, "
                             f"expected {period:g} s ({checks.sample_rate:g} Hz)")


def _check_plausible(path: Path, arrays: dict, columns: tuple[str, ...], limit: float,
                     unit: str) -> None:
    for col in columns:
        values = np.abs(arrays[col])
        r = int(np.argmax(values))
        if values[r] > limit:
            raise InputDataError(f"{_where(path, r, col)}: |{col}| = {values[r]:g} exceeds the "
                                 f"plausible {limit:g} {unit}; are the values in degrees?")


def _numbers(path: Path, table: pa.Table, col: str) -> np.ndarray:
    column = table.column(col)
    kind = column.type
    if not (pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_null(kind)):
        for r, v in enumerate(column.to_pylist()):  # error path only: the first bad value
            try:
                float(v)
            except (TypeError, ValueError):
                raise InputDataError(f"{_where(path, r, col)}: {v!r} is not a number") from None
        column = pa.array([float(v) for v in column.to_pylist()], pa.float64())
    if column.null_count:
        r = int(np.flatnonzero(column.is_null().to_numpy(zero_copy_only=False))[0])
        raise InputDataError(f"{_where(path, r, col)}: missing or NaN value")
    values = column.to_numpy().astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise InputDataError(f"{_where(path, bad[0], col)}: non-finite value {values[bad[0]]}")
    return values


def _read_csv(path: Path, types: dict) -> pa.Table:
    if not path.is_file():
        raise InputDataError(f"{path}: file not found")
    try:
        return pacsv.read_csv(path, convert_options=pacsv.ConvertOptions(
            column_types=types, strings_can_be_null=False))
    except (pa.ArrowException, OSError) as exc:
        message = str(exc).splitlines()[0]
        if "Empty CSV file" in message:
            message = "empty file (no header)"
        raise InputDataError(f"{path}: not a readable CSV file "
                             f"({message})") from exc


def _read_parquet(path: Path) -> pa.Table:
    if not path.is_file():
        raise InputDataError(f"{path}: file not found")
    return read_parquet(path)


def _where(path: Path, row: int | None, col: str) -> str:
    """``file: row R (line L), column 'c'``; ``row None`` means the header."""
    if row is None:
        place = "header (line 1)" if path.suffix == ".csv" else "schema"
    else:
        place = f"row {row} (line {row + 2})" if path.suffix == ".csv" else f"row {row}"
    return f"{path}: {place}, column '{col}'"
