"""Item 3: one run of a run folder at a time (refused naming the holder, or ``--wait``),
concurrent ``models add`` on one library serialise, the library swap survives a kill at
every step, and a command's folder of outputs is written whole."""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from armrl.io.atomic import OLD_MARK, TMP_MARK
from armrl.io.lockfile import hold_lock, lock_beside
from armrl.models import library_lock, open_library
from tests.reliability.helpers import assert_refused, invoke, tree_digest

KILLER = Path(__file__).with_name("killer.py")
ARM = ("--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792")
TINY = ("--learners", 2, "--cycles", 2, "--eval-episodes", 1, "--final-episodes", 2)


def manifest(folder: Path, n: int = 300, tasks: int = 1) -> Path:
    doc = {"run": "demo", "seed": 0, "domain": "arm", "artifacts": "artifacts",
           "tasks": [{"name": f"t{i}", "params": {"resistance": 0.5 * i, "goal": 0.0792}}
                     for i in range(tasks)],
           "stages": [{"name": "random", "uses": "sample",
                       "params": {"n": n, "episode_steps": 10}}]}
    path = folder / "m.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def armrl(*args: object) -> list[str]:
    return [sys.executable, "-m", "armrl", *map(str, args)]


def names(lib: Path) -> list[str]:
    return [e.name for e in open_library(lib).entries["transition"]]


# -- one run at a time -----------------------------------------------------------------
def test_a_run_while_another_holds_the_run_folder_is_refused_naming_the_holder(tmp_path):
    m = manifest(tmp_path)
    run_dir = tmp_path / "artifacts" / "demo"
    with hold_lock(lock_beside(run_dir), "the test"):
        line = assert_refused(invoke("run", m), str(m), "run 'demo'", f"pid {os.getpid()}",
                              socket.gethostname(), " UTC", "--wait", code=3)
    assert "in use by" in line
    assert not run_dir.exists()  # nothing written, nothing cleaned


def test_run_wait_waits_for_the_holder_then_runs(tmp_path):
    m = manifest(tmp_path)
    run_dir = tmp_path / "artifacts" / "demo"
    held, release = threading.Event(), threading.Event()

    def holder():
        with hold_lock(lock_beside(run_dir), "the test"):
            held.set()
            release.wait(10)

    thread = threading.Thread(target=holder)
    thread.start()
    held.wait(10)
    threading.Timer(1.0, release.set).start()
    start = time.monotonic()
    result = invoke("run", "--wait", m)
    thread.join()
    assert result.exit_code == 0, result.output
    assert time.monotonic() - start >= 0.9  # it did wait for the holder
    assert (run_dir / "t0/random/stage.json").is_file()
    assert not lock_beside(run_dir).exists()  # released and removed


def test_a_lock_left_by_a_dead_holder_is_taken_over(tmp_path):
    m = manifest(tmp_path)
    run_dir = tmp_path / "artifacts" / "demo"
    lock = lock_beside(run_dir)
    hold = ("import sys, time\nfrom armrl.io.lockfile import hold_lock\n"
            "with hold_lock(sys.argv[1], 'x'):\n    print('held', flush=True)\n"
            "    time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", hold, str(lock)], stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline() == "held\n"
    assert json.loads(lock.read_text())["pid"] == proc.pid
    os.kill(proc.pid, signal.SIGKILL)  # the kernel drops its flock; its file stays
    proc.wait()
    assert lock.exists()
    result = invoke("run", m)
    assert result.exit_code == 0, result.output
    assert not lock.exists()


@pytest.mark.slow
def test_two_armrl_runs_of_one_manifest(tmp_path):
    m = manifest(tmp_path, n=200_000, tasks=3)
    lock = lock_beside(tmp_path / "artifacts" / "demo")
    first = subprocess.Popen(armrl("run", "-q", m))
    deadline = time.monotonic() + 30
    while not lock.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = subprocess.run(armrl("run", "-q", m), capture_output=True, text=True)
    assert first.poll() is None, "the first run ended before the second started"
    assert second.returncode == 3
    assert second.stderr.strip().splitlines() == [second.stderr.strip()]
    assert f"in use by pid {first.pid} on {socket.gethostname()}" in second.stderr
    assert first.wait() == 0  # the refused run deleted nothing of the first's
    # with --wait, the second runs after the first (and finds everything up to date)
    first = subprocess.Popen(armrl("run", "-q", "--force", m))
    while not lock.exists() and first.poll() is None:
        time.sleep(0.05)
    waiting = subprocess.run(armrl("run", "--wait", m), capture_output=True, text=True)
    assert first.wait() == 0 and waiting.returncode == 0, waiting.stderr
    assert "0 run, 3 up to date" in waiting.stdout


