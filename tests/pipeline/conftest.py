import copy
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
import yaml

from armrl.io.transitions import read_transitions
from armrl.params import Interval
from armrl.stages import STAGES, InputSpec, StageSpec

QUICK = {
    "run": "demo",
    "seed": 0,
    "domain": "arm",
    "artifacts": "artifacts",
    "tasks": [
        {"name": "near", "params": {"resistance": 0.0, "goal": 0.0528}},
        {"name": "far", "params": {"resistance": 3.0, "goal": 0.1081}},
    ],
    "stages": [{"name": "random", "uses": "sample", "params": {"n": 400, "episode_steps": 10}}],
}


def write_manifest(folder: Path, doc: dict, name: str = "m.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def output_hashes(run_dir: Path) -> dict[str, str]:
    """Output file hashes of every stage of a run (stage.json wall times excluded)."""
    out = {}
    for record in sorted(run_dir.glob("*/*/stage.json")):
        data = json.loads(record.read_text())
        for name, o in data["outputs"].items():
            out[f"{data['stage']}:{name}"] = o["sha256"]
    return out


def chain(scale: float = 1.0) -> dict:
    """QUICK plus a 'count' stage per task reading its random samples and the previous
    task's count (needs the ``count_stage`` fixture)."""
    doc = copy.deepcopy(QUICK)
    doc["stages"].append({"name": "count", "params": {"scale": scale},
                          "inputs": {"transitions": "random.transitions",
                                     "previous": "prev/count.count"}})
    return doc


def run_then_change_near_random(folder: Path) -> Path:
    """Write and run :func:`chain`, then change near/random's n (400 -> 300)."""
    from armrl.pipeline import run

    doc = chain()
    m = write_manifest(folder, doc)
    run(m)
    doc["tasks"][0]["stages"] = {"random": {"n": 300}}
    return write_manifest(folder, doc)


@dataclass(frozen=True)
class CountParams:
    """Params of the test-only 'count' stage."""

    scale: float = 1.0
    constraints: ClassVar = {"scale": Interval(0.0)}


def _count(ctx):
    tr = read_transitions(ctx.inputs["transitions"])
    extra = ctx.inputs.get("previous")
    total = len(tr) * ctx.params.scale + (json.loads(extra.read_text())["total"] if extra else 0)
    summary = {"total": total, "mean_x": float(np.mean(tr.s[:, 0]))}
    ctx.outputs["count"].write_text(json.dumps(summary))
    return {"total": total}


@pytest.fixture
def count_stage(monkeypatch):
    """Register a test-only downstream stage: counts the rows of its input transitions,
    plus the previous task's count when bound (to test prev/ chains)."""
    spec = StageSpec(name="count", help="test stage", params=CountParams, run=_count,
                     outputs={"count": "count.json"},
                     inputs={"transitions": InputSpec("rows to count"),
                             "previous": InputSpec("previous count", optional=True)})
    monkeypatch.setitem(STAGES, "count", spec)
    return spec
