"""One node's job (everything its key hashes) and why it is stale, if it is.

A stage is keyed by the hash of its kind and outputs, parameters, task
parameters, seed, its inputs' hashes and the armrl version (README,
"Manifests"): :func:`explain` compares a job's key with the stage folder's
record and, when they differ, says which of these changed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from armrl import __version__
from armrl.errors import InputDataError
from armrl.io.hashing import path_sha256
from armrl.pipeline.graph import Graph
from armrl.pipeline.store import Job, derive_seed, full_params, outputs_intact, record_key

NEVER_RUN = "never run"


def make_job(graph: Graph, node_id: str, records: Mapping[str, dict | None]) -> Job:
    """The job of a node whose upstream nodes all have records.

    Parameters
    ----------
    graph : Graph
        The stage graph.
    node_id : str
        ``task/stage``.
    records : mapping of str to dict or None
        Stage records by node id; every upstream node of ``node_id`` must have
        one (the job hashes their output hashes).

    Returns
    -------
    Job
        Plain data a worker runs; ``job.key`` is the stage key.

    Raises
    ------
    InputDataError
        If an input given by path (``input:NAME``, ``file:PATH``) does not exist.
    """
    node = graph.nodes[node_id]
    m = graph.manifest
    inputs, hashes = {}, {}
    for key, ref in node.inputs.items():
        inputs[key] = str(ref.path) if ref.path else None
        if ref.path is None:
            hashes[key] = None
        elif ref.upstream:
            hashes[key] = records[ref.upstream]["outputs"][ref.output]["sha256"]
        elif not ref.path.exists():
            raise InputDataError(f"{m.path}: task {node.task.name}: input {key} of stage "
                                 f"{node.stage.name}: {ref.path} does not exist")
        else:
            hashes[key] = path_sha256(ref.path)
    return Job(
        node_id=node_id, uses=node.stage.uses, task=node.task.name, domain=m.domain,
        env_params=node.task.env_params,
        params=full_params(node.stage.uses, m.stage_params(node.task, node.stage), node_id),
        inputs=inputs, input_hashes=hashes, stage_dir=str(graph.stage_dir(node_id)),
        seed=derive_seed(m.seed, node.task.name, node.stage.seed_name))


def explain(job: Job, record: dict | None, stage_dir: Path) -> list[str]:
    """Why ``job`` must run given its stage folder's record.

    Parameters
    ----------
    job : Job
        The node's job, as :func:`make_job` makes it.
    record : dict or None
        The stage folder's record (None: never run, or unreadable).
    stage_dir : Path
        The stage folder, whose outputs are checked against the record.

    Returns
    -------
    list of str
        ``[]`` if the stage is up to date, else the reasons, one per change
        (``["never run"]`` without a record).
    """
    if record is None:
        return [NEVER_RUN]
    if record.get("key") == job.key:
        problem = outputs_intact(stage_dir, record)
        if problem is None and record_key(record) != job.key:
            problem = "its record's fields do not hash to its key (an edited record)"
        return [problem] if problem else []
    reasons = _diff("param", record.get("params", {}), job.params)
    reasons += _env_changes(record.get("env", {}), job)
    reasons += _input_changes(record.get("inputs", {}), job)
    if record.get("seed") != job.seed:
        reasons.append("seed changed")
    if record.get("armrl_version") != __version__:
        reasons.append(f"armrl version: {record.get('armrl_version')} -> {__version__}")
    if set(record.get("outputs", {})) != set(job.key_material["outputs"]):
        reasons.append("the stage kind's outputs changed")
    return reasons or ["stage definition changed"]


def _env_changes(old_env: dict, job: Job) -> list[str]:
    """The domain and task parameters that differ from the record's."""
    reasons = []
    if old_env.get("domain") != job.domain:
        reasons.append(f"domain: {old_env.get('domain')} -> {job.domain}")
    return reasons + _diff("task param", old_env.get("params", {}), job.env_params)


def _input_changes(old_inputs: dict, job: Job) -> list[str]:
    """The inputs whose hash differs from the record's, in name order."""
    old = {k: v.get("sha256") for k, v in old_inputs.items()}
    reasons = []
    for key in sorted(set(old) | set(job.input_hashes)):
        if old.get(key) != job.input_hashes.get(key):
            where = f" ({job.inputs[key]})" if job.inputs.get(key) else ""
            reasons.append(f"input {key} changed{where}")
    return reasons


def _diff(label: str, old: dict, new: dict) -> list[str]:
    """``label key: old -> new`` for every key whose value differs, in key order."""
    missing = object()
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, missing), new.get(key, missing)
        if a != b:
            show_a = "(unset)" if a is missing else repr(a)
            show_b = "(unset)" if b is missing else repr(b)
            out.append(f"{label} {key}: {show_a} -> {show_b}")
    return out
