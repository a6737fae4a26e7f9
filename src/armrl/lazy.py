"""Package exports imported on first use (PEP 562), so that a command pays only for what it
runs: ``armrl --help`` builds every stage's options without importing numba, scipy or the
tree engine (docs/design.md §14, "Start-up").

A package's ``__init__`` names, for each exported attribute, the submodule that defines it::

    __getattr__, __dir__ = lazy_exports(__name__, {"fit_tree": "builder", "Tree": "tree"})

``from armrl.trees import fit_tree`` then imports :mod:`armrl.trees.builder` at that moment.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package``: ``exports`` maps an
    attribute to the submodule (relative to ``package``) it is imported from."""

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__


class Deferred:
    """A module imported when one of its attributes is first read: ``pq = Deferred(
    "pyarrow.parquet")`` at the top of a file, ``pq.read_table(...)`` in its functions.
    For the heavy libraries every command would otherwise import (pyarrow, joblib); each
    attribute read costs one ``sys.modules`` lookup."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, attr: str) -> Any:
        return getattr(importlib.import_module(self._name), attr)

    def __repr__(self) -> str:
        return f"<deferred module {self._name!r}>"
