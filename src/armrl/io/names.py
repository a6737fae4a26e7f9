"""Names read from files: those that become file or folder names (tasks, stages, library
models), and environment names (docs/security.md)."""

from __future__ import annotations

import re

SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
SAFE_NAME_RULE = "letters, digits, '_', '-', '.', starting with a letter or digit"


def is_safe_name(name: object) -> bool:
    """Whether ``name`` can be a file or folder name inside armrl's folders: it cannot hold
    a path separator, start with ``.`` (so not ``..``) or end in a newline."""
    return isinstance(name, str) and SAFE_NAME.fullmatch(name) is not None


GYM_PREFIX = "gym:"
PLAIN_GYM_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*(/[A-Za-z0-9][A-Za-z0-9_.-]*)?")
PLAIN_DOMAIN_RULE = ("a registered environment or gym:<id> with a plain Gymnasium id such as "
                     "gym:Pendulum-v1 or gym:ALE/Pong-v5 (no 'module:' part: gymnasium would "
                     "import that module; give such an id with --env on the command line)")


def is_plain_domain(name: object) -> bool:
    """Whether an environment name read from a file (transitions metadata, a manifest's
    ``domain``, a record) is data only: ``gym:<module>:<id>`` makes ``gymnasium.make``
    import ``<module>``, which runs its code, so a file may not name one."""
    if not isinstance(name, str):
        return False
    if name.startswith(GYM_PREFIX):
        return PLAIN_GYM_ID.fullmatch(name[len(GYM_PREFIX):]) is not None
    return ":" not in name
