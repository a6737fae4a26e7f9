"""Whole learning and evaluation episodes in one compiled call (docs/learner.md, Speed).

The numpy loops of :mod:`armrl.rl.learn` and :mod:`armrl.rl.rollout` call about ten
compiled kernels per environment step (the basis, mu(s), the action's clip, the dynamics,
the outcome, the reward tree, the update, the bookkeeping), and pay Python's and numba's
per-call overhead on each: most of a step's time for 20 arm learners.  Where every piece
has a compiled form, an episode runs here in one call instead:

* the environment's one-row step (:meth:`armrl.envs.ArmrlEnv.step_kernel`: the arm,
  cart-pole and mountain car have one, verified against their numpy dynamics once per
  task; the pendulum and ``gym:<id>`` run the numpy loop);
* a grid basis (:func:`armrl.rl.basis.grid_tables`: tiles and the one-hot grid);
* the learning reward: the environment's own, or a reward tree of one-output linear
  leaves (:meth:`armrl.rl.reward.TreeReward.kernel`);
* hooks that watch no step, or offer a compiled form of theirs
  (:class:`~armrl.rl.hooks.Recording`, :class:`~armrl.rl.hooks.Pull`: gradient biasing
  and the model-augmented learner); the episode pauses, back in Python, where a
  recording is due, and resumes from the same step.

The arithmetic is the numpy loop's, in its order, on the same rows (finished episodes'
rows step on, unused, as the batch steps them), and the generator draws the same numbers
in the same order: either loop gives the same bytes (tests/rl/test_fused.py runs both),
but for the weights of learners pulled by eq. 6.6, which the compiled episode brings up
to date lazily, in closed form (:func:`_deferred_pull`): the same up to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from armrl.envs.core import ArmrlEnv, VectorEnv, advance, control_row
from armrl.errors import InputDataError
from armrl.rl.basis import Basis, _tile_index, _tile_value, grid_tables, linear_values
from armrl.rl.dpg import CopdacQ, mu_rows, sparse_step
from armrl.rl.hooks import Pull, Recording
from armrl.trees.route import _predict_linear

_IDENTITY = np.array([0.0, 1.0, -np.inf, np.inf])
"""A reward tree's values as they are (:meth:`armrl.rl.reward.AbsorbingReward.affine`'s
form: shift, span, low, high)."""
_NO_TREE = (False, np.zeros(1, np.int64), np.zeros(1), np.zeros(1, np.int64),
            np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros((1, 1, 1)), np.zeros((1, 1)),
            False, _IDENTITY)
"""The reward tables of the environment's own reward (no tree to query)."""

_NO_RECORD = (np.zeros((0, 0, 0)), np.zeros((0, 0, 0)), np.zeros((0, 0, 0)), np.zeros((0, 0)),
              np.zeros((0, 0), np.bool_), np.zeros(0, np.int64), 0, 1)
_NO_PULL = (np.zeros(0, np.bool_), np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)),
            np.zeros(0, np.bool_), np.zeros((0, 0)), np.zeros(0))
"""No compiled hook: empty tables (no learner records or is pulled)."""


@dataclass(frozen=True)
class Kernels:
    """What a compiled episode of one environment on one basis takes.

    Attributes
    ----------
    step : the environment's compiled one-row step (:data:`armrl.envs.STEP_SIGNATURE`).
    env : ``(constants, action low, action high, discrete action values, time limit)``.
    grid : the basis's tile tables (:func:`armrl.rl.basis.grid_tables`).
    """

    step: Any
    env: tuple
    grid: tuple


def kernels(env: ArmrlEnv, basis: Basis) -> Kernels | None:
    """The compiled forms of ``env``'s step and of ``basis``, or None where either has none."""
    kernel, grid = env.step_kernel(), grid_tables(basis)
    if kernel is None or grid is None:
        return None
    values = np.asarray(env.discrete_actions or (), dtype=np.float64)
    return Kernels(kernel.step, (kernel.constants, env.action_space.low, env.action_space.high,
                                 values, int(env.max_episode_steps)), grid)


def reward_tables(reward: Any) -> tuple | None:
    """The learning reward as :func:`_learning_episode` queries it: the environment's own
    (``reward`` None), a compiled tree's tables (a reward model with ``kernel()``), or None:
    no compiled form (any other callable)."""
    if reward is None:
        return _NO_TREE
    tables = reward.kernel() if hasattr(reward, "kernel") else None
    if tables is None:
        return None
    affine = getattr(reward, "affine", None)  # a mapped reward (its episode ends' worth)
    return (True, *tables, affine is not None,
            _IDENTITY if affine is None else np.array(affine(), dtype=np.float64))


