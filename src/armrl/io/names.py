"""Names that become file or folder names (tasks, stages, library models)."""

from __future__ import annotations

import re

SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
SAFE_NAME_RULE = "letters, digits, '_', '-', '.', starting with a letter or digit"


def is_safe_name(name: object) -> bool:
    """Whether ``name`` can be a file or folder name inside armrl's folders: it cannot hold
    a path separator, start with ``.`` (so not ``..``) or end in a newline."""
    return isinstance(name, str) and SAFE_NAME.fullmatch(name) is not None
