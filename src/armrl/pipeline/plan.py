"""Decide, for each (task, stage), whether it is up to date and, if not, why."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from armrl import __version__
from armrl.errors import InputDataError
from armrl.io.hashing import path_sha256
from armrl.pipeline.graph import Graph
from armrl.pipeline.store import Job, derive_seed, full_params, outputs_intact

UP_TO_DATE, STALE, NEVER_RUN = "up to date", "stale", "never run"


@dataclass
class NodeStatus:
    """One line of ``armrl status``: a node, its state and the reasons for it."""

    node_id: str
    state: str
    reasons: list[str] = field(default_factory=list)


def make_job(graph: Graph, node_id: str, records: dict[str, dict | None]) -> Job:
    """The job of a node whose upstream nodes all have records (their output hashes)."""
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
        seed=derive_seed(m.seed, node.task.name, node.stage.name))


def explain(job: Job, record: dict | None, stage_dir: Path) -> list[str]:
    """Why ``job`` must run given the stage folder's record; [] if it is up to date."""
    if record is None:
        return [NEVER_RUN]
    if record.get("key") == job.key:
        problem = outputs_intact(stage_dir, record)
        return [problem] if problem else []
    reasons = _diff("param", record.get("params", {}), job.params)
    old_env = record.get("env", {})
    if old_env.get("domain") != job.domain:
        reasons.append(f"domain: {old_env.get('domain')} -> {job.domain}")
    reasons += _diff("task param", old_env.get("params", {}), job.env_params)
    old_inputs = {k: v.get("sha256") for k, v in record.get("inputs", {}).items()}
    for key in sorted(set(old_inputs) | set(job.input_hashes)):
        if old_inputs.get(key) != job.input_hashes.get(key):
            reasons.append(f"input {key} changed" + (f" ({job.inputs[key]})"
                                                     if job.inputs.get(key) else ""))
    if record.get("seed") != job.seed:
        reasons.append("seed changed")
    if record.get("armrl_version") != __version__:
        reasons.append(f"armrl version: {record.get('armrl_version')} -> {__version__}")
    if set(record.get("outputs", {})) != set(job.key_material["outputs"]):
        reasons.append("the stage kind's outputs changed")
    return reasons or ["stage definition changed"]


def _diff(label: str, old: dict, new: dict) -> list[str]:
    missing = object()
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, missing), new.get(key, missing)
        if a != b:
            show_a = "(unset)" if a is missing else repr(a)
            show_b = "(unset)" if b is missing else repr(b)
            out.append(f"{label} {key}: {show_a} -> {show_b}")
    return out
