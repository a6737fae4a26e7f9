"""The plan of a run: for each selected (task, stage), what happens to it and why.

:func:`plan` is pure (it reads stage records and hashes files, and writes
nothing), like DVC's ``plan_repro``: ``armrl run --dry-run`` prints it,
``armrl status`` words it as up to date / stale / never run, and ``armrl
run`` runs its ready nodes, then plans again with what they wrote.  A node is

- ``"up to date"``: its key matches its record and its outputs are intact
  (it is skipped);
- ``"ready"``: its upstream nodes are up to date and it is stale or forced
  (it runs in the next wave);
- ``"would run"``: an upstream node will (re-)run first; once it has, the
  node is planned again from the new bytes, so a node whose inputs come out
  byte-identical is skipped, as with ``make``;
- ``"blocked"``: it, or an upstream node, failed in this run.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from armrl.errors import ManifestError, ParameterError
from armrl.pipeline.graph import Graph
from armrl.pipeline.staleness import NEVER_RUN, explain, make_job
from armrl.pipeline.store import Job

BLOCKED, WOULD_RUN, READY, UP_TO_DATE = "blocked", "would run", "ready", "up to date"
STALE = "stale"  # the word of ``armrl status`` for "ready" and "would run" nodes
SETTLED = (UP_TO_DATE, BLOCKED)  # states a later plan of the same run keeps


@dataclass
class NodeStatus:
    """One line of ``armrl status`` or ``armrl run --dry-run``: a node, a state, why."""

    node_id: str
    state: str
    reasons: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Step:
    """What the plan does with one node.

    ``reasons`` says why it (would) run, or why it is blocked; ``waits_on``
    lists the upstream nodes that run first ("would run" only); ``job`` is set
    for "ready" nodes.
    """

    node_id: str
    state: str
    reasons: tuple[str, ...] = ()
    waits_on: tuple[str, ...] = ()
    job: Job | None = None


def select(graph: Graph, only: Iterable[str] | None) -> set[str]:
    """The node ids that ``--only`` selects (every node if it is empty).

    Parameters
    ----------
    graph : Graph
        The stage graph.
    only : iterable of str or None
        Stage names (that stage of every task) or ``task/stage`` ids.

    Returns
    -------
    set of str
        The selected node ids.

    Raises
    ------
    ParameterError
        If a name matches no stage.
    """
    if not only:
        return set(graph.nodes)
    selected: set[str] = set()
    for name in only:
        hits = {nid for nid, node in graph.nodes.items() if name in (nid, node.stage.name)}
        if not hits:
            raise ParameterError(f"--only {name}: no stage or task/stage of that name in "
                                 f"{graph.manifest.path}")
        selected |= hits
    return selected


def plan(graph: Graph, records: Mapping[str, dict | None], *,
         selected: set[str] | None = None, force: bool = False,
         settled: Mapping[str, Step] | None = None) -> dict[str, Step]:
    """Plan the selected nodes, in topological order; no side effects.

    Parameters
    ----------
    graph : Graph
        The stage graph.
    records : mapping of str to dict or None
        Every node's stage record (None if it never ran).
    selected : set of str, optional
        The nodes to plan (default all).  An upstream node that is not
        selected is used as it is, whether up to date or not, and must have run.
    force : bool
        Plan every selected node to run even if it is up to date.
    settled : mapping of str to Step, optional
        Steps already decided in this run ("up to date", including the nodes
        it ran, and "blocked", including the nodes that failed): kept as they
        are, and not forced again.

    Returns
    -------
    dict of str to Step
        One step per selected node, in the graph's (topological) order.

    Raises
    ------
    ManifestError
        If a selected node reads from an unselected node that never ran.
    InputDataError
        If an input given by path does not exist.
    """
    chosen = set(graph.nodes) if selected is None else selected
    settled = settled or {}
    steps: dict[str, Step] = {}
    for nid in graph.nodes:
        if nid in chosen:
            steps[nid] = settled.get(nid) or _plan_node(graph, nid, records, steps, force)
    return steps


def _plan_node(graph: Graph, nid: str, records: Mapping[str, dict | None],
               steps: Mapping[str, Step], force: bool) -> Step:
    """One node's step, given the steps of the nodes before it."""
    blocked, pending = _unfinished_upstream(graph, nid, records, steps)
    if blocked:
        return Step(nid, BLOCKED, tuple(f"upstream {u} did not run" for u in blocked))
    if pending:
        reasons = [NEVER_RUN] if records[nid] is None else [
            f"upstream {u} will re-run" for u in pending]
        return Step(nid, WOULD_RUN, tuple(reasons), waits_on=tuple(pending))
    job = make_job(graph, nid, records)
    reasons = ["forced"] if force else explain(job, records[nid], graph.stage_dir(nid))
    if not reasons:
        return Step(nid, UP_TO_DATE)
    return Step(nid, READY, tuple(reasons), job=job)


def _unfinished_upstream(graph: Graph, nid: str, records: Mapping[str, dict | None],
                         steps: Mapping[str, Step]) -> tuple[list[str], list[str]]:
    """A node's upstream nodes that are blocked, and those that will (re-)run first."""
    blocked, pending = [], []
    for up in graph.nodes[nid].upstream:
        if up not in steps:  # not selected: used as it is
            if records[up] is None:
                raise ManifestError(f"{graph.manifest.path}: {nid} reads from {up}, which has "
                                    "not run: run it first (or drop --only)")
        elif steps[up].state == BLOCKED:
            blocked.append(up)
        elif steps[up].state != UP_TO_DATE:
            pending.append(up)
    return blocked, pending


def as_status(step: Step) -> NodeStatus:
    """A step in the words of ``armrl status``: up to date, stale or never run.

    Parameters
    ----------
    step : Step
        A step of a plan of every node, without force.

    Returns
    -------
    NodeStatus
        ``"up to date"`` (no reasons), ``"never run"`` (``["never run"]``) or
        ``"stale"`` with the reasons; a node stale because an upstream node is
        says ``"upstream X is stale"``.
    """
    if step.state == UP_TO_DATE:
        return NodeStatus(step.node_id, UP_TO_DATE)
    if step.reasons == (NEVER_RUN,):
        return NodeStatus(step.node_id, NEVER_RUN, [NEVER_RUN])
    if step.waits_on:
        return NodeStatus(step.node_id, STALE, [f"upstream {u} is stale" for u in step.waits_on])
    return NodeStatus(step.node_id, STALE, list(step.reasons))


def as_planned(step: Step) -> NodeStatus:
    """A step as a line of ``armrl run --dry-run``.

    Parameters
    ----------
    step : Step
        A "ready" or "would run" step.

    Returns
    -------
    NodeStatus
        The step's node, state and reasons.
    """
    return NodeStatus(step.node_id, step.state, list(step.reasons))
