"""Atomic file and folder writes: write beside the target, fsync, rename over it."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from armrl.errors import InputDataError

TMP_MARK = ".armrl-tmp-"
OLD_MARK = ".armrl-old-"  # the folder a swap moved aside: ``<parent>/.armrl-old-<name>``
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
    remove_dead_temporaries(path)
    fd, tmp = tempfile.mkstemp(prefix=_temporary_prefix(path), dir=path.parent)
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

    The old folder (if any) is renamed to ``.armrl-old-<name>`` beside it, the new one
    renamed into place, then the old one deleted.  A kill at any moment leaves the old
    folder or the new one at ``path``, or the old one under its ``.armrl-old-`` name
    (a kill between the two renames), which :func:`recover_swap` renames back; and
    temporary leftovers marked ``.armrl-tmp-`` that :func:`remove_leftovers` deletes.
    Two processes must not swap one path at once (callers that may race hold a lock:
    :mod:`armrl.io.lockfile`).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputDataError(f"{path}: is a file; give the name of a folder to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    recover_swap(path)
    remove_dead_temporaries(path)
    tmp = Path(tempfile.mkdtemp(prefix=_temporary_prefix(path), dir=path.parent))
    try:
        yield tmp
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _name_target(exc, tmp, path)
        raise
    os.chmod(tmp, 0o777 & ~_UMASK)
    _fsync_dir(tmp)
    old = path.parent / (OLD_MARK + path.name)
    if path.exists():
        os.replace(path, old)
    os.replace(tmp, path)
    _fsync_dir(path.parent)
    shutil.rmtree(old, ignore_errors=True)


_HOST = re.sub(r"[^A-Za-z0-9]", "_", socket.gethostname()) or "host"


def _temporary_prefix(path: Path) -> str:
    """``.armrl-tmp-<name>.<host>-<pid>.``: a temporary file or folder names its writer, so
    that a later writer can tell a killed one's leftovers from a live one's."""
    return f"{TMP_MARK}{path.name}.{_HOST}-{os.getpid()}."


def remove_dead_temporaries(path: str | os.PathLike) -> int:
    """Delete the temporary files and folders of ``path`` (beside it) whose writer, a
    process of this machine, is no longer alive: what a killed ``export``, ``fqi -o`` or
    ``learn -o`` left.  A live writer's, another machine's and an unnamed one's (written
    before writers were named) are kept.  Returns how many were deleted."""
    path = Path(path)
    prefix = f"{TMP_MARK}{path.name}.{_HOST}-"
    count = 0
    for entry in path.parent.iterdir() if path.parent.is_dir() else ():
        pid = entry.name[len(prefix):].split(".", 1)[0]
        if not (entry.name.startswith(prefix) and pid.isdigit()) or _alive(int(pid)):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        count += 1
    return count


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def swap_interrupted(path: str | os.PathLike) -> bool:
    """A kill interrupted a swap of ``path`` (its ``.armrl-old-`` folder is there)."""
    path = Path(path)
    return (path.parent / (OLD_MARK + path.name)).is_dir()


def recover_swap(path: str | os.PathLike) -> bool:
    """Finish a folder swap of :func:`atomic_dir` that a kill interrupted: the old folder
    back at ``path`` if the new one never arrived, else the old one deleted.  Returns
    whether there was anything to recover."""
    path = Path(path)
    old = path.parent / (OLD_MARK + path.name)
    if not swap_interrupted(path):
        return False
    if path.exists():
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(old, path)
    return True


def _fsync_dir(folder: Path) -> None:
    """Make a folder's entries (a rename) durable."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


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


def regular_file(path: str | os.PathLike, where: str, inside: Path | None = None) -> Path:
    """``path``, if it is a regular file (not followed through a link to a FIFO, device or
    socket, which an open would block on or read without end) and, given ``inside``, one
    that lies in that folder once links are resolved (a dataset's symlink may not lead
    out of it); else an InputDataError naming ``where`` and the file."""
    path = Path(path)
    if inside is not None and not path.resolve().is_relative_to(Path(inside).resolve()):
        raise InputDataError(f"{where}: {path.name} links to a file outside {inside}")
    try:
        mode = path.stat().st_mode
    except OSError:
        raise InputDataError(f"{where}: {path.name}: not found") from None
    if not stat.S_ISREG(mode):
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a folder" if stat.S_ISDIR(mode) else \
            "a device or socket"
        raise InputDataError(f"{where}: {path.name} is {kind}, not a regular file")
    return path


def check_writable(path: str | os.PathLike) -> None:
    """Refuse, before a long computation, an output path that cannot be written: the
    nearest existing folder above ``path`` (where the atomic write puts its temporary
    file, or makes the missing folders) must be a folder this process may write into.

    Raises
    ------
    InputDataError
        ``path`` is a special file (``/dev/full``, a FIFO), an ancestor of ``path`` is a
        file, or the folder is not writable.
    """
    path = Path(path)
    if path.exists() and not (path.is_file() or path.is_dir()):
        raise InputDataError(f"{path}: is a special file (a device, FIFO or socket), not one "
                             "armrl replaces; choose another output path")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise InputDataError(f"{path}: {folder} is not a folder; choose another output path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputDataError(f"{path}: permission denied: cannot write into {folder}; "
                             "choose another output path or fix the permissions")


def check_replaceable(folder: str | os.PathLike, marker: str, what: str) -> None:
    """Refuse to replace a folder that armrl did not write: a folder is replaced whole
    only if it is absent, empty, or holds ``marker``, the file the writer of its kind
    leaves in it (docs/security.md, "What armrl replaces").

    Raises
    ------
    InputDataError
        ``folder`` is not a folder, or holds files but no ``marker``.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputDataError(f"{folder}: is not a folder; give the name of a folder to write")
    if folder.is_dir() and not (folder / marker).is_file() and any(folder.iterdir()):
        raise InputDataError(f"{folder}: exists and is not {what} (no {marker}); choose a new "
                             "folder (armrl replaces its output folder whole)")


def remove_leftovers(folder: str | os.PathLike, of: str | None = None) -> int:
    """Delete temporary files and folders left in ``folder`` by an interrupted write, and
    recover its interrupted folder swaps (:func:`recover_swap`); with ``of``, only those
    of the entry of that name.  Only a writer that excludes every other (a lock) may call
    it, since another writer's temporary files look the same."""
    folder = Path(folder)
    if not folder.is_dir():
        return 0
    count = 0
    for entry in list(folder.iterdir()):
        name = entry.name
        if name.startswith(OLD_MARK) and of in (None, name[len(OLD_MARK):]):
            count += recover_swap(folder / name[len(OLD_MARK):])
        elif name.startswith(TMP_MARK) and (of is None or name.startswith(f"{TMP_MARK}{of}.")):
            if entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)
            count += 1
    return count