def learning_episode(found: Kernels, rewards: tuple, batch: VectorEnv, agent: CopdacQ,
                     sigma: float, rng: np.random.Generator, start: str, alive: np.ndarray,
                     record: Recording | None = None, pull: Pull | None = None) -> np.ndarray:
    """:func:`armrl.rl.learn._learning_episode` in compiled calls, on :func:`kernels` and
    :func:`reward_tables`, with the compiled forms of the hooks that watch the steps
    (back in Python where ``record`` is due); returns the steps each learner took."""
    s = batch.reset(start=start)
    agent.start_episode()
    steps, n, m = np.zeros(batch.n), batch.n, len(found.grid[-1])
    work = (s.copy(), np.empty_like(s), np.empty((n, m), np.int64), np.empty((n, m)),
            np.empty((n, m), np.int64), np.empty((n, m)), alive.copy(), np.zeros(n, bool),
            np.zeros(1, bool))
    horizon, resume = int(batch.env.max_episode_steps), False
    while True:
        code = _learning_episode(
            rng, found.step, found.env, rewards, found.grid,
            agent.kernel_args(agent.basis.n_active), work, batch.elapsed, batch.done, alive,
            float(sigma), steps, _NO_RECORD if record is None else record.tables(horizon),
            _NO_PULL if pull is None else pull.tables(horizon), resume)
        if code != PAUSED:
            break
        record.due(np.flatnonzero(work[7]))
        resume = True
    batch.state[:] = work[1] if work[8][0] else work[0]
    if code >= 0:  # what the numpy path's reward query says of a non-finite row
        raise InputDataError(f"row {code}: non-finite")
    return steps


