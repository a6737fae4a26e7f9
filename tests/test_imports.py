"""No import cycle between armrl's top-level packages and modules.

The graph is read from the source with ``ast``: every ``import armrl.x...``,
``from armrl.x... import ...`` and relative import anywhere in a file under
src/armrl (inside functions too), reduced to the top-level unit it belongs to
(``armrl.rl``, ``armrl.models``, ``armrl.cli``, ...; ``armrl`` itself for the
package's ``__init__``).  Imports inside one unit are not edges.
"""

from __future__ import annotations

import ast
import itertools
from collections import deque
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "armrl"
Sites = dict[tuple[str, str], list[str]]  # (unit, unit) -> ["path:line", ...]


def module_name(path: Path, root: Path) -> str:
    """``armrl.rl.dpg`` for root/rl/dpg.py, ``armrl.rl`` for root/rl/__init__.py."""
    parts = [root.name, *path.relative_to(root).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def unit_of(module: str, root_name: str = "armrl") -> str | None:
    """The top-level unit of a module name (None outside the package)."""
    parts = module.split(".")
    if parts[0] != root_name:
        return None
    return ".".join(parts[:2])


def imported_modules(tree: ast.AST, module: str, is_package: bool) -> list[tuple[str, int]]:
    """Every module an AST imports, absolute, with its line; ``from P import name`` gives
    ``P.name`` (which may be a submodule) as well as ``P``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _from_base(node, module, is_package)
            out.append((base, node.lineno))
            out += [(f"{base}.{alias.name}", node.lineno) for alias in node.names
                    if alias.name != "*"]
    return out


def _from_base(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The absolute module of ``from X import ...``, relative ones resolved."""
    if not node.level:
        return node.module or ""
    package = module.split(".") if is_package else module.split(".")[:-1]
    base = package[:len(package) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def import_graph(root: Path) -> tuple[dict[str, set[str]], Sites]:
    """Unit -> the units it imports, and where each edge is made (``file:line``)."""
    units = {unit_of(module_name(p, root), root.name) for p in root.rglob("*.py")}
    graph: dict[str, set[str]] = {u: set() for u in units}
    sites: Sites = {}
    for path in sorted(root.rglob("*.py")):
        module = module_name(path, root)
        source = unit_of(module, root.name)
        tree = ast.parse(path.read_text(), filename=str(path))
        for target, line in imported_modules(tree, module, path.name == "__init__.py"):
            unit = unit_of(target, root.name)
            if unit not in units or unit == source:
                continue  # outside armrl, an attribute of armrl, or inside the same unit
            graph[source].add(unit)
            where = sites.setdefault((source, unit), [])
            site = f"{path.relative_to(root.parent)}:{line}"
            if site not in where:
                where.append(site)
    return graph, sites


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component that has one, as
    ``[a, b, ..., a]`` starting from the component's smallest node; sorted."""
    cycles = []
    for component in _components(graph):
        start = min(component)
        if len(component) > 1 or start in graph.get(start, ()):
            cycles.append(_shortest_cycle(graph, start, component))
    return sorted(cycles)


def _components(graph: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's strongly connected components."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while v not in component:
                component.add(stack.pop())
            out.append(component)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _shortest_cycle(graph: dict[str, set[str]], start: str, component: set[str]) -> list[str]:
    """The shortest path start -> ... -> start inside a component (breadth first)."""
    parent: dict[str, str] = {}
    queue = deque([start])
    while queue:
        v = queue.popleft()
        for w in sorted(graph.get(v, ())):
            if w == start:
                path = [v]  # v, its parent, ..., start
                while path[-1] != start:
                    path.append(parent[path[-1]])
                return [*reversed(path), start]
            if w in component and w not in parent:
                parent[w] = v
                queue.append(w)
    raise AssertionError(f"{start} is on no cycle")


def describe(cycle: list[str], sites: Sites) -> str:
    """A cycle and, for each of its edges, the first import that makes it."""
    edges = [f"  {a} -> {b}: {sites[(a, b)][0]}" for a, b in itertools.pairwise(cycle)]
    return " -> ".join(cycle) + "\n" + "\n".join(edges)


def test_no_import_cycle_between_armrl_packages():
    graph, sites = import_graph(SRC)
    assert {"armrl.pipeline", "armrl.stages", "armrl.cli"} <= set(graph)
    cycles = find_cycles(graph)
    assert not cycles, "import cycles between armrl packages:\n" + "\n".join(
        describe(c, sites) for c in cycles)


@pytest.mark.parametrize(("graph", "expected"), [
    ({}, []),
    ({"a": {"b"}, "b": {"c"}, "c": set()}, []),
    ({"a": {"b", "c"}, "b": {"d"}, "c": {"d"}}, []),  # a diamond; d is only a target
    ({"a": {"b"}, "b": {"a"}}, [["a", "b", "a"]]),
    ({"b": {"c"}, "c": {"a"}, "a": {"b"}, "d": {"a"}}, [["a", "b", "c", "a"]]),
    ({"a": {"a"}}, [["a", "a"]]),
    ({"a": {"b"}, "b": {"a", "c"}, "c": {"d"}, "d": {"c"}}, [["a", "b", "a"], ["c", "d", "c"]]),
    ({"a": {"b", "d"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [["a", "d", "a"]]),  # the shortest
])
def test_find_cycles_on_hand_made_graphs(graph, expected):
    assert find_cycles(graph) == expected


def test_import_graph_reads_every_kind_of_import(tmp_path):
    root = tmp_path / "armrl"
    files = {
        "__init__.py": '"""Root."""\n__version__ = "0"\n',
        "cli.py": "import os\nfrom armrl import __version__\n\ndef main():\n"
                  "    from armrl.pipeline import run\n    return run\n",
        "pipeline/__init__.py": "from .runner import run\n",
        "pipeline/runner.py": "import armrl.stages.base as base\nfrom ..io import atomic\n"
                              "from . import graph\n",
        "pipeline/graph.py": "X = 'import armrl.cli'  # a string, not an import\n",
        "stages/__init__.py": "",
        "stages/base.py": "def f():\n    from armrl import errors\n",
        "io/__init__.py": "",
        "io/atomic.py": "",
        "errors.py": "import armrl\n",
    }
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    graph, sites = import_graph(root)
    assert graph == {
        "armrl": set(),
        "armrl.cli": {"armrl", "armrl.pipeline"},
        "armrl.pipeline": {"armrl.stages", "armrl.io"},
        "armrl.stages": {"armrl", "armrl.errors"},
        "armrl.io": set(),
        "armrl.errors": {"armrl"},
    }
    assert sites[("armrl.cli", "armrl.pipeline")] == ["armrl/cli.py:5"]
    assert sites[("armrl.pipeline", "armrl.io")] == ["armrl/pipeline/runner.py:2"]
    assert find_cycles(graph) == []
    (root / "io" / "atomic.py").write_text("def g():\n    import armrl.cli\n")
    graph, sites = import_graph(root)
    cycle = find_cycles(graph)
    assert cycle == [["armrl.cli", "armrl.pipeline", "armrl.io", "armrl.cli"]]
    assert describe(cycle[0], sites).splitlines()[3] == \
        "  armrl.io -> armrl.cli: armrl/io/atomic.py:2"
