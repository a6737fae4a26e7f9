"""What :func:`armrl.rl.learn.learn` tells the code watching its learners (callbacks).

In the spirit of Stable-Baselines3's callbacks: a hook is passed to ``learn``
and called at fixed points of the lockstep learning cycles.  Hooks may read
the learners and change their weights in place (gradient biasing does), but
the learner knows nothing of what they do.  Hooks run in the order given, at
each point; every method is optional (subclass :class:`Hook`, which does
nothing).

=====================================  ==============================================
``on_start(agent)``                    once, before the first learning episode
``on_cycle(cycle)``                    before each cycle's learning episode (0-based)
``on_step(step, agent)``               after each COPDAC-Q update of the learners
=====================================  ==============================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armrl.rl.dpg import CopdacQ


@dataclass(frozen=True)
class LearnStep:
    """One learning step of every lockstep learner (row i: learner i).

    Attributes
    ----------
    s, s2 : (L, d_s) state before and after the step.
    a : (L, d_a) the action the environment applied (the exploratory action after
        clipping; COPDAC-Q itself updates on the action before clipping).
    r : (L,) the reward learned on (the learning reward, not necessarily the true one).
    terminated : (L,) the episode ended in a terminal state (truncation is not).
    active : (L,) learners whose episode was still running: only their rows are a
        transition (the others' episodes have ended and wait for the rest).
    """

    s: np.ndarray
    a: np.ndarray
    r: np.ndarray
    s2: np.ndarray
    terminated: np.ndarray
    active: np.ndarray


class Hook:
    """A hook that does nothing: subclass it and override what you need."""

    def on_start(self, agent: CopdacQ) -> None:
        """Called once with the learners, before their first learning episode."""

    def on_cycle(self, cycle: int) -> None:
        """Called before the learning episode of each cycle (0-based)."""

    def on_step(self, step: LearnStep, agent: CopdacQ) -> None:
        """Called after each COPDAC-Q update, with the transition it learned from."""