class LinearRows:
    """``act_rows(s, rows)`` of many linear policies in one table: episode ``i`` acts
    with theta^T phi(s) of the map whose rows start at ``offset[i]`` of ``table``; where
    the environment and the basis have compiled forms (:func:`kernels`), whole episodes
    run compiled (:meth:`outcomes`)."""

    def __init__(self, env: ArmrlEnv, basis: Basis, table: np.ndarray,
                 offset: np.ndarray) -> None:
        self.env, self.basis, self.table, self.offset = env, basis, table, offset
        self.kernels = kernels(env, basis)
        self._seen: tuple = (None, None)  # the batch's rows and their offsets, until it shrinks

    def __call__(self, s: np.ndarray, rows: np.ndarray) -> np.ndarray:
        if self._seen[0] is not rows:
            self._seen = rows, self.offset[rows]
        return linear_values(self.basis, self.table, s, self._seen[1])

    def outcomes(self, s: np.ndarray, first: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Return, success and length of the episodes ``first, first + 1, ...`` from
        the start states ``s`` (what :func:`armrl.rl.rollout._outcomes`'s loop gives), or
        None without compiled forms."""
        if self.kernels is None:
            return None
        n = len(s)
        returns, steps = np.zeros(n), np.zeros(n, dtype=np.int64)
        terminated, truncated = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        _outcomes(self.kernels.step, self.kernels.env, self.kernels.grid, self.table,
                  np.ascontiguousarray(self.offset[first:first + n]), s, returns, steps,
                  terminated, truncated)
        return returns, self.env.is_success(terminated, truncated), steps


PAUSED = -2
""":func:`_learning_episode`'s return where a :class:`~armrl.rl.hooks.Recording` is due."""


@numba.njit(cache=True, nogil=True)
def _learning_episode(rng, step, env, rewards, grid, learners, work, elapsed, done, alive,
                      sigma, steps, rec, pull, resume):  # pragma: no cover - compiled
    """The exploratory episode of every learner, with COPDAC-Q updates
    (:func:`armrl.rl.dpg.sparse_step`) of the ``alive`` ones, then the compiled hooks
    ``rec`` and ``pull`` (:mod:`armrl.rl.hooks`; empty tables: none); ``steps`` += the
    steps each took.  ``work`` = (s, s', their features, active, due, flipped) holds the
    episode between calls: from the reset states ``s``, or (``resume``) from the step
    paused at; the state buffers swap roles each step (``flipped``: the current states
    are in the second).  Returns -1 (the episode is over), :data:`PAUSED` (after a
    step's recording, ``due`` marks the learners whose count is on the schedule: call
    again with ``resume``), or the row of a non-finite reward query (the episode stops
    there).  The pull's deferred entries (:func:`_deferred_pull`) are brought up to date
    before any return."""
    lazy = _deferred_pull(pull, len(learners[4]), len(learners[0]))
    code = _episode_steps(rng, step, env, rewards, grid, learners, work, elapsed, done,
                          alive, sigma, steps, rec, pull, resume, lazy)
    _settle(pull, learners, lazy)
    return code


@numba.njit(cache=True, nogil=True)
def _episode_steps(rng, step, env, rewards, grid, learners, work, elapsed, done, alive,
                   sigma, steps, rec, pull, resume, lazy):  # pragma: no cover - compiled
    """:func:`_learning_episode`'s steps, the pull deferred where ``lazy`` says."""
    constants, low, high, values, max_steps = env
    use_tree, feature, threshold, lt, eq, gt, coef, intercept, mapped, affine = rewards
    g_low, g_scale, g_shift, g_top, g_strides, g_first = grid
    theta, offset = learners[0], learners[4]
    s, s2, idx, weight, idx2, weight2, active, due, flipped = work
    if flipped[0]:  # the buffers swap roles each step (no copy): this step's s is in s2's
        s, s2, idx, idx2, weight, weight2 = s2, s, idx2, idx, weight2, weight
    n, d_a = s.shape[0], len(low)
    n_features = len(theta) // len(offset)
    a, applied, mu = np.empty((n, d_a)), np.empty((n, d_a)), np.empty((n, d_a))
    r, r_env, delta = np.empty(n), np.empty(1), np.empty(n)
    terminated, truncated = np.empty(n, np.bool_), np.empty(n, np.bool_)
    end, everyone = np.empty(n, np.bool_), np.ones(n, np.bool_)
    if not resume:
        _tile_index(s, g_low, g_scale, g_shift, g_top, g_strides, g_first, idx, weight)
    while resume or active.any():
        if not resume:
            for i in range(n):  # numpy's standard_normal((n, d_a)) order, every row
                for k in range(d_a):
                    a[i, k] = rng.standard_normal() * sigma
            if lazy[1].any():  # every deferred learner: finished rows step on as the loop's
                _catch_up_rows(pull, learners, lazy, idx, np.full(n, idx.shape[1]), offset,
                               everyone)
            mu_rows(theta, n_features, offset, idx, weight, mu)
            for i in range(n):
                for k in range(d_a):
                    a[i, k] += mu[i, k]
                control_row(a[i], low, high, values, applied[i])
                terminated[i] = step(s[i], applied[i], constants, s2[i], r_env)
                r[i] = r_env[0]
            advance(elapsed, terminated, max_steps, done, truncated)
            if use_tree:  # the learning reward sees the action actually applied
                bad = _predict_linear(feature, threshold, lt, eq, gt, coef, intercept, s,
                                      applied, r)
                if bad >= 0:
                    return bad
                if mapped:
                    _map_rewards(r, affine)
            _tile_index(s2, g_low, g_scale, g_shift, g_top, g_strides, g_first, idx2, weight2)
            for i in range(n):  # a non-finite next state ends the bootstrap like a terminal
                end[i] = terminated[i] or not np.isfinite(s2[i]).all()
            _catch_up_step(pull, learners, lazy, idx, idx2, active)
            sparse_step(learners, idx, weight, idx2, weight2, a, r, end, active, delta)
            if _record(rec, s, applied, s2, r, terminated, active, due):
                return PAUSED
        resume = False
        _pull(pull, learners, n_features, active, lazy)
        for i in range(n):
            steps[i] += active[i]
            active[i] = alive[i] and not done[i]
        s, s2, idx, idx2, weight, weight2 = s2, s, idx2, idx, weight2, weight
        flipped[0] = not flipped[0]
    return -1


@numba.njit(cache=True, nogil=True)
def _map_rewards(r, affine):  # pragma: no cover - compiled
    """:meth:`~armrl.rl.reward.AbsorbingReward.reward`'s map, in its operations:
    (r - shift) / span clipped to [low, high] by comparisons (NaN stays NaN)."""
    shift, span, low, high = affine[0], affine[1], affine[2], affine[3]
    for i in range(len(r)):
        x = (r[i] - shift) / span
        r[i] = low if x < low else (high if x > high else x)


@numba.njit(cache=True, nogil=True)
def _record(rec, s, applied, s2, r, terminated, active, due):  # pragma: no cover - compiled
    """:class:`~armrl.rl.hooks.Recording`'s step: each active learner's transition at its
    count; returns whether any count is now on the schedule (marked in ``due``)."""
    s_buf, a_buf, s2_buf, r_buf, t_buf, counts, kind, every = rec
    any_due = False
    for i in range(len(counts)):
        due[i] = False
        if active[i]:
            c = counts[i]
            s_buf[i, c] = s[i]
            a_buf[i, c] = applied[i]
            s2_buf[i, c] = s2[i]
            r_buf[i, c], t_buf[i, c] = r[i], terminated[i]
            counts[i] = c = c + 1
            due[i] = (c & (c - 1)) == 0 if kind == 0 else c % every == 0
            any_due |= due[i]
    return any_due


@numba.njit(cache=True, nogil=True)
def _pull(pull, learners, n_features, active, lazy):  # pragma: no cover - compiled
    """:class:`~armrl.rl.hooks.Pull`'s step (eq. 6.6) on the active learners with a
    target: their count k and pull count advance; a deferred learner's weights wait
    (:func:`_catch_up_rows`), the others move now, ``x + lambda (x_M - x)`` entry by entry, as
    numpy computes it."""
    on, k, theta_m, lam, critic_on, w_m, v_m = pull
    deferred, pulled = lazy[1], lazy[3]
    theta, w, v = learners[0].reshape(-1), learners[1].reshape(-1), learners[2]
    size = n_features * learners[0].shape[1]  # one learner's theta (and w) entries
    for i in range(len(on)):
        if not (active[i] and on[i]):
            continue
        k[i] += 1
        rate = lam[i, pulled[i]]
        pulled[i] += 1
        if deferred[i]:
            continue
        _toward(theta, theta_m.reshape(-1), i * size, size, rate)
        if critic_on[i]:
            _toward(w, w_m.reshape(-1), i * size, size, rate)
            _toward(v, v_m, i * n_features, n_features, rate)


# The deferred pull.  Eq. 6.6 moves every weight of a biased learner toward its target at
# every step, x <- x + lambda_k (x_M - x): O(F) per learner and step, where COPDAC-Q's own
# update touches the few features a state activates; streaming all of theta, w and v and
# their targets through the cache at every step made the library learners of Fig. 7.4
# 1.7x their plain pairs' wall time (docs/learner.md).  Between two of COPDAC-Q's touches
# an entry only undergoes pulls, whose composition from pull count s to p is
#     x_p = x_M + (x_s - x_M) * G_p / G_s,    G_p = prod_{q < p} (1 - lambda_q),
# so each entry records the pull count it is up to date with (its stamp) and is brought
# up to date when the step reads or writes it (the active features at s and s', the
# critic's listed traces) and, for all entries, before the episode returns to Python.
# The same arithmetic up to rounding (each entry's catch-up rounds once where the eager
# pull rounded at every step), so these learners differ from the numpy loop's in the last
# bits.  A learner whose lambdas are not all in [0, 1), or whose G would fall below
# DEFER_FLOOR within the call, keeps the eager pull.

DEFER_FLOOR = 1e-250
"""The smallest G_p the deferred pull divides by (far above the float64 underflow)."""


@numba.njit(cache=True, nogil=True)
def _deferred_pull(pull, n, rows):  # pragma: no cover - compiled
    """``(G, deferred, stamp, pulled)`` of a call: per learner ``G[i, p]`` (the product of
    its first p (1 - lambda)) and whether its pull is deferred, per weight row its stamp,
    per learner the pulls taken so far in the call."""
    on, lam = pull[0], pull[3]
    horizon = lam.shape[1] if len(on) else 0
    G, deferred = np.ones((len(on), horizon + 1)), np.zeros(len(on), np.bool_)
    for i in range(len(on)):
        low, high = 0.0, 0.0
        for p in range(horizon):
            low, high = min(low, lam[i, p]), max(high, lam[i, p])
            G[i, p + 1] = G[i, p] * (1.0 - lam[i, p])
        deferred[i] = on[i] and low >= 0.0 and high < 1.0 and G[i, horizon] > DEFER_FLOOR
    stamp = np.zeros(rows if deferred.any() else 0, np.int64)
    return G, deferred, stamp, np.zeros(n, np.int64)


@numba.njit(cache=True, nogil=True)
def _catch_up_rows(pull, learners, lazy, rows, count, base, which):  # pragma: no cover
    """For each deferred learner ``i`` in ``which``: its weight rows ``base[i] + rows[i,
    q]``, ``q < count[i]`` (theta, and w, v with a critic target), brought up to its pulls
    so far, in closed form.  (One loop over all of them: a call per row would pay the
    reference counts of every array it is given, 40x the row's arithmetic.)"""
    theta_m, critic_on, w_m, v_m = pull[2], pull[4], pull[5], pull[6]
    theta, w, v = learners[0], learners[1], learners[2]
    G, deferred, stamp, pulled = lazy
    for i in range(len(deferred)):
        if not (deferred[i] and which[i]):
            continue
        p = pulled[i]
        for q in range(count[i]):
            row = base[i] + rows[i, q]
            s = stamp[row]
            if s == p:
                continue
            stamp[row] = p
            f = G[i, p] / G[i, s]
            if f == 1.0:  # pulls of lambda 0 leave the entry as it is (as the eager pull)
                continue
            for c in range(theta.shape[1]):
                theta[row, c] = theta_m[row, c] + (theta[row, c] - theta_m[row, c]) * f
            if critic_on[i]:
                for c in range(w.shape[1]):
                    w[row, c] = w_m[row, c] + (w[row, c] - w_m[row, c]) * f
                v[row] = v_m[row] + (v[row] - v_m[row]) * f


@numba.njit(cache=True, nogil=True)
def _catch_up_step(pull, learners, lazy, idx, idx2, active):  # pragma: no cover - compiled
    """What COPDAC-Q's step reads or writes, brought up to date for the active deferred
    learners: the features at s' and the rows the critic's eligibility traces list (its
    step along them writes w and v there); those at s are already (before mu(s))."""
    if not lazy[1].any():
        return
    offset, m = learners[4], np.full(len(active), idx2.shape[1])
    _catch_up_rows(pull, learners, lazy, idx2, m, offset, active)
    if learners[8] > 0.0:  # traces (the flat rows they list)
        listed, n_listed = learners[3][2], learners[3][3]
        _catch_up_rows(pull, learners, lazy, listed, n_listed, np.zeros_like(offset), active)


@numba.njit(cache=True, nogil=True)
def _settle(pull, learners, lazy):  # pragma: no cover - compiled
    """Every row of each deferred learner that was pulled, brought up to date."""
    offset, pulled = learners[4], lazy[3]
    n_features = len(learners[0]) // len(offset)
    if lazy[1].any():
        rows = np.empty((len(offset), n_features), np.int64)
        rows[:] = np.arange(n_features)
        _catch_up_rows(pull, learners, lazy, rows, np.full(len(offset), n_features), offset,
                       pulled > 0)


@numba.njit(cache=True, nogil=True)
def _toward(x, target, start, count, rate):  # pragma: no cover - compiled
    """``x = x + rate * (target - x)`` in place on ``x[start:start + count]``."""
    for j in range(start, start + count):
        x[j] = x[j] + rate * (target[j] - x[j])


@numba.njit(cache=True, nogil=True)
def _outcomes(step, env, grid, table, offset, s, returns, steps, terminated, truncated
              ):  # pragma: no cover - compiled
    """Each episode ``i`` from ``s[i]`` to its end under the linear map at
    ``table[offset[i]:]`` (:func:`armrl.rl.basis._tile_value`): its undiscounted
    return of the environment's reward, its length and how it ended."""
    constants, low, high, values, max_steps = env
    g_low, g_scale, g_shift, g_top, g_strides, g_first = grid
    d_a = table.shape[1]
    tile = np.empty((1, len(g_first)), np.int64)
    act, applied, r_env = np.empty(d_a), np.empty(d_a), np.empty(1)
    for i in range(len(s)):
        x, x2 = s[i:i + 1].copy(), np.empty((1, s.shape[1]))
        running, t, ended, cut = 0.0, 0, False, False
        while not (ended or cut):
            _tile_value(x, 0, g_low, g_scale, g_shift, g_top, g_strides, g_first, table,
                        offset[i], tile, act)
            control_row(act, low, high, values, applied)
            ended = step(x[0], applied, constants, x2[0], r_env)
            running += r_env[0]
            t += 1
            cut = t >= max_steps and not ended
            x, x2 = x2, x
        returns[i], steps[i], terminated[i], truncated[i] = running, t, ended, cut
