"""Inverse RL from demonstrations: D-, T- and CT-CSIRL (thesis Ch. 4).

:func:`fit_irl` (:mod:`armrl.irl.csirl`) is Alg. 4.1 / 4.4 top to bottom; the
variants and ``IRLParams`` are in :mod:`armrl.irl.algorithms`.
"""

from armrl.irl.algorithms import IRL, IRLParams
from armrl.irl.csirl import IRLResult, fit_irl, heuristic_expert_preference, inverse_bellman

__all__ = ["IRL", "IRLParams", "IRLResult", "fit_irl", "heuristic_expert_preference",
           "inverse_bellman"]
