"""File formats: transitions (Parquet), artifacts (joblib + JSON sidecar), atomic writes."""

from armrl.io.artifacts import Artifact, load_artifact, save_artifact
from armrl.io.transitions import Transitions, read_transitions, write_transitions

__all__ = ["Artifact", "Transitions", "load_artifact", "read_transitions", "save_artifact",
           "write_transitions"]
