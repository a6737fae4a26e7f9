"""The matched model world (thesis Alg. 6.3 steps 3-5, §6.4): what a match gives FQI.

:func:`armrl.models.match` chooses the models (Alg. 6.3 steps 1-2, with §7.2's
rejection); here they become something to learn from: the transition model's
stored samples labelled by the reward model, or, in a fixed-reward library,
the policy stored with the transition model.
"""

from __future__ import annotations

import numpy as np

from armrl.io.transitions import Transitions
from armrl.models import Entry, Library, Match
from armrl.rl.policies import Policy, load_policy


def world_samples(lib: Library, found: Match) -> Transitions:
    """Alg. 6.3 steps 3-5: the matched transition model's stored samples (step 3), their
    rewards predicted by the matched reward model (step 4), joined (step 5)."""
    samples = lib.samples(found.transition)
    reward_model = lib.model(found.reward)
    X = np.column_stack([samples.s, samples.a])[:, list(reward_model.inputs)]
    samples.r = reward_model.tree.predict(X).ravel()
    return samples


def stored_policy(lib: Library, entry: Entry) -> Policy | None:
    """The task's policy kept with a transition model (the fixed-reward shortcut, §6.4),
    or None if none was kept."""
    path = lib.policy_path(entry)
    return None if path is None else load_policy(path)
