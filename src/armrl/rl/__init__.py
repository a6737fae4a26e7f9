"""Reinforcement learning: bases, policies, rollouts, COPDAC-Q learners and their hooks,
FQI.  Knows nothing of model libraries or transfer (:mod:`armrl.transfer` builds on it)."""
