"""A run killed with SIGKILL at any moment, then run again, ends as an uninterrupted run."""

import copy
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from armrl.io.hashing import path_sha256
from tests.pipeline.helpers import QUICK, output_hashes, write_manifest


def _big(artifacts):
    doc = copy.deepcopy(QUICK)
    doc["artifacts"] = artifacts
    doc["tasks"] = [{"name": f"t{i}", "params": {"resistance": 0.5 * i, "goal": 0.0792}}
                    for i in range(4)]
    doc["stages"][0]["params"]["n"] = 200_000
    return doc


def _armrl(*args):
    return [sys.executable, "-m", "armrl", *args]


def _assert_no_corrupt_stage(run_dir):
    """Every stage folder that exists is complete: record present, outputs match it."""
    for stage_dir in run_dir.glob("*/*"):
        if stage_dir.name.startswith(".armrl-tmp-"):
            continue  # a leftover the next run deletes
        record = json.loads((stage_dir / "stage.json").read_text())
        for out in record["outputs"].values():
            assert path_sha256(stage_dir / out["path"]) == out["sha256"]


@pytest.mark.slow
def test_kill_9_at_several_moments_then_rerun_equals_an_uninterrupted_run(tmp_path):
    reference = write_manifest(tmp_path, _big("ref"), "ref.yaml")
    subprocess.run(_armrl("run", "-q", str(reference)), check=True)
    victim = write_manifest(tmp_path, _big("victim"), "victim.yaml")
    killed = []
    for delay in (0.3, 0.9, 1.5):
        proc = subprocess.Popen(_armrl("run", "-q", str(victim)))
        time.sleep(delay)
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
        killed.append(proc.wait() == -signal.SIGKILL)
        _assert_no_corrupt_stage(tmp_path / "victim" / "demo")
    assert any(killed), "no run was interrupted: the test would prove nothing"
    subprocess.run(_armrl("run", "-q", str(victim)), check=True)
    assert output_hashes(tmp_path / "victim/demo") == output_hashes(tmp_path / "ref/demo")
    assert len(output_hashes(tmp_path / "ref/demo")) == 4
    assert not [p for p in (tmp_path / "victim/demo").glob("*/.armrl-tmp-*")]
