"""The one YAML reader of armrl: ``safe_load`` made strict (docs/security.md).

PyYAML's ``safe_load`` builds no objects but plain data, yet it lets a second
``seed:`` silently replace the first and it expands aliases without limit (a
"billion laughs" document of a few lines stands for billions of nodes, which
hashing or printing the parsed manifest then walks).  :func:`load_yaml`
refuses both, and any other YAML error, in one line naming the file and line.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from armrl.errors import ArmrlError, InputDataError

MAX_EXPANDED_NODES = 100_000
"""The most nodes a document may stand for once its aliases are expanded (a manifest
of every thesis experiment has a few hundred)."""
MAX_EXPANDED_BYTES = 16 * 2**20
"""The most characters of scalars a document may stand for once its aliases are
expanded: few nodes can still stand for gigabytes (one long string aliased thousands of
times), which hashing or writing the parsed manifest would then spell out."""

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _StrictLoader(yaml.SafeLoader):
    """``SafeLoader`` that records where each alias is used and refuses duplicate keys."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.alias_uses: list[tuple[yaml.Node, yaml.Mark]] = []

    def compose_node(self, parent, index):
        mark = self.peek_event().start_mark if self.check_event(yaml.AliasEvent) else None
        node = super().compose_node(parent, index)
        if mark is not None:
            self.alias_uses.append((node, mark))
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, yaml.Mark] = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue  # '<<: *base' merges, and explicit keys override it: not a dup
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node.start_mark)
                except TypeError:
                    continue  # an unhashable key: SafeConstructor's own error says so
                if first is not key_node.start_mark:
                    raise _Refused(key_node.start_mark, f"duplicate key {key!r} (first on "
                                                        f"line {first.line + 1})")
        return super().construct_mapping(node, deep=deep)


class _Refused(Exception):
    def __init__(self, mark: yaml.Mark, problem: str) -> None:
        super().__init__(problem)
        self.mark, self.problem = mark, problem


def load_yaml(path: str | os.PathLike, error: type[ArmrlError] = InputDataError,
              what: str = "YAML file") -> Any:
    """The plain data of the YAML file ``path``, strictly: duplicate keys, recursive
    aliases and documents whose aliases expand past :data:`MAX_EXPANDED_NODES` nodes are
    refused, as are unreadable files and invalid YAML (``what`` the file is, for messages).

    Raises
    ------
    ``error`` (an ArmrlError)
        One line ``PATH: line N: ...`` (the line where known).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise error(f"{path}: {what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read it ({exc})") from None
    loader = _StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(loader.alias_uses)
        return _proper_text(loader.construct_document(node))
    except _Refused as exc:
        raise error(f"{path}: line {exc.mark.line + 1}: {exc.problem}") from None
    except RecursionError:  # PyYAML composes nested nodes recursively
        raise error(f"{path}: nested too deeply (more levels than Python's recursion "
                    "limit); write it flatter") from None
    except UnicodeError as exc:
        problem = ("a NUL character (\\0)" if str(exc) == "NUL" else "a lone surrogate "
                   "escape (\\ud800-\\udfff without its pair), which is no character")
        raise error(f"{path}: a string holds {problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}:" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{path}:{where} invalid YAML ({problem})") from None
    finally:
        loader.dispose()


def _proper_text(data: Any) -> Any:
    """``data`` with every string's surrogate pairs joined into their characters.

    PyYAML reads the escape ``"\\ud800\\udc00"`` (JSON's spelling of U+10000) as two
    lone surrogates, a string no file name or output can hold (found by fuzzing: a
    UnicodeEncodeError when the name was used); a lone one, or a NUL character, is a
    UnicodeError here."""
    def fix(text: str) -> str:
        if "\x00" in text:  # no path, name or option holds one (found by fuzzing)
            raise UnicodeError("NUL")
        if not any("\ud800" <= c <= "\udfff" for c in text):
            return text
        return text.encode("utf-16", "surrogatepass").decode("utf-16")

    if isinstance(data, str):
        return fix(data)
    if isinstance(data, list):
        return [_proper_text(v) for v in data]
    if isinstance(data, dict):
        return {_proper_text(k): _proper_text(v) for k, v in data.items()}
    return data


def _check_expansion(alias_uses: list[tuple[yaml.Node, yaml.Mark]]) -> None:
    """Count the nodes and scalar characters every alias use stands for, in document
    order; refuse the use that takes either total past its bound
    (:data:`MAX_EXPANDED_NODES`, :data:`MAX_EXPANDED_BYTES`), or an alias inside its own
    anchor."""
    sizes: dict[int, tuple[int, int]] = {}
    nodes = chars = 0
    for node, mark in alias_uses:
        more_nodes, more_chars = _size(node, sizes, mark)
        nodes, chars = nodes + more_nodes, chars + more_chars
        if nodes > MAX_EXPANDED_NODES:
            raise _Refused(mark, f"aliases expand to more than {MAX_EXPANDED_NODES:,} nodes "
                                 "(an alias bomb?); write the values out")
        if chars > MAX_EXPANDED_BYTES:
            raise _Refused(mark, f"aliases expand to more than {MAX_EXPANDED_BYTES:,} "
                                 "characters (an alias bomb?); write the values out")


def _size(node: yaml.Node, sizes: dict[int, tuple[int, int]], mark: yaml.Mark
          ) -> tuple[int, int]:
    """The nodes and scalar characters ``node`` stands for, aliases expanded (memoised by
    identity: a shared node is counted at each use, computed once).  Iterative: no
    recursion limit."""
    stack = [(node, False)]
    while stack:
        current, children_done = stack.pop()
        key = id(current)
        if children_done:
            kids = [sizes[id(c)] for c in _children(current)]
            own = len(current.value) if isinstance(current, yaml.ScalarNode) else 0
            sizes[key] = (1 + sum(k[0] for k in kids), own + sum(k[1] for k in kids))
            continue
        if sizes.get(key, (0, 0))[0] > 0:
            continue
        if key in sizes:  # (0, 0): on the stack, unfinished: the node contains itself
            raise _Refused(mark, "recursive alias (a node inside its own anchor)")
        sizes[key] = (0, 0)
        stack.append((current, True))
        stack += [(c, False) for c in _children(current) if sizes.get(id(c), (0, 0))[0] == 0]
    return sizes[id(node)]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []
