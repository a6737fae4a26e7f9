"""Atomic file and folder writes: write beside the target, fsync, rename over it."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from armrl.errors import InputDataError

TMP_MARK = ".armrl-tmp-"
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    Readers see either the old file or the complete new one, never a partial
    write: the temporary file lives in the same folder (same filesystem), is
    fsynced, then ``os.replace``d.  On any exception the temporary file is
    removed and ``path`` is untouched.
    """
    path = Path(path)
    if path.is_dir():
        raise InputDataError(f"{path}: is a folder; give the name of a file to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=TMP_MARK + path.name + ".", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; give it the usual mode
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        _name_target(exc, tmp, path)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a fresh temporary folder; on success it replaces the folder ``path``.

    The old folder (if any) is moved aside, the new one renamed into place,
    then the old one deleted.  A kill at any moment leaves either the old
    folder, the new folder, or no folder at ``path`` (never a mix), plus
    leftovers marked ``.armrl-tmp-`` that :func:`remove_leftovers` deletes.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputDataError(f"{path}: is a file; give the name of a folder to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=TMP_MARK + path.name + ".", dir=path.parent))
    try:
        yield tmp
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _name_target(exc, tmp, path)
        raise
    os.chmod(tmp, 0o777 & ~_UMASK)
    old = None
    if path.exists():
        old = Path(tempfile.mkdtemp(prefix=TMP_MARK + path.name + ".old.", dir=path.parent))
        os.replace(path, old / path.name)
    os.replace(tmp, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _name_target(exc: BaseException, tmp: Path, path: Path) -> None:
    """An OSError of a write names the file the user asked for, not the temporary one
    (and one at all: pyarrow's and a plain write's name none)."""
    if not isinstance(exc, OSError):
        return
    name = str(exc.filename or "")
    if not name:
        exc.filename = str(path)
    elif name.startswith(str(tmp)):
        exc.filename = str(path) + name[len(str(tmp)):]


def check_writable(path: str | os.PathLike) -> None:
    """Refuse, before a long computation, an output path that cannot be written: the
    nearest existing folder above ``path`` (where the atomic write puts its temporary
    file, or makes the missing folders) must be a folder this process may write into.

    Raises
    ------
    InputDataError
        An ancestor of ``path`` is a file, or the folder is not writable.
    """
    path = Path(path)
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise InputDataError(f"{path}: {folder} is not a folder; choose another output path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputDataError(f"{path}: permission denied: cannot write into {folder}; "
                             "choose another output path or fix the permissions")


def remove_leftovers(folder: str | os.PathLike) -> int:
    """Delete temporary files and folders left in ``folder`` by an interrupted write."""
    folder = Path(folder)
    if not folder.is_dir():
        return 0
    count = 0
    for entry in folder.iterdir():
        if entry.name.startswith(TMP_MARK):
            if entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)
            count += 1
    return count
