"""Item 4: armrl never touches what it did not write: an output that is an input of the
same command, a special file, a folder armrl did not create (no marker), a user's folder
at a stage path of a manifest."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
import yaml

from tests.reliability.helpers import assert_refused, invoke, tree_digest

ARM = ("--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792")
TINY = ("--learners", 2, "--cycles", 2, "--eval-episodes", 1, "--final-episodes", 2)


@pytest.fixture
def raw(tmp_path) -> Path:
    folder = tmp_path / "raw"
    result = invoke("synth-logs", "-o", folder, "--goals", "0.0792", "--resistances", "3.0",
                    "--trials", 2)
    assert result.exit_code == 0, result.output
    return folder


# -- an output that is an input of the same command -------------------------------------
@pytest.mark.parametrize("case", ["irl onto --expert", "irl onto --random",
                                  "irl onto a link to --expert", "fqi into --samples' folder",
                                  "learn into --reward's folder", "preprocess onto RAW"])
def test_an_output_that_is_an_input_of_the_command_is_refused(tmp_path, random_parquet, raw,
                                                              case):
    samples = random_parquet
    link = tmp_path / "alias.parquet"
    link.symlink_to(samples)
    inside = tmp_path / "runs" / "x.parquet"
    inside.parent.mkdir()
    inside.write_bytes(samples.read_bytes())
    irl = ("irl", "--expert", samples, "--random", samples, "--max-depth", 2)
    args, culprit, option = {
        "irl onto --expert": ([*irl, "-o", samples], samples, "--expert"),
        "irl onto --random": (["irl", "--expert", inside, "--random", samples, "-o", samples],
                              samples, "--random"),
        "irl onto a link to --expert": ([*irl, "-o", link], link, "--expert"),
        "fqi into --samples' folder": (["fqi", "--samples", inside, "-o", inside.parent],
                                       inside.parent, "--samples"),
        "learn into --reward's folder": (["learn", *ARM, *TINY, "--reward", inside, "-o",
                                          inside.parent], inside.parent, "--reward"),
        "preprocess onto RAW": (["preprocess", raw, "-o", raw], raw, "RAW"),
    }[case]
    before = tree_digest(tmp_path)
    assert_refused(invoke(*args), f"{culprit}: is (or holds)", f"the input {option}")
    assert tree_digest(tmp_path) == before
    assert link.is_symlink()


# -- a special file -----------------------------------------------------------------------
@pytest.mark.parametrize("command", ["sample", "irl"])
def test_a_fifo_as_output_is_refused(tmp_path, random_parquet, command):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    args = {"sample": ["sample", *ARM, "--n", 50, "-o", fifo],
            "irl": ["irl", "--expert", random_parquet, "--random", random_parquet, "-o",
                    fifo]}[command]
    assert_refused(invoke(*args), f"{fifo}: is a special file")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_device_as_output_is_refused():
    before = os.lstat("/dev/full")
    assert_refused(invoke("sample", *ARM, "--n", 50, "-o", "/dev/full"),
                   "/dev/full: is a special file")
    after = os.lstat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino


# -- a folder armrl did not create -------------------------------------------------------------
def commands(out: Path, samples: Path, raw: Path) -> dict[str, list]:
    return {"learn": ["learn", *ARM, *TINY, "-o", out],
            "fqi": ["fqi", "--samples", samples, "--n-init", 1, "--n-fqi", 1, "-o", out],
            "preprocess --split-by": ["preprocess", raw, "--split-by", "goal", "-o", out],
            "synth-logs": ["synth-logs", "-o", out, "--trials", 1]}


@pytest.mark.parametrize("command", ["learn", "fqi", "preprocess --split-by", "synth-logs"])
def test_a_folder_armrl_did_not_write_is_not_replaced(tmp_path, random_parquet, raw, command):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("months of work")
    before = tree_digest(mine)
    args = commands(mine, random_parquet, raw)[command]
    assert_refused(invoke(*args), f"{mine}: exists and is not")
    assert tree_digest(mine) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["mine", "random.parquet", "raw"])


@pytest.mark.parametrize("command", ["learn", "fqi", "preprocess --split-by"])
def test_a_folder_armrl_wrote_is_replaced_whole(tmp_path, random_parquet, raw, command):
    out = tmp_path / "out"
    args = commands(out, random_parquet, raw)[command]
    assert invoke(*args).exit_code == 0
    (out / "stale.parquet").write_text("a file of an older run")
    result = invoke(*args)
    assert result.exit_code == 0, result.output
    assert not (out / "stale.parquet").exists()


def test_run_never_replaces_a_users_folder_at_a_stage_path(tmp_path):
    """Refused before any stage runs: before, the independent stage ``learn`` ran and
    wrote its folder (and the run its run.json) before ``random`` refused."""
    doc = {"run": "demo", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": "t0", "params": {"resistance": 3.0, "goal": 0.0792}}],
           "stages": [{"name": "random", "uses": "sample", "params": {"n": 100}},
                      {"name": "learn", "uses": "learn",
                       "params": {"learners": 1, "cycles": 1, "eval_episodes": 1,
                                  "final_episodes": 1}}]}
    m = tmp_path / "m.yaml"
    m.write_text(yaml.safe_dump(doc))
    mine = tmp_path / "artifacts/demo/t0/random"
    mine.mkdir(parents=True)
    (mine / "notes.txt").write_text("mine")
    result = invoke("run", m)
    assert result.exit_code == 2
    errors = [line for line in result.stderr.splitlines() if str(mine) in line]
    assert len(errors) == 1 and "exists and is not a stage folder armrl wrote" in errors[0]
    assert "Traceback" not in result.output
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert not list(mine.parent.glob(".armrl-*"))
    assert sorted(p.name for p in (tmp_path / "artifacts").rglob("*")) == [
        "demo", "notes.txt", "random", "t0"]  # nothing of learn's, no run.json
    assert not (tmp_path / "m.lock").exists()


@pytest.mark.parametrize("forged", ["/etc/passwd", "../../../outside.txt"])
def test_status_never_opens_an_output_path_a_forged_record_names(tmp_path, forged,
                                                                monkeypatch):
    """Before, a stage.json output path of /etc/passwd made `armrl status` open and hash
    that file; now the record's paths must be the stage kind's own names, and a record
    that says otherwise makes the stage stale without opening anything."""
    import json

    import armrl.pipeline.store as store

    manifest = tmp_path / "m.yaml"
    manifest.write_text("run: r\nseed: 0\ndomain: arm\ntasks:\n  - name: t\nstages:\n"
                        "  - name: random\n    uses: sample\n    params: {n: 20}\n")
    assert invoke("run", manifest).exit_code == 0
    record_path = tmp_path / "artifacts/r/t/random/stage.json"
    record = json.loads(record_path.read_text())
    record["outputs"]["transitions"]["path"] = forged
    record_path.write_text(json.dumps(record))
    opened = []
    real = store.path_sha256
    monkeypatch.setattr(store, "path_sha256", lambda p: opened.append(str(p)) or real(p))
    result = invoke("status", manifest)
    assert result.exit_code == 0, result.output
    assert "not the stage's own 'transitions.parquet'" in result.output
    assert not any(forged.strip("./") in p for p in opened)
