"""Advisory locks held by one armrl process at a time: a manifest's run folder, a model
library (docs/security.md, "Locks and swaps").

A lock is ``flock(2)`` on a small file that names its holder (pid, host, start time).
The kernel releases it when the holder dies, even by ``kill -9``, so a lock is never
stale: a file left by a dead holder is simply locked again by the next process.  The
holder deletes the file when done; a process that locked a file deleted meanwhile
locks the new one instead (the inode check in :func:`hold_lock`).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from armrl.errors import BusyError, InputDataError

LOCK_MARK = ".armrl-lock-"


def lock_beside(path: str | os.PathLike) -> Path:
    """The lock file of a folder that gets swapped whole (so it cannot hold its own
    lock): ``<parent>/.armrl-lock-<name>``."""
    path = Path(path)
    return path.parent / (LOCK_MARK + path.name)


@contextlib.contextmanager
def hold_lock(path: str | os.PathLike, what: str, *, wait: bool = False,
              hint: str = "") -> Iterator[None]:
    """Hold the lock file ``path`` for the ``with`` block.

    Parameters
    ----------
    path : the lock file (created, and deleted on release).
    what : what the lock protects, as the refusal names it (e.g. the manifest).
    wait : block until the holder releases it, instead of refusing.
    hint : appended to the refusal (e.g. "or pass --wait").

    Raises
    ------
    BusyError
        Another process holds the lock and ``wait`` is false; the message names it.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):  # e.g. a manifest's artifacts: a file
        raise InputDataError(f"{path.parent}: a file (or under one) where {what} needs a "
                             "folder") from None
    fd = _lock(path, what, wait, hint)
    try:
        holder = {"pid": os.getpid(), "host": socket.gethostname(),
                  "since": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(holder) + "\n").encode(), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)  # releases the lock


def _lock(path: Path, what: str, wait: bool, hint: str) -> int:
    """A descriptor of ``path`` locked exclusively (the file the path names now)."""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise BusyError(f"{what}: in use by {holder} (lock {path}); wait for it to "
                            f"finish{hint}") from None
        except BaseException:
            os.close(fd)
            raise
        if _still_named(fd, path):
            return fd
        os.close(fd)  # the holder deleted the file while we waited: lock the new one


def _still_named(fd: int, path: Path) -> bool:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino)


def _holder(fd: int) -> str:
    """Who holds the lock, from its file ("another armrl process" if it wrote nothing yet)."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode())
        return f"pid {info['pid']} on {info['host']} since {info['since']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "another armrl process"
