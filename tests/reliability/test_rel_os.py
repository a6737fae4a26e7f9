"""Item 6: the operating system's errors in one line naming the file: permission denied,
no space left, out of memory, a bad seed; an unwritable output refused before the
computation starts."""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from armrl.io.atomic import TMP_MARK
from tests.reliability.helpers import assert_refused, invoke

ARM = ("--env", "arm", "--param", "resistance=3.0", "--param", "goal=0.0792")
TINY = ("--learners", 2, "--cycles", 2, "--eval-episodes", 1, "--final-episodes", 2)


def commands(out: Path, samples: Path) -> dict[str, list]:
    """One command per kind of ``-o``: a file, a folder of outputs, a library folder."""
    return {"sample": ["sample", *ARM, "--n", 50, "-o", out / "x.parquet"],
            "learn": ["learn", *ARM, *TINY, "-o", out / "learn"],
            "fqi": ["fqi", "--samples", samples, "--n-init", 1, "--n-fqi", 1, "-o", out / "fqi"],
            "irl": ["irl", "--expert", samples, "--random", samples, "-o", out / "r.joblib"],
            "models add": ["models", "add", out / "lib", "--samples", samples]}


@pytest.mark.parametrize("command", ["sample", "learn", "fqi", "irl", "models add"])
def test_an_unwritable_output_is_refused_before_the_computation(tmp_path, random_parquet,
                                                                monkeypatch, command):
    locked = tmp_path / "locked"
    locked.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == locked
                        else real(p, mode, **kw))
    args = commands(locked, random_parquet)[command]
    # the message is check_writable's, called while the command's context is built: before
    # the stage runs (a write after the computation would fail with the errno message)
    assert_refused(invoke(*args), "permission denied", f"cannot write into {locked}")
    assert list(locked.iterdir()) == []


@pytest.mark.parametrize("command", ["sample", "learn", "irl"])
def test_an_output_below_a_file_is_refused_before_the_computation(tmp_path, random_parquet,
                                                                  command):
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    args = commands(blocker / "deeper", random_parquet)[command]
    assert_refused(invoke(*args), str(blocker), "is not a folder")
    assert blocker.read_text() == "not a folder"


@pytest.mark.parametrize(("code", "culprit"), [
    (errno.EACCES, "permission denied"),
    (errno.EROFS, "read-only file system"),
    (errno.ENOSPC, "no space left on the device"),
    (errno.EDQUOT, "disk quota exceeded"),
], ids=["eacces", "erofs", "enospc", "edquot"])
def test_os_errors_while_writing_are_one_line_naming_the_file(tmp_path, monkeypatch, code,
                                                              culprit):
    import pyarrow.parquet as pq

    def failing(*args, **kwargs):
        raise OSError(code, os.strerror(code))  # as pyarrow raises it: no file name

    monkeypatch.setattr(pq, "write_table", failing)
    out = tmp_path / "x.parquet"
    assert_refused(invoke("sample", *ARM, "--n", 50, "-o", out), f"{out}: {culprit}")
    assert list(tmp_path.iterdir()) == []  # no output, no temporary file


def test_a_permission_error_with_a_file_name_keeps_it(tmp_path, monkeypatch):
    import armrl.io.atomic as atomic

    def failing(src, dst):
        raise PermissionError(errno.EACCES, "Permission denied", str(dst))

    monkeypatch.setattr(atomic.os, "replace", failing)
    out = tmp_path / "x.parquet"
    assert_refused(invoke("sample", *ARM, "--n", 50, "-o", out), f"{out}: permission denied")
    assert not any(p.name.startswith(TMP_MARK) for p in tmp_path.iterdir())


def test_out_of_memory_is_one_line(tmp_path, monkeypatch):
    import armrl.stages.sample as stage

    def hungry(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(stage, "sample", hungry)
    out = tmp_path / "x.parquet"
    # (a --n small enough for the pre-flight estimate: the failure comes later, as a real
    # one would when the estimate is too low; test_rel_degenerate covers the estimate)
    assert_refused(invoke("sample", *ARM, "--n", 1000, "-o", out), "out of memory", "--n")
    assert not out.exists()


def test_debug_shows_the_traceback_of_a_mapped_os_error(tmp_path, monkeypatch):
    """--debug still shows where a mapped error came from."""
    import pyarrow.parquet as pq

    def failing(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pq, "write_table", failing)
    result = invoke("--debug", "sample", *ARM, "--n", 50, "-o", tmp_path / "x.parquet")
    assert result.exit_code == 2 and "Traceback" in result.stderr


@pytest.mark.parametrize("command", ["sample", "learn", "irl", "fqi", "synth-logs"])
@pytest.mark.parametrize("seed", ["-1", "-100000000000000000000"])
def test_a_negative_seed_is_refused_at_the_edge(tmp_path, random_parquet, command, seed):
    args = {"synth-logs": ["synth-logs", "-o", tmp_path / "out" / "raw"],
            **commands(tmp_path / "out", random_parquet)}[command]
    assert_refused(invoke(*args, "--seed", seed), "--seed", seed, "x>=0")
    assert not (tmp_path / "out").exists()


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs (root and a mount-capable machine only, else skipped)."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if shutil.which("mount") is None or os.geteuid() != 0:
        pytest.skip("needs root and mount")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.decode().strip()}")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=False)


def test_a_full_disk_is_one_line_and_leaves_nothing(small_disk):
    out = small_disk / "x.parquet"
    assert_refused(invoke("sample", *ARM, "--n", 100_000, "-o", out),
                   f"{out}: no space left on the device")
    assert list(small_disk.iterdir()) == []