# -- one library update at a time ------------------------------------------------------
@pytest.mark.slow
def test_concurrent_models_add_on_one_library_serialise(tmp_path, random_parquet):
    lib = tmp_path / "lib"
    with library_lock(lib):  # both start while the library is busy
        procs = [subprocess.Popen(armrl("models", "add", lib, "--samples", random_parquet,
                                        "--name", name, "--max-depth", 2),
                                  stderr=subprocess.PIPE, text=True)
                 for name in ("a", "b")]
        time.sleep(3)
        assert [p.poll() for p in procs] == [None, None]  # they wait for the lock
    assert [p.wait() for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    assert sorted(names(lib)) == ["a", "b"]  # neither add lost the other's model
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".armrl-")] == []


def test_a_kill_between_the_two_renames_leaves_the_old_library_found(tmp_path,
                                                                    random_parquet):
    lib = tmp_path / "lib"
    assert invoke("models", "add", lib, "--samples", random_parquet, "--name", "a",
                  "--max-depth", 2).exit_code == 0
    before = tree_digest(lib)
    # what a kill after "rename lib aside" and before "rename the new one in" leaves
    os.replace(lib, tmp_path / (OLD_MARK + "lib"))
    (tmp_path / (TMP_MARK + "lib.x1")).mkdir()
    assert names(lib) == ["a"] and tree_digest(lib) == before  # a reader finds it
    result = invoke("models", "add", lib, "--samples", random_parquet, "--name", "b",
                    "--max-depth", 2)
    assert result.exit_code == 0, result.output
    assert names(lib) == ["a", "b"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib", "random.parquet"]


def shown(output: str) -> list[str]:
    """The transition models ``armrl models show`` lists."""
    out = []
    for line in output.split("transition list:", 1)[1].splitlines()[1:]:
        if not line.startswith("    "):
            return out
        out.append(line.split(":")[0].strip())
    return out


@pytest.mark.slow
def test_a_kill_at_every_step_of_models_add_leaves_the_old_or_the_new_library(
        tmp_path, random_parquet):
    pristine, lib = tmp_path / "pristine", tmp_path / "work" / "lib"
    assert invoke("models", "add", pristine, "--samples", random_parquet, "--name", "a",
                  "--max-depth", 2).exit_code == 0

    def add(name: str) -> list[str]:
        return ["models", "add", str(lib), "--samples", str(random_parquet), "--name", name,
                "--max-depth", "2"]

    show = ["models", "show", str(lib)]
    done = subprocess.run([sys.executable, str(KILLER), str(pristine), str(lib),
                           json.dumps(add("b")), json.dumps([show, add("c"), show])],
                          capture_output=True, text=True, check=True,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1",
                               "OMP_NUM_THREADS": "1"})
    rows = [json.loads(line) for line in done.stdout.splitlines()]
    assert rows[-1]["code"] == 0 and len(rows) > 20  # every step was a kill point
    outcomes = []
    for row in rows[:-1]:
        assert row["code"] == -signal.SIGKILL, row
        (found_code, found), (add_code, added), (_, after) = row["followers"]
        assert found_code == 0, row  # the next command finds a library ...
        assert shown(found) in (["a"], ["a", "b"]), row  # ... the old one or the new
        assert add_code == 0 and shown(after) == [*shown(found), "c"], row
        assert row["entries"] == ["lib"], row  # nothing of the killed add is left
        outcomes.append(shown(found))
    assert ["a"] in outcomes and ["a", "b"] in outcomes


# -- a command's folder of outputs, whole -------------------------------------------------
@pytest.mark.parametrize("command", ["learn", "fqi"])
def test_a_failure_part_way_leaves_the_old_output_folder_whole(tmp_path, random_parquet,
                                                               monkeypatch, command):
    out = tmp_path / "out"
    args = {"learn": ["learn", *ARM, *TINY, "-o", out],
            "fqi": ["fqi", "--samples", random_parquet, "--n-init", 1, "--n-fqi", 1,
                    "-o", out]}[command]
    assert invoke(*args).exit_code == 0
    before = tree_digest(out)
    import armrl.rl.policies as policies

    real, calls = policies.save_artifact, []

    def disk_fills(path, *a, **kw):  # the first file of the run is written, then no space
        calls.append(path)
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, *a, **kw)

    monkeypatch.setattr(policies, "save_artifact", disk_fills)
    assert_refused(invoke(*args, "--seed", 1), "no space left on the device")
    assert len(calls) == 2
    assert tree_digest(out) == before  # the old run's files, none of the new one's
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "random.parquet"]


def test_a_second_learn_into_its_folder_replaces_it_whole(tmp_path):
    out = tmp_path / "learn"
    assert invoke("learn", *ARM, *TINY, "-o", out).exit_code == 0
    (out / "curve.parquet").unlink()
    stray = out / "old_extra.parquet"  # armrl's folder: replaced whole, this goes too
    stray.write_text("x")
    assert invoke("learn", *ARM, *TINY, "-o", out, "--seed", 1).exit_code == 0
    assert (out / "curve.parquet").is_file() and not stray.exists()
