"""One error hierarchy for everything the user can get wrong.

The library raises these with a message that says what failed, where (file,
row, field) and how to fix it; the CLI maps them to ``armrl: error: ...`` and
exit code 2.  Anything else escaping the library is a bug in armrl.
"""

from __future__ import annotations

import errno


class ArmrlError(Exception):
    """Base class of errors caused by user input (files, values, manifests)."""

    exit_code = 2


class ParameterError(ArmrlError, ValueError):
    """A parameter value is unknown, of the wrong type or out of range."""


class InputDataError(ArmrlError):
    """A data file (Parquet, CSV, raw log) is missing, unreadable or malformed."""


class ArtifactError(ArmrlError):
    """A joblib artifact is missing, corrupt, of the wrong kind or fails its hash check."""


class ManifestError(ArmrlError):
    """A manifest is malformed: unknown key, wrong type, missing input, cycle, bad path."""


class BusyError(ArmrlError):
    """Another armrl process holds the lock of what the command would write (a manifest's
    run, a model library); exit code 3, so that scripts can tell it from bad input."""

    exit_code = 3


_OS_ERRORS = {
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EROFS: "read-only file system",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "disk quota exceeded",
}
_OS_HINTS = {errno.ENOSPC: "free some space or write elsewhere",
             errno.EDQUOT: "free some space or write elsewhere"}


def os_error_message(exc: BaseException) -> str | None:
    """The one line the CLI prints for an error of the machine rather than of armrl or
    the input: permission denied, a read-only or full disk (naming the file), out of
    memory; None for anything else (a bug: a traceback)."""
    if isinstance(exc, MemoryError):
        return ("out of memory: the command asks for more than this machine has; ask for "
                "less (e.g. a smaller --n, --learners, --episodes or --ensemble)")
    if not isinstance(exc, OSError) or exc.errno not in _OS_ERRORS:
        return None
    where = exc.filename if exc.filename else "(file not known)"
    hint = _OS_HINTS.get(exc.errno, "check the permissions or write elsewhere")
    return f"{where}: {_OS_ERRORS[exc.errno]}; {hint}"


class ArmrlWarning(UserWarning):
    """Something the user should know that does not stop the command (e.g. learners
    stopped because they diverged); the CLI prints it as one line ``armrl: warning: ...``."""
