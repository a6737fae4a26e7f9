"""Inverse RL from demonstrations: D-, T- and CT-CSIRL (thesis Ch. 4).

:func:`fit_irl` (:mod:`armrl.irl.csirl`) is Alg. 4.1 / 4.4 top to bottom; the
variants and ``IRLParams`` are in :mod:`armrl.irl.algorithms`.
"""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "IRL": "algorithms",
    "IRLParams": "params",
    "IRLResult": "csirl",
    "fit_irl": "csirl",
    "heuristic_expert_preference": "csirl",
    "inverse_bellman": "csirl",
    "score_agreement": "csirl",
})
__all__ = sorted(__dir__())
