import pytest

from armrl.io.atomic import TMP_MARK, atomic_dir, remove_leftovers


def test_atomic_dir_replaces_the_old_folder_whole(tmp_path):
    target = tmp_path / "stage"
    with atomic_dir(target) as tmp:
        (tmp / "a.txt").write_text("old")
    with atomic_dir(target) as tmp:
        (tmp / "b.txt").write_text("new")
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(TMP_MARK)]


def test_a_failure_inside_leaves_the_old_folder(tmp_path):
    target = tmp_path / "stage"
    with atomic_dir(target) as tmp:
        (tmp / "a.txt").write_text("old")
    with pytest.raises(RuntimeError), atomic_dir(target) as tmp:
        (tmp / "half.txt").write_text("partial")
        raise RuntimeError("stage crashed")
    assert [p.name for p in target.iterdir()] == ["a.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["stage"]


def test_remove_leftovers_deletes_only_marked_entries(tmp_path):
    (tmp_path / f"{TMP_MARK}stage.x").mkdir()
    (tmp_path / f"{TMP_MARK}file.y").write_text("")
    (tmp_path / "keep").mkdir()
    assert remove_leftovers(tmp_path) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["keep"]


def test_a_file_write_onto_a_folder_and_a_folder_write_onto_a_file_are_user_errors(tmp_path):
    from armrl.errors import InputDataError
    from armrl.io.atomic import atomic_dir, atomic_write_text

    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("keep")
    with pytest.raises(InputDataError, match="is a folder"):
        atomic_write_text(tmp_path / "folder", "x")
    with pytest.raises(InputDataError, match="is a file"), atomic_dir(tmp_path / "file"):
        pass
    assert (tmp_path / "file").read_text() == "keep" and (tmp_path / "folder").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder"]


def test_a_killed_writer_s_temporaries_are_removed_by_the_next_writer(tmp_path):
    """A killed `fqi -o`, `learn -o` or `export` left `.armrl-tmp-<name>.*` folders that no
    command removed (one was 105 MB): the next write of the same path deletes those whose
    writer is dead, and keeps a live writer's and an unnamed (older) one."""
    import os
    import subprocess
    import sys

    from armrl.io.atomic import _HOST, atomic_dir

    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead = int(done.stdout)  # that process has exited
    out = tmp_path / "out"
    killed = tmp_path / f".armrl-tmp-out.{_HOST}-{dead}.abc123"
    live = tmp_path / f".armrl-tmp-out.{_HOST}-{os.getpid()}.def456"
    old = tmp_path / ".armrl-tmp-out.ghi789"  # written before writers were named
    for folder in (killed, live, old):
        folder.mkdir()
        (folder / "big.bin").write_bytes(b"x" * 1000)
    with atomic_dir(out) as tmp:
        (tmp / "result.txt").write_text("new")
        assert tmp.name.startswith(f".armrl-tmp-out.{_HOST}-{os.getpid()}.")
    assert not killed.exists() and live.exists() and old.exists()
    assert (out / "result.txt").read_text() == "new"
