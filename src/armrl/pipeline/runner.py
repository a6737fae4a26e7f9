"""``armrl run`` / ``armrl status``: execute a manifest make-style.

A run is a plan (:func:`armrl.pipeline.plan.plan`, pure) and a loop that
executes it: the plan's ready nodes run as a wave, in parallel through
joblib (loky processes, or a Dask cluster); the lock file is rewritten; the
nodes left are planned again from what the wave wrote, so a node whose
inputs come out byte-identical after an upstream re-run is skipped, as with
``make``.  ``armrl run --dry-run`` is the first plan; ``armrl status`` is the
plan of every node in the words up to date / stale / never run (README,
"Manifests"; docs/design.md, 12.3-12.6).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from armrl.errors import InputDataError, ParameterError
from armrl.io.atomic import check_replaceable, remove_leftovers
from armrl.io.lockfile import hold_lock, lock_beside
from armrl.pipeline.graph import Graph, build_graph
from armrl.pipeline.lock import write_lock
from armrl.pipeline.manifest import load_manifest
from armrl.pipeline.plan import (
    BLOCKED,
    READY,
    SETTLED,
    UP_TO_DATE,
    NodeStatus,
    Step,
    as_planned,
    as_status,
    plan,
    select,
)
from armrl.pipeline.store import RECORD, read_record, write_run_index
from armrl.pipeline.workers import BACKENDS, DEFAULT_DASK_TIMEOUT, Workers

Progress = Callable[[str, int, int], None]  # (node id, finished, total)
Records = dict[str, dict | None]


@dataclass
class RunReport:
    """What a run did: nodes run, skipped (up to date), failed (with why), blocked."""

    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    blocked: list[str] = field(default_factory=list)
    reasons: dict[str, list[str]] = field(default_factory=dict)  # why each node ran
    planned: list[NodeStatus] = field(default_factory=list)  # dry run: what would run
    lock_path: Path | None = None

    @property
    def exit_code(self) -> int:
        """0 if nothing failed, else 2 (a stage refused its input)."""
        return 2 if (self.failed or self.blocked) else 0

    def lines(self, dry_run: bool) -> list[tuple[str, str]]:
        """What ``armrl run`` prints, as ``(channel, text)``: ``"result"`` lines, ``"detail"``
        lines (``-v`` only) and ``"error"`` lines (stderr)."""
        out = [("result", f"would run  {s.node_id}  ({'; '.join(s.reasons)})")
               for s in self.planned]
        out += [("result", f"ran        {n}  ({'; '.join(self.reasons[n])})") for n in self.ran]
        out += [("detail", f"up to date {n}") for n in self.skipped]
        out += [("error", f"{n}: {why}") for n, why in self.failed.items()]
        out += [("error", f"{n}: not run (an upstream stage failed)") for n in self.blocked]
        out.append(("result", f"{len(self.planned)} would run, {len(self.skipped)} up to date"
                    if dry_run else f"{len(self.ran)} run, {len(self.skipped)} up to date, "
                    f"{len(self.failed) + len(self.blocked)} failed"))
        return out


def status_lines(rows: list[NodeStatus]) -> list[str]:
    """What ``armrl status`` prints: one line per node, then a count."""
    if not rows:
        return ["no stage runs on any task: every stage's 'tasks:' selects none"]
    width = max(len(r.node_id) for r in rows)
    out = [f"{r.node_id.ljust(width)}  {r.state}"
           + (f"  ({'; '.join(r.reasons)})" if r.reasons and r.reasons != [r.state] else "")
           for r in rows]
    stale = sum(r.state != UP_TO_DATE for r in rows)
    out.append(f"{stale} of {len(rows)} stages need to run" if stale
               else f"all {len(rows)} stages up to date")
    return out


def run(manifest_path: str | os.PathLike, *, force: bool = False,
        only: Iterable[str] | None = None, dry_run: bool = False, jobs: int = 1,
        backend: str = "loky", scheduler: str | None = None,
        progress: Progress | None = None, wait: bool = False) -> RunReport:
    """Run every stale stage of a manifest (or only those named), in dependency order.

    Parameters
    ----------
    manifest_path : str or os.PathLike
        The manifest (YAML).
    force : bool
        Re-run the selected stages even if up to date.
    only : iterable of str, optional
        Stage names (every task) or ``task/stage`` ids; their upstream
        stages are not run, and must have run before.
    dry_run : bool
        Report what would run (``planned``, ``skipped``); run and write nothing.
    jobs : int
        Parallel workers.
    backend : str
        ``"loky"`` or ``"dask"``.
    scheduler : str, optional
        Address of a Dask scheduler (default: a local cluster).
    progress : callable, optional
        Called as ``progress(node_id, finished, total)`` when a node is
        skipped or finishes.
    wait : bool
        If another process is running into the same run folder, wait for it
        to finish instead of refusing.

    Returns
    -------
    RunReport

    Raises
    ------
    BusyError
        Another process holds the run folder's lock (and ``wait`` is false).

    Notes
    -----
    The environment variable ``ARMRL_DASK_TIMEOUT`` (a Dask duration such as
    ``"10s"``, the default, or ``"500ms"``) bounds the time spent trying to
    connect to ``scheduler``.
    """
    if backend not in BACKENDS:
        raise ParameterError(f"--backend: expected one of {BACKENDS}, got {backend!r}")
    if jobs < 1:
        raise ParameterError(f"--jobs: must be >= 1, got {jobs}")
    if scheduler is not None and backend != "dask":  # it would be silently ignored
        raise ParameterError("--scheduler: a Dask scheduler needs --backend dask")
    graph = build_graph(load_manifest(manifest_path))
    selected = select(graph, only)
    if dry_run:
        return _dry_run(plan(graph, _records(graph), selected=selected, force=force))
    with hold_lock(lock_beside(graph.manifest.run_dir), f"{graph.manifest.path}: run "
                   f"{graph.manifest.run!r}", wait=wait, hint=", or pass --wait"):
        _clean_leftovers(graph)  # (another run's temporary folders are not leftovers)
        _refuse_foreign_folders(graph, selected)
        m = graph.manifest
        write_run_index(m.run_dir, [t.name for t in m.tasks], [s.name for s in m.stages])
        workers = Workers(jobs, backend, scheduler,
                          os.environ.get("ARMRL_DASK_TIMEOUT", DEFAULT_DASK_TIMEOUT))
        return _execute(graph, selected, force, workers, progress)


def status(manifest_path: str | os.PathLike) -> list[NodeStatus]:
    """For every (task, stage): up to date, stale or never run, and why.

    Parameters
    ----------
    manifest_path : str or os.PathLike
        The manifest (YAML).

    Returns
    -------
    list of NodeStatus
        One per node, in topological order.
    """
    graph = build_graph(load_manifest(manifest_path))
    return [as_status(step) for step in plan(graph, _records(graph)).values()]


def _dry_run(steps: dict[str, Step]) -> RunReport:
    """The report of ``--dry-run``: the plan's nodes that would run, and the up-to-date ones."""
    report = RunReport()
    for nid, step in steps.items():
        if step.state == UP_TO_DATE:
            report.skipped.append(nid)
        else:
            report.planned.append(as_planned(step))
    return report


