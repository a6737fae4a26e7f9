"""The artifact store: stage folders, their records, keys, seeds, and running one stage.

Every stage output lives in ``artifacts/<run>/<task>/<stage>/`` beside a
``stage.json`` record (parameters, input and output hashes, armrl version,
seed, the stage's summary) and a ``timings.json`` (wall times: the one file of
a stage folder that differs between two runs, which nothing hashes or reads;
docs/design.md, "Rerun identity").  Paths in the record are relative to the
stage folder, so a record does not depend on where the artifacts folder is.
A stage runs into a temporary folder
that replaces the stage folder only once the stage has succeeded and its
record is written, so a kill at any moment leaves the old complete folder,
the new complete folder, or none.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armrl import __version__
from armrl.io.atomic import atomic_dir, atomic_write_text, check_replaceable
from armrl.io.hashing import path_sha256, value_sha256
from armrl.params import build_params, params_dict
from armrl.stages import STAGES, StageContext

RECORD = "stage.json"
TIMINGS = "timings.json"
RUN_INDEX = "run.json"
"""In a run folder: the manifest's tasks and stages in its order (``armrl report`` reads it;
:func:`write_run_index`)."""


def write_run_index(run_dir: Path, tasks: list[str], stages: list[str]) -> None:
    """Write :data:`RUN_INDEX` (only when its text changes, so a rerun writes nothing)."""
    text = json.dumps({"tasks": tasks, "stages": stages}, indent=2) + "\n"
    path = run_dir / RUN_INDEX
    if not path.is_file() or path.read_text() != text:
        run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, text)


def derive_seed(seed: int, task: str, stage: str) -> int:
    """A stage's seed: a 63-bit hash of the manifest seed, task and stage names.

    Independent of execution order and parallelism, so serial and parallel
    runs give the same bytes.
    """
    digest = hashlib.sha256(f"{seed}\0{task}\0{stage}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


@dataclass(frozen=True)
class Job:
    """Everything a worker needs to run one stage (plain, picklable data)."""

    node_id: str
    uses: str
    task: str
    domain: str
    env_params: dict[str, Any]
    params: dict[str, Any]  # complete (defaults filled in)
    inputs: dict[str, str | None]
    input_hashes: dict[str, str | None]
    stage_dir: str
    seed: int

    @property
    def key_material(self) -> dict[str, Any]:
        """What the stage key hashes: change any of it and the stage re-runs."""
        return key_material(self.uses, self.params,
                            {"domain": self.domain, "params": self.env_params},
                            self.input_hashes, self.seed, __version__,
                            STAGES[self.uses].outputs)

    @property
    def key(self) -> str:
        return value_sha256(self.key_material)


def key_material(uses: str, params: dict, env: dict, input_hashes: dict, seed: int,
                 version: str, outputs: dict) -> dict[str, Any]:
    """What a stage key hashes (a job's, :attr:`Job.key_material`, or a record's own
    fields, :func:`record_key`): the one definition of both."""
    return {"uses": uses, "params": params, "env": env, "inputs": input_hashes,
            "seed": seed, "armrl_version": version, "outputs": dict(sorted(outputs.items()))}


def full_params(uses: str, values: dict[str, Any], where: str) -> dict[str, Any]:
    """A stage's parameters with defaults filled in (already validated by the manifest)."""
    return params_dict(build_params(STAGES[uses].params, values, where))


def read_record(stage_dir: Path) -> dict | None:
    """The stage folder's record, or None if absent, unreadable or not of a record's shape
    (then the stage is stale and re-runs)."""
    try:
        record = json.loads((stage_dir / RECORD).read_text())
    except (OSError, ValueError):
        return None
    return record if _well_formed(record) else None


def _well_formed(record: Any) -> bool:
    """The fields the runner, the lock and the report read, of the kinds they read:
    inputs and outputs name paths (text, or null for an absent input) and hashes."""
    def entries(value: Any, optional: bool) -> bool:
        kinds = (str, type(None)) if optional else (str,)
        return isinstance(value, dict) and all(
            isinstance(v, dict) and isinstance(v.get("path"), kinds)
            and isinstance(v.get("sha256"), kinds) for v in value.values())

    return (isinstance(record, dict) and isinstance(record.get("key"), str)
            and isinstance(record.get("stage"), str) and isinstance(record.get("uses"), str)
            and isinstance(record.get("params"), dict) and isinstance(record.get("env"), dict)
            and isinstance(record["env"].get("params"), dict)
            and entries(record.get("inputs"), True) and entries(record.get("outputs"), False))


