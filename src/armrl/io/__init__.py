"""File formats: transitions (Parquet), artifacts (joblib + JSON sidecar), atomic writes."""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "Artifact": "artifacts",
    "load_artifact": "artifacts",
    "save_artifact": "artifacts",
    "Transitions": "transitions",
    "read_transitions": "transitions",
    "write_transitions": "transitions",
})
__all__ = sorted(__dir__())
