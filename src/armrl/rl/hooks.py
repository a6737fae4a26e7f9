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

A hook that watches the steps keeps the learner on its numpy loop, unless it also
offers a compiled form of ``on_step`` (:meth:`Hook.compiled_step`): the compiled
episodes (:mod:`armrl.rl.fused`) know two, in this order within a step, after the
update: :class:`Recording` (each active learner's transition appended to its
buffers, and a call back to Python where a learner's count reaches its schedule)
and :class:`Pull` (eq. 6.6's step of the weights toward per-learner targets).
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

    def compiled_step(self) -> Recording | Pull | None:
        """What :meth:`on_step` does, in a form the compiled episodes run, or None (the
        default: a hook that overrides :meth:`on_step` then keeps the numpy loop)."""
        return None


def watches_steps(hook: Hook) -> bool:
    """Whether ``hook`` overrides :meth:`Hook.on_step`."""
    return type(hook).on_step is not Hook.on_step


SCHEDULES = {"pow2": 0, "every": 1}
"""The schedule kinds of :meth:`Recording.tables`: at counts that are powers of two, or
multiples of N."""


class Recording:
    """``on_step`` as: append each active learner's transition (s, the applied action,
    s', the learning reward, terminated) at its count, add one to the count, and where
    the count is on the schedule, call :meth:`due` (between this step's recording and
    the next compiled form's work, as the numpy loop calls the hooks)."""

    def tables(self, room: int) -> tuple:
        """``(s, a, s2, r, terminated, counts, schedule kind, N)``: the buffers ``(L,
        capacity, ...)`` with room for ``room`` more steps per learner, the counts
        ``(L,)`` int64 (both written in place), and :data:`SCHEDULES`' kind and N."""
        raise NotImplementedError

    def due(self, learners: np.ndarray) -> None:
        """What the hook does for ``learners`` (ascending) whose count is on the schedule."""
        raise NotImplementedError


class Pull:
    """``on_step`` as eq. 6.6: for each active learner with a target, its count k += 1
    and ``x += lambda_k (x_M - x)`` on theta (and on w, v where a critic target is
    set)."""

    def tables(self, horizon: int) -> tuple:
        """``(on, k, theta_M, lam, critic_on, w_M, v_M)`` as of now: masks and counts
        ``(L,)`` (k written in place), the targets flat as the learner's weights, and
        ``lam (L, horizon)``: each learner's lambda at counts k + 1, ..., k + horizon."""
        raise NotImplementedError