def record_key(record: dict) -> str | None:
    """The key the record's own fields hash to, as :attr:`Job.key` hashes a job's (None:
    a field missing or of the wrong kind).  A record is up to date only if this is also
    the job's key: an edited record (a forged version, parameter or input) is stale, not
    trusted (found by fuzzing: a record whose version was null broke the lock's writer)."""
    try:
        return value_sha256(key_material(
            record["uses"], record["params"], record["env"],
            {k: v["sha256"] for k, v in record["inputs"].items()}, record["seed"],
            record["armrl_version"], {k: v["path"] for k, v in record["outputs"].items()}))
    except (KeyError, TypeError, AttributeError, ValueError):
        return None


def outputs_intact(stage_dir: Path, record: dict) -> str | None:
    """None if every output of the stage's kind exists with its recorded hash, else what
    is wrong.  A record is data: the files checked are the kind's own output names inside
    the stage folder, never a path the record names (a forged ``/etc/passwd`` or
    ``../../x`` is a mismatch, not a file armrl opens)."""
    spec = STAGES.get(record.get("uses"))
    outputs = record.get("outputs")
    if spec is None or not isinstance(outputs, dict) or set(outputs) != set(spec.outputs):
        return "its record does not list its stage kind's outputs"
    for name, rel in spec.outputs.items():
        out = outputs[name] if isinstance(outputs[name], dict) else {"path": outputs[name]}
        if out.get("path") != rel:
            return (f"output {name}: the record names {out.get('path')!r}, not the stage's "
                    f"own {rel!r}")
        path = stage_dir / rel
        if not path.exists():
            return f"output {name} ({rel}) is missing"
        if path_sha256(path) != out.get("sha256"):
            return f"output {name} ({rel}) was modified"
    return None


def execute(job: Job) -> dict:
    """Run one stage into a temporary folder, record it, and rename it into place.

    Returns the stage record (also written as ``stage.json``).
    """
    spec = STAGES[job.uses]
    stage_dir = Path(job.stage_dir)
    check_replaceable(stage_dir, RECORD, "a stage folder armrl wrote")  # a user's folder
    start = time.perf_counter()
    with atomic_dir(stage_dir) as tmp:
        outputs = {name: tmp / rel for name, rel in spec.outputs.items()}
        ctx = StageContext(
            task=job.task, domain=job.domain, env_params=job.env_params,
            params=build_params(spec.params, job.params, f"stage {job.node_id}"),
            inputs={k: (Path(v) if v else None) for k, v in job.inputs.items()},
            outputs=outputs, seed=job.seed)
        summary = spec.run(ctx)
        missing = [name for name, path in outputs.items() if not path.exists()]
        if missing:
            raise RuntimeError(f"stage kind {job.uses!r} did not write its output {missing[0]}")
        record = {
            "stage": job.node_id, "uses": job.uses, "key": job.key, **job.key_material,
            "inputs": {k: {"path": _relative(job.inputs[k], stage_dir),
                           "sha256": job.input_hashes[k]} for k in job.inputs},
            "outputs": {name: {"path": spec.outputs[name], "sha256": path_sha256(path)}
                        for name, path in outputs.items()},
            "summary": summary,
        }
        (tmp / RECORD).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
        timings = {"wall_s": time.perf_counter() - start, **ctx.timings}
        (tmp / TIMINGS).write_text(json.dumps(timings, indent=2, sort_keys=True) + "\n")
    return record


def record_input_path(stage_dir: Path, path: str | None) -> Path | None:
    """The input path a record holds, as a path (records name them relative to the stage
    folder; older ones absolutely)."""
    return None if path is None else stage_dir / path


def _relative(path: str | None, stage_dir: Path) -> str | None:
    return None if path is None else os.path.relpath(path, stage_dir)
