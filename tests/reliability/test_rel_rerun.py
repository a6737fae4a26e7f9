"""Item 8: two uninterrupted runs of one manifest and seed give the same bytes in every
file, the lock included; only each stage's unhashed ``timings.json`` differs
(docs/design.md, "Rerun identity")."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from armrl.pipeline import run
from armrl.pipeline.store import TIMINGS

# the quickstart's stage kinds (configs/quickstart.yaml), small: two tasks so that the
# second task's learners match, solve and bias from the first task's library
SMALL = {
    "run": "small", "seed": 0, "domain": "arm", "artifacts": "../artifacts",
    "tasks": [{"name": "t1", "params": {"resistance": 3.0, "goal": 0.0792}},
              {"name": "t2", "params": {"resistance": 3.0, "goal": 0.0726}}],
    "stages": [
        {"name": "raw", "uses": "synth_logs", "params": {"trials": 3}},
        {"name": "demos", "uses": "preprocess", "inputs": {"raw": "raw.raw"}},
        {"name": "random", "uses": "sample", "params": {"n": 300, "episode_steps": 10}},
        {"name": "irl", "params": {"algorithm": "ct-csirl", "max_depth": 5},
         "inputs": {"expert": "demos.transitions", "random": "random.transitions"}},
        {"name": "learn", "params": {"learners": 2, "cycles": 4, "eval_episodes": 2},
         "inputs": {"reward": "irl.reward", "library": "prev/models.library",
                    "expert": "demos.transitions"}},
        {"name": "rollout", "uses": "sample", "params": {"n": 200},
         "inputs": {"policy": "learn.policy_best"}},
        {"name": "models", "params": {"max_depth": 3, "max_size": 10},
         "inputs": {"library": "prev/models.library", "samples": "random.transitions",
                    "more_samples": "rollout.transitions", "reward": "irl.reward",
                    "policy": "learn.policy_best", "expert": "demos.transitions"}},
    ],
}
# the cheap part (no library): raw logs, demonstrations, samples, a reward
CHEAP = {**SMALL, "tasks": SMALL["tasks"][:1], "stages": SMALL["stages"][:4]}


def project(root: Path, doc: dict) -> Path:
    """A project folder as the repository lays it out: ``configs/<run>.yaml`` with
    ``artifacts: ../artifacts``."""
    (root / "configs").mkdir(parents=True)
    manifest = root / "configs" / f"{doc['run']}.yaml"
    manifest.write_text(yaml.safe_dump(doc, sort_keys=False))
    return manifest


def files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def assert_same_bytes(a: Path, b: Path) -> int:
    """Every file under ``a`` and ``b`` is byte-identical but the timing logs, which exist
    once per stage folder; returns how many files were compared."""
    fa, fb = files(a), files(b)
    assert sorted(fa) == sorted(fb)
    timings = [k for k in fa if Path(k).name == TIMINGS]
    assert len(timings) == len(list(a.glob("artifacts/*/*/*/stage.json"))) > 0
    differ = [k for k in fa if k not in timings and fa[k] != fb[k]]
    assert differ == []
    return len(fa) - len(timings)


def test_a_record_names_its_inputs_relative_to_its_folder_and_holds_no_timing(tmp_path):
    run(project(tmp_path, CHEAP))
    record = json.loads((tmp_path / "artifacts/small/t1/irl/stage.json").read_text())
    assert record["inputs"]["expert"]["path"] == "../demos/transitions.parquet"
    assert "wall_time_s" not in record and "fit_time_s" not in record["summary"]
    assert set(json.loads((tmp_path / "artifacts/small/t1/irl" / TIMINGS).read_text())) == {
        "wall_s", "fit_s"}
    lock = yaml.safe_load((tmp_path / "configs/small.lock").read_text())
    assert lock["stages"]["t1/irl"]["inputs"]["expert"]["path"] == (
        "../artifacts/small/t1/demos/transitions.parquet")


def test_two_runs_of_the_cheap_stages_in_two_folders_give_the_same_bytes(tmp_path):
    for name in ("a", "b"):
        run(project(tmp_path / name, CHEAP))
    assert assert_same_bytes(tmp_path / "a", tmp_path / "b") > 10


@pytest.mark.slow
def test_two_runs_of_the_quickstart_kinds_in_two_processes_give_the_same_bytes(tmp_path):
    # separate processes (another hash seed each) run side by side, in two folders
    procs = [subprocess.Popen([sys.executable, "-m", "armrl", "run", "-q",
                               str(project(tmp_path / name, SMALL))])
             for name in ("a", "b")]
    assert [p.wait() for p in procs] == [0, 0]
    assert assert_same_bytes(tmp_path / "a", tmp_path / "b") > 60
    bias = pq.read_metadata(tmp_path / "a/artifacts/small/t2/learn/bias.parquet")
    assert bias.num_rows > 0  # the second task's learners did match the library


def test_a_no_op_rerun_rewrites_the_lock_with_the_same_bytes(tmp_path):
    """The lock is written with sorted keys: a fresh run (its records in the order they were
    made) and a no-op rerun (records read back from stage.json) write the same bytes;
    before, the rerun wrote another key order (issue 27, item 5)."""
    manifest = project(tmp_path, CHEAP)
    assert run(manifest).exit_code == 0
    lock = manifest.with_suffix(".lock")
    first = lock.read_bytes()
    lock.unlink()
    assert run(manifest).exit_code == 0  # nothing to do: the lock comes from the records
    assert lock.read_bytes() == first
