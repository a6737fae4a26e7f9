"""``armrl run`` / ``armrl status``: execute a manifest make-style (SPEC 4.8).

Nodes run in waves: every node whose upstream nodes are finished is checked
(its key against its stage record) and, if stale, run; the stale nodes of a
wave run in parallel through joblib (loky processes, or a Dask cluster).
A node whose inputs come out byte-identical after an upstream re-run is
skipped, as with ``make``.  The lock file is rewritten after every wave.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from armrl.errors import ArmrlError, ManifestError, ParameterError
from armrl.io.atomic import remove_leftovers
from armrl.pipeline.graph import Graph, build_graph
from armrl.pipeline.lock import write_lock
from armrl.pipeline.manifest import load_manifest
from armrl.pipeline.plan import STALE, UP_TO_DATE, NodeStatus, explain, make_job
from armrl.pipeline.store import Job, execute, read_record

BACKENDS = ("loky", "dask")
Progress = Callable[[str, int, int], None]  # (node id, finished, total)


@dataclass
class RunReport:
    """What a run did: nodes run, skipped (up to date), failed (with why), blocked."""

    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    blocked: list[str] = field(default_factory=list)
    reasons: dict[str, list[str]] = field(default_factory=dict)  # why each node (would) run
    planned: list[NodeStatus] = field(default_factory=list)  # dry run: what would run
    lock_path: Path | None = None

    @property
    def exit_code(self) -> int:
        """0 if nothing failed, else 2 (a stage refused its input)."""
        return 2 if (self.failed or self.blocked) else 0


def status(manifest_path: str | os.PathLike) -> list[NodeStatus]:
    """For every (task, stage): up to date, or stale / never run and why."""
    graph = build_graph(load_manifest(manifest_path))
    records = _records(graph)
    out: list[NodeStatus] = []
    stale: set[str] = set()
    for nid, node in graph.nodes.items():
        stale_up = [u for u in node.upstream if u in stale]
        if stale_up:
            out.append(NodeStatus(nid, STALE, [f"upstream {u} is stale" for u in stale_up]))
        else:
            reasons = explain(make_job(graph, nid, records), records[nid], graph.stage_dir(nid))
            out.append(NodeStatus(nid, reasons[0] if reasons == ["never run"] else
                                  (STALE if reasons else UP_TO_DATE), reasons))
        if out[-1].state != UP_TO_DATE:
            stale.add(nid)
    return out


def run(manifest_path: str | os.PathLike, *, force: bool = False,
        only: Iterable[str] | None = None, dry_run: bool = False, jobs: int = 1,
        backend: str = "loky", scheduler: str | None = None,
        progress: Progress | None = None) -> RunReport:
    """Run every stale stage of a manifest (or only those named), in dependency order.

    Parameters
    ----------
    force : re-run the selected stages even if up to date.
    only : stage names (every task) or ``task/stage`` ids; their upstream
        stages are not run, and must have run before.
    dry_run : report what would run, run nothing.
    jobs : parallel workers; backend : ``"loky"`` or ``"dask"``;
    scheduler : address of a Dask scheduler (default: a local cluster).
    """
    if backend not in BACKENDS:
        raise ParameterError(f"--backend: expected one of {BACKENDS}, got {backend!r}")
    if jobs < 1:
        raise ParameterError(f"--jobs: must be >= 1, got {jobs}")
    graph = build_graph(load_manifest(manifest_path))
    selected = _select(graph, only)
    _clean_leftovers(graph)
    records = _records(graph)
    report = RunReport()
    done = {nid for nid in graph.nodes if nid not in selected and records[nid]}
    pending = [nid for nid in graph.nodes if nid in selected]
    would_run: set[str] = set()
    total = len(pending)
    while pending:
        wave: list[tuple[Job, list[str]]] = []
        later = []
        for nid in pending:
            node = graph.nodes[nid]
            if any(u in report.failed or u in report.blocked for u in node.upstream):
                report.blocked.append(nid)
            elif any(u in would_run for u in node.upstream):
                would_run.add(nid)
                report.planned.append(NodeStatus(nid, "would run", [
                    f"upstream {u} will re-run" for u in node.upstream if u in would_run]))
            elif all(u in done for u in node.upstream):
                job = make_job(graph, nid, records)
                reasons = ["forced"] if force else explain(job, records[nid],
                                                           graph.stage_dir(nid))
                if not reasons:
                    report.skipped.append(nid)
                    done.add(nid)
                    if progress:
                        progress(nid, len(report.skipped) + len(report.ran), total)
                elif dry_run:
                    would_run.add(nid)
                    report.planned.append(NodeStatus(nid, "would run", reasons))
                else:
                    wave.append((job, reasons))
                    report.reasons[nid] = reasons
            elif any(u not in selected and u not in done for u in node.upstream):
                missing = next(u for u in node.upstream if u not in selected and u not in done)
                raise ManifestError(f"{graph.manifest.path}: {nid} reads from {missing}, which "
                                    "has not run: run it first (or drop --only)")
            else:
                later.append(nid)
        for job, result in _execute_all([j for j, _ in wave], jobs, backend, scheduler):
            if "error" in result:
                report.failed[job.node_id] = result["error"]
            else:
                records[job.node_id] = result
                report.ran.append(job.node_id)
                done.add(job.node_id)
            if progress:
                progress(job.node_id, len(report.skipped) + len(report.ran) + len(report.failed),
                         total)
        if wave:
            report.lock_path = write_lock(graph, records)
        pending = later
    if not dry_run and report.lock_path is None:
        report.lock_path = write_lock(graph, records)
    return report


def _select(graph: Graph, only: Iterable[str] | None) -> set[str]:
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


def _records(graph: Graph) -> dict[str, dict | None]:
    return {nid: read_record(graph.stage_dir(nid)) for nid in graph.nodes}


def _clean_leftovers(graph: Graph) -> None:
    """Delete half-written temporary folders of runs that were killed."""
    for task_dir in {graph.stage_dir(nid).parent for nid in graph.nodes}:
        remove_leftovers(task_dir)


def _safe_execute(job: Job) -> dict:
    """Run a job; an error the user caused becomes ``{"error": message}`` (bugs propagate)."""
    try:
        return execute(job)
    except ArmrlError as exc:
        return {"error": str(exc)}


def _execute_all(jobs_list: list[Job], n_jobs: int, backend: str, scheduler: str | None):
    """Yield ``(job, record_or_error)`` as the jobs finish, in submission order."""
    if not jobs_list:
        return
    if n_jobs == 1 and backend == "loky":
        for job in jobs_list:
            yield job, _safe_execute(job)
        return
    import joblib

    if backend == "dask":
        with _dask_client(scheduler, n_jobs), joblib.parallel_config(backend="dask"):
            results = joblib.Parallel(n_jobs=n_jobs)(
                joblib.delayed(_safe_execute)(j) for j in jobs_list)
    else:
        results = joblib.Parallel(n_jobs=min(n_jobs, len(jobs_list)), return_as="generator")(
            joblib.delayed(_safe_execute)(j) for j in jobs_list)
    yield from zip(jobs_list, results, strict=True)


@contextlib.contextmanager
def _dask_client(scheduler: str | None, n_jobs: int):
    """A Dask client on ``scheduler``, or on a local cluster of ``n_jobs`` processes."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--backend dask needs the 'distributed' package "
                             "(pip install 'armrl[dask]')") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise ParameterError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        with client:
            yield client
        return
    with LocalCluster(n_workers=n_jobs, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster, Client(cluster) as c:
        yield c
