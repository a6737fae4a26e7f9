"""Helpers of the pipeline tests: a small manifest, writing it, hashing a run."""

import copy
import json
from pathlib import Path

import yaml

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