def _execute(graph: Graph, selected: set[str], force: bool, workers: Workers,
             progress: Progress | None) -> RunReport:
    """Run the plan wave by wave, planning again after each; the lock after each wave."""
    records = _records(graph)
    report = RunReport()
    tally = _Tally(report, progress, len(selected))
    steps = plan(graph, records, selected=selected, force=force)
    with workers:
        while wave := tally.note_plan(steps):
            settled = {nid: s for nid, s in steps.items() if s.state in SETTLED}
            for job, result in workers.run([s.job for s in wave]):
                if "error" not in result:
                    records[job.node_id] = result
                settled[job.node_id] = tally.finish(job.node_id, result)
            report.lock_path = write_lock(graph, records)
            steps = plan(graph, records, selected=selected, force=force, settled=settled)
    if report.lock_path is None:
        report.lock_path = write_lock(graph, records)
    return report


@dataclass
class _Tally:
    """Fills a run's report from its successive plans and its finished jobs."""

    report: RunReport
    progress: Progress | None
    total: int
    seen: set[str] = field(default_factory=set)

    def note_plan(self, steps: dict[str, Step]) -> list[Step]:
        """Note the newly skipped and blocked nodes of a plan; return its ready steps."""
        wave = []
        for nid, step in steps.items():
            if step.state == READY:
                self.report.reasons[nid] = list(step.reasons)
                wave.append(step)
            elif nid not in self.seen and step.state in SETTLED:
                self.seen.add(nid)
                if step.state == BLOCKED:
                    self.report.blocked.append(nid)
                else:
                    self.report.skipped.append(nid)
                    self._tick(nid)
        return wave

    def finish(self, nid: str, result: dict) -> Step:
        """Note a job's result (its record, or an error); return its settled step."""
        self.seen.add(nid)
        if "error" in result:
            self.report.failed[nid] = result["error"]
            step = Step(nid, BLOCKED, (f"failed: {result['error']}",))
        else:
            self.report.ran.append(nid)
            step = Step(nid, UP_TO_DATE)
        self._tick(nid)
        return step

    def _tick(self, nid: str) -> None:
        if self.progress:
            r = self.report
            self.progress(nid, len(r.skipped) + len(r.ran) + len(r.failed), self.total)


def _records(graph: Graph) -> Records:
    """Every node's stage record (None where it never ran or is unreadable)."""
    return {nid: read_record(graph.stage_dir(nid)) for nid in graph.nodes}


def _refuse_foreign_folders(graph: Graph, selected: set[str]) -> None:
    """Before any stage runs: a selected stage's folder that armrl did not write (a
    user's folder at its path) refuses the whole run, rather than that stage after the
    others have run (each stage checks it again when it writes)."""
    for nid in sorted(selected, key=list(graph.nodes).index):
        try:
            check_replaceable(graph.stage_dir(nid), RECORD, "a stage folder armrl wrote")
        except InputDataError as exc:
            raise InputDataError(f"{nid}: {exc}") from None


def _clean_leftovers(graph: Graph) -> None:
    """Delete half-written temporary folders of runs that were killed."""
    for task_dir in {graph.stage_dir(nid).parent for nid in graph.nodes}:
        remove_leftovers(task_dir)
