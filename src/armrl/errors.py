"""One error hierarchy for everything the user can get wrong.

The library raises these with a message that says what failed, where (file,
row, field) and how to fix it; the CLI maps them to ``armrl: error: ...`` and
exit code 2.  Anything else escaping the library is a bug in armrl.
"""

from __future__ import annotations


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


class ArmrlWarning(UserWarning):
    """Something the user should know that does not stop the command (e.g. learners
    stopped because they diverged); the CLI prints it as one line ``armrl: warning: ...``."""
