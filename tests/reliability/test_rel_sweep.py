"""What bench/hostile.py found: a zero-row or unknown-domain transitions file given to
``fqi``, ``models add``, ``models match`` or ``irl`` is one line naming the file (it
named none, or was a traceback); ``show`` describes a zero-row file instead of failing;
``report`` writes nothing where it finds no run; a manifest whose ``artifacts`` is a
file is one line."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest
import yaml

from tests.reliability.helpers import assert_refused, invoke, tree_digest


@pytest.fixture
def files(tmp_path, random_parquet):
    zero = tmp_path / "zero.parquet"
    pq.write_table(pq.read_table(random_parquet).slice(0, 0), zero)
    table = pq.read_table(random_parquet)
    unknown = tmp_path / "unknown.parquet"
    meta = {**table.schema.metadata, b"armrl.domain": b"nosuch"}
    pq.write_table(table.replace_schema_metadata(meta), unknown)
    lib = tmp_path / "lib"
    assert invoke("models", "add", lib, "--samples", random_parquet,
                  "--max-depth", 1).exit_code == 0
    return {"arm": random_parquet, "zero": zero, "unknown": unknown, "lib": lib,
            "out": tmp_path / "out"}


COMMANDS = {
    "fqi": ["fqi", "--samples", "{bad}", "--n-fqi", "1", "-o", "{out}"],
    "models add": ["models", "add", "{out}", "--samples", "{bad}"],
    "models match": ["models", "match", "{lib}", "--samples", "{bad}"],
    "irl": ["irl", "--expert", "{bad}", "--random", "{arm}", "-o", "{out}"],
}
CASES = [(cmd, bad, "0 expert transition" if (cmd, bad) == ("irl", "zero") else culprit)
         for cmd in COMMANDS for bad, culprit in (("zero", "0 rows"), ("unknown", "'nosuch'"))]


@pytest.mark.parametrize(("command", "bad", "culprit"), CASES,
                         ids=[f"{c}-{b}" for c, b, _ in CASES])
def test_bad_transitions_are_named(tmp_path, files, command, bad, culprit):
    before = tree_digest(tmp_path)
    args = [a.format(**files, bad=files[bad]) for a in COMMANDS[command]]
    assert_refused(invoke(*args), f"{bad}.parquet", culprit)
    assert tree_digest(tmp_path) == before and not files["out"].exists()


def test_show_describes_a_zero_row_file(files):
    result = invoke("show", files["zero"])
    assert result.exit_code == 0, result.output
    assert "0 transitions" in result.output and "arm" in result.output


def test_report_on_a_folder_that_is_no_run_writes_nothing(tmp_path):
    """It made RUN_DIR/report (and a missing RUN_DIR) before finding nothing to draw."""
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_text("mine\n")
    before = tree_digest(tmp_path)
    assert_refused(invoke("report", user), "user", "no learning stage outputs")
    assert_refused(invoke("report", tmp_path / "none"), "none", "not found")
    assert tree_digest(tmp_path) == before and sorted(p.name for p in tmp_path.iterdir()) == [
        "user"] and [p.name for p in user.iterdir()] == ["notes.txt"]


def test_a_manifest_whose_artifacts_is_a_file_is_one_line(tmp_path):
    """It was a traceback (FileExistsError) creating the run's lock folder."""
    (tmp_path / "f.txt").write_text("x\n")
    m = tmp_path / "m.yaml"
    m.write_text(yaml.safe_dump({
        "run": "demo", "seed": 0, "domain": "arm", "artifacts": "f.txt",
        "tasks": [{"name": "t0", "params": {"resistance": 3.0, "goal": 0.0792}}],
        "stages": [{"name": "random", "uses": "sample", "params": {"n": 50}}]}))
    before = tree_digest(tmp_path)
    assert_refused(invoke("run", m), "f.txt", "needs a folder")
    assert tree_digest(tmp_path) == before
