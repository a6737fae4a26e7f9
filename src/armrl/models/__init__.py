"""Models of past tasks and matching against a new one (thesis Ch. 6, docs/design.md §10)."""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "DemonstrationModel": "demonstration",
    "end_states": "demonstration",
    "fit_demonstration_model": "demonstration",
    "Entry": "library",
    "Library": "library",
    "NewModel": "library",
    "add_models": "library",
    "create_library": "library",
    "library_lock": "library",
    "open_library": "library",
    "open_or_create": "library",
    "Match": "matching",
    "MatchingMatrix": "matching",
    "admissible_sources": "matching",
    "demonstration_evidence": "matching",
    "match": "matching",
    "matching_matrix": "matching",
    "ModelParams": "params",
    "TaskModel": "model",
    "fit_model": "model",
})
__all__ = sorted(__dir__())
