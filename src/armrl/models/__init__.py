"""Models of past tasks and matching against a new one (thesis Ch. 6, docs/design.md §10)."""

from armrl.models.library import (
                                  Entry,
                                  Library,
                                  NewModel,
                                  add_models,
                                  create_library,
                                  open_library,
                                  open_or_create,
)
from armrl.models.matching import Match, MatchingMatrix, match, matching_matrix
from armrl.models.model import ModelParams, TaskModel, fit_model

__all__ = ["Entry", "Library", "Match", "MatchingMatrix", "ModelParams", "NewModel",
           "TaskModel", "add_models", "create_library", "fit_model", "match",
           "matching_matrix", "open_library", "open_or_create"]
