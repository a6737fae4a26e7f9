"""Models of past tasks and matching against a new one (thesis Ch. 6, docs/design.md §10)."""

from armrl.models.demonstration import DemonstrationModel, end_states, fit_demonstration_model
from armrl.models.library import (
                                  Entry,
                                  Library,
                                  NewModel,
                                  add_models,
                                  create_library,
                                  library_lock,
                                  open_library,
                                  open_or_create,
)
from armrl.models.matching import (
                                  Match,
                                  MatchingMatrix,
                                  admissible_sources,
                                  demonstration_evidence,
                                  match,
                                  matching_matrix,
)
from armrl.models.model import ModelParams, TaskModel, fit_model

__all__ = ["DemonstrationModel", "Entry", "Library", "Match", "MatchingMatrix", "ModelParams",
           "NewModel", "TaskModel", "add_models", "admissible_sources", "create_library",
           "demonstration_evidence", "end_states", "fit_demonstration_model", "fit_model",
           "library_lock", "match", "matching_matrix", "open_library", "open_or_create"]
