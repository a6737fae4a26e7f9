"""The stage graph: one node per (task, stage), edges from input bindings."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from armrl.errors import ManifestError
from armrl.pipeline.manifest import Manifest, StageDecl, TaskDecl
from armrl.stages import STAGES, StageSpec


@dataclass(frozen=True)
class InputRef:
    """A resolved input: an upstream node's output, or a path given by the user."""

    upstream: str | None  # node id, or None for a user path
    output: str  # upstream output name ("" for a user path)
    path: Path | None  # the file or folder (None: unbound optional input)


@dataclass(frozen=True)
class Node:
    """One stage run for one task."""

    task: TaskDecl
    stage: StageDecl
    inputs: dict[str, InputRef]

    @property
    def id(self) -> str:
        """``task/stage``."""
        return f"{self.task.name}/{self.stage.name}"

    @property
    def spec(self) -> StageSpec:
        return STAGES[self.stage.uses]

    @property
    def upstream(self) -> list[str]:
        """Ids of the nodes this one reads from."""
        return sorted({r.upstream for r in self.inputs.values() if r.upstream})


@dataclass(frozen=True)
class Graph:
    """Nodes in a deterministic topological order (tasks in manifest order)."""

    manifest: Manifest
    nodes: dict[str, Node]  # insertion order is topological

    def stage_dir(self, node_id: str) -> Path:
        """``artifacts/<run>/<task>/<stage>/``."""
        node = self.nodes[node_id]
        return self.manifest.run_dir / node.task.name / node.stage.name


def build_graph(m: Manifest) -> Graph:
    """Resolve every binding of every (task, stage) and order the nodes; ManifestError on
    a binding to a stage that does not run for that task, or on a cycle."""
    present = {(t.name, s.name) for t in m.tasks for s in m.stages
               if s.tasks is None or t.name in s.tasks}
    nodes: dict[str, Node] = {}
    for i, task in enumerate(m.tasks):
        for stage in m.stages:
            if (task.name, stage.name) not in present:
                continue
            refs = {key: _resolve(m, i, task, stage, key, present) for key in stage.inputs}
            refs.update({key: InputRef(None, "", None) for key in STAGES[stage.uses].inputs
                         if key not in refs})
            node = Node(task, stage, refs)
            nodes[node.id] = node
    order = _topological(m, nodes)
    return Graph(m, {nid: nodes[nid] for nid in order})


def _resolve(m: Manifest, i: int, task: TaskDecl, stage: StageDecl, key: str,
             present: set) -> InputRef:
    b = stage.inputs[key]
    if b.kind == "task_input":
        return InputRef(None, "", task.inputs[b.name])
    if b.kind == "file":
        return InputRef(None, "", (m.path.parent / b.name).resolve())
    if b.task == "prev":
        if i == 0:
            return InputRef(None, "", None)
        source = m.tasks[i - 1].name
    else:
        source = b.task or task.name
    if (source, b.stage) not in present:
        raise ManifestError(f"{m.path}: {stage.where}.inputs.{key}: stage {b.stage!r} does not "
                            f"run for task {source!r} (needed by task {task.name!r})")
    uses = next(s.uses for s in m.stages if s.name == b.stage)
    path = m.run_dir / source / b.stage / STAGES[uses].outputs[b.output]
    return InputRef(f"{source}/{b.stage}", b.output, path)


def _topological(m: Manifest, nodes: dict[str, Node]) -> list[str]:
    """Depth-first order that keeps manifest order among independent nodes."""
    order: list[str] = []
    state: dict[str, int] = {}  # 1 = on the stack, 2 = done

    def visit(nid: str, stack: list[str]) -> None:
        if state.get(nid) == 2:
            return
        if state.get(nid) == 1:
            cycle = " -> ".join([*stack[stack.index(nid):], nid])
            raise ManifestError(f"{m.path}: stages form a cycle: {cycle}")
        state[nid] = 1
        for up in nodes[nid].upstream:
            visit(up, [*stack, nid])
        state[nid] = 2
        order.append(nid)

    for nid in nodes:
        visit(nid, [])
    return order
