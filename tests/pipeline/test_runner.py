import copy
import json

import pytest

from armrl.errors import ManifestError, ParameterError
from armrl.pipeline import run, status
from tests.pipeline.helpers import (
    QUICK,
    chain,
    output_hashes,
    run_then_change_near_random,
    write_manifest,
)


def test_second_run_executes_nothing_and_status_says_so(tmp_path):
    m = write_manifest(tmp_path, QUICK)
    first = run(m)
    assert first.ran == ["near/random", "far/random"] and first.exit_code == 0
    second = run(m)
    assert second.ran == [] and second.skipped == ["near/random", "far/random"]
    assert [s.state for s in status(m)] == ["up to date", "up to date"]


def test_changing_one_tasks_stage_parameter_reruns_only_that_stage(tmp_path, count_stage):
    doc = chain()
    m = write_manifest(tmp_path, doc)
    run(m)
    before = output_hashes(tmp_path / "artifacts" / "demo")
    doc["tasks"][1]["stages"] = {"count": {"scale": 2.0}}
    write_manifest(tmp_path, doc)
    rows = {s.node_id: s for s in status(m)}
    assert rows["far/count"].state == "stale"
    assert rows["far/count"].reasons == ["param scale: 1.0 -> 2.0"]
    assert {k for k, v in rows.items() if v.state != "up to date"} == {"far/count"}
    again = run(m)
    assert again.ran == ["far/count"]
    after = output_hashes(tmp_path / "artifacts" / "demo")
    assert {k for k in before if before[k] != after[k]} == {"far/count:count"}


def test_an_upstream_change_reruns_everything_downstream(tmp_path, count_stage):
    m = run_then_change_near_random(tmp_path)
    rows = {s.node_id: s for s in status(m)}
    assert rows["near/random"].reasons == ["param n: 400 -> 300"]
    assert rows["near/count"].reasons == ["upstream near/random is stale"]
    assert rows["far/count"].reasons == ["upstream near/count is stale"]  # via prev/
    assert rows["far/random"].state == "up to date"
    assert run(m).ran == ["near/random", "near/count", "far/count"]
    total = json.loads((tmp_path / "artifacts/demo/far/count/count.json").read_text())["total"]
    assert total == 300 + 400


def test_task_parameters_seed_and_outputs_are_part_of_the_key(tmp_path):
    doc = copy.deepcopy(QUICK)
    m = write_manifest(tmp_path, doc)
    run(m)
    doc["tasks"][0]["params"]["goal"] = 0.0726
    doc["seed"] = 1
    write_manifest(tmp_path, doc)
    rows = {s.node_id: s for s in status(m)}
    assert rows["near/random"].reasons == ["task param goal: 0.0528 -> 0.0726", "seed changed"]
    assert rows["far/random"].reasons == ["seed changed"]
    run(m)
    (tmp_path / "artifacts/demo/far/random/transitions.parquet").unlink()
    assert {s.node_id: s.reasons for s in status(m)}["far/random"] == [
        "output transitions (transitions.parquet) is missing"]
    (tmp_path / "artifacts/demo/near/random/transitions.parquet").write_bytes(b"tampered")
    assert run(m).ran == ["near/random", "far/random"]


def test_force_only_and_dry_run(tmp_path):
    m = write_manifest(tmp_path, QUICK)
    plan = run(m, dry_run=True)
    assert [p.node_id for p in plan.planned] == ["near/random", "far/random"]
    assert not (tmp_path / "artifacts").exists()
    run(m)
    assert run(m, force=True, only=["far/random"]).ran == ["far/random"]
    assert run(m, force=True, only=["random"]).ran == ["near/random", "far/random"]
    with pytest.raises(ParameterError, match="--only nothing"):
        run(m, only=["nothing"])


def test_only_refuses_a_stage_whose_upstream_never_ran(tmp_path, count_stage):
    m = write_manifest(tmp_path, chain())
    with pytest.raises(ManifestError, match="near/count reads from near/random, which has not"):
        run(m, only=["near/count"])


def test_lock_file_records_params_and_hashes(tmp_path):
    import yaml

    m = write_manifest(tmp_path, QUICK)
    report = run(m)
    lock = yaml.safe_load(report.lock_path.read_text())
    assert report.lock_path == tmp_path / "m.lock"
    entry = lock["stages"]["near/random"]
    assert entry["params"] == {"n": 400, "episode_steps": 10, "start": "auto"}
    assert entry["task_params"] == {"resistance": 0.0, "goal": 0.0528, "start": "random"}
    assert entry["outputs"]["transitions"]["path"] == \
        "artifacts/demo/near/random/transitions.parquet"
    assert entry["outputs"]["transitions"]["sha256"] == \
        output_hashes(tmp_path / "artifacts" / "demo")["near/random:transitions"]


def test_a_stage_that_fails_leaves_no_partial_artifact(tmp_path, monkeypatch):
    m = write_manifest(tmp_path, QUICK)

    import armrl.stages.sample as sample_mod

    real = sample_mod.write_transitions

    def crash_after_writing(path, tr):
        real(path, tr)
        raise RuntimeError("killed mid-stage")

    monkeypatch.setattr(sample_mod, "write_transitions", crash_after_writing)
    with pytest.raises(RuntimeError):
        run(m)
    monkeypatch.undo()
    task_dir = tmp_path / "artifacts/demo/near"
    assert not task_dir.exists() or list(task_dir.iterdir()) == []
    assert run(m).ran == ["near/random", "far/random"]


def test_a_user_error_in_a_stage_is_reported_and_blocks_downstream(tmp_path, count_stage):
    doc = chain()
    doc["stages"][0]["inputs"] = {"policy": "file:policy.joblib"}
    (tmp_path / "policy.joblib").write_bytes(b"not an artifact")
    m = write_manifest(tmp_path, doc)
    report = run(m)
    assert set(report.failed) == {"near/random", "far/random"}
    assert "sidecar" in report.failed["near/random"]
    assert report.blocked == ["near/count", "far/count"] and report.exit_code == 2


@pytest.mark.slow
def test_parallel_loky_equals_serial_byte_for_byte(tmp_path):
    serial = write_manifest(tmp_path, {**QUICK, "artifacts": "serial"}, "a.yaml")
    parallel = write_manifest(tmp_path, {**QUICK, "artifacts": "parallel"}, "b.yaml")
    run(serial)
    report = run(parallel, jobs=2)
    assert report.ran == ["near/random", "far/random"]
    assert output_hashes(tmp_path / "serial/demo") == output_hashes(tmp_path / "parallel/demo")


@pytest.mark.slow
def test_a_script_stopped_by_sigterm_leaves_no_worker_processes(tmp_path):
    """stop_workers_on_signals (bench scripts): the loky workers of a killed script die."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "pool.py"
    script.write_text(f"""
import os, time
from joblib import Parallel, delayed
from armrl.pipeline.workers import stop_workers_on_signals
stop_workers_on_signals()
def slow(i):
    open(os.path.join({str(tmp_path)!r}, f"pid{{os.getpid()}}"), "w").close()
    time.sleep(120)
Parallel(n_jobs=2)(delayed(slow)(i) for i in range(4))
""")
    proc = subprocess.Popen([sys.executable, str(script)])
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("pid*"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = [int(p.name[3:]) for p in tmp_path.glob("pid*")]
    assert len(workers) == 2
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM

    def alive(pid):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True

    deadline = time.monotonic() + 20
    while any(map(alive, workers)) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [pid for pid in workers if alive(pid)]
    for pid in left:  # (this test's own workers)
        os.kill(pid, signal.SIGKILL)
    assert left == []
