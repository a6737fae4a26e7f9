"""The manifest runner: manifest, stage graph, artifact store, plan, lock file."""

from armrl.pipeline.manifest import Manifest, load_manifest
from armrl.pipeline.runner import RunReport, run, status, status_lines

__all__ = ["Manifest", "RunReport", "load_manifest", "run", "status", "status_lines"]
