"""The lock file beside a manifest (like ``dvc.lock``): per stage, what made its outputs."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from armrl.io.atomic import atomic_write_text
from armrl.pipeline.graph import Graph
from armrl.pipeline.store import record_input_path

LOCK_SCHEMA = 1


def write_lock(graph: Graph, records: dict[str, dict | None]) -> Path:
    """Write ``<manifest stem>.lock`` from the stage records that exist, atomically."""
    m = graph.manifest
    stages = {}
    for node_id, record in records.items():
        if record is None:
            continue
        stages[node_id] = {
            "uses": record["uses"],
            "key": record["key"],
            "seed": record["seed"],
            "params": record["params"],
            "task_params": record["env"]["params"],
            "inputs": {k: {"path": _rel(str(record_input_path(graph.stage_dir(node_id),
                                                                v["path"])), m.path.parent),
                           "sha256": v["sha256"]}
                       for k, v in record["inputs"].items() if v["path"]},
            "outputs": {k: {"path": _rel(str(graph.stage_dir(node_id) / v["path"]),
                                         m.path.parent), "sha256": v["sha256"]}
                        for k, v in record["outputs"].items()},
        }
    doc = {"schema": LOCK_SCHEMA, "run": m.run, "armrl_version": _version(records),
           "stages": stages}
    # canonical: keys sorted and no YAML aliases, so that a fresh run (records in the order
    # they were made, sharing objects) and a rerun (records read back) give the same bytes
    atomic_write_text(m.lock_path, yaml.dump(doc, Dumper=_CanonicalDumper, sort_keys=True,
                                             width=100))
    return m.lock_path


class _CanonicalDumper(yaml.SafeDumper):
    """safe_dump that writes a shared object out every time (no ``&id001`` / ``*id001``)."""

    def ignore_aliases(self, data) -> bool:
        return True


def _rel(path: str, base: Path) -> str:
    return os.path.relpath(path, base)


def _version(records: dict[str, dict | None]) -> str:
    versions = sorted({r["armrl_version"] for r in records.values() if r})
    return ", ".join(versions)
