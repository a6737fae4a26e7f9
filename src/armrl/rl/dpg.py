"""COPDAC-Q deterministic policy gradient on a linear basis (Silver et al. 2014; thesis
eq. 2.11-2.13, docs/design.md §8), for many learners in lockstep.

Per learner, with phi(s) the basis's sparse features of s (so grad_theta mu(s) =
phi(s); the thesis's one-hot cell, or tile coding, :mod:`armrl.rl.basis`):

    mu(s)    = theta^T phi(s)                                   linear policy
    Q(s, a)  = (a - mu(s))^T (w^T phi(s)) + v^T phi(s)          compatible critic + baseline
    a        = mu(s) + sigma * N(0, 1)                          exploration (behaviour policy)
    delta    = r + gamma * V(s') * (1 - terminated) - Q(s, a)   Q(s', mu(s')) = V(s')
    theta   += alpha_theta * phi(s) (phi(s)^T w)                eq. 2.13 (with w before its update)
    w       += alpha_w * delta * phi(s) (a - mu(s))             eq. 2.12
    v       += alpha_v * delta * phi(s)

Beyond the thesis, ``actor_warmup`` holds the actor still for each learner's first
that many updates while the critic learns (eq. 2.13 is skipped; eq. 2.12 and the
baseline are not): a zero critic's first estimates are noise, and they pull a learner
that starts from a good policy (gradient biasing, Fig. 6.1) away from it.

On a basis of ``n_active`` active features per state the three step sizes are divided
by ``n_active`` (Sutton & Barto 2018 §9.5.4): with weight-1 features an update then
moves mu(s), Q(s, a) and V(s) as far as it does on the one-hot grid, so one setting
means the same on every basis (the tabular basis has ``n_active = 1``: unchanged).

``a`` is the exploratory action *before* the environment clips it (docs/design.md
§8.4: the clipped one biases ``a - mu(s)`` when mu saturates, and theta runs
away); theta is clamped to the action bounds divided by ``n_active``, so that
mu(s), a sum of ``n_active`` weight-1 entries, stays inside the bounds at every state
(the tabular basis: theta itself clamped to the bounds, as in the thesis).  Truncation
is not termination: a truncated step still bootstraps.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from armrl.rl.basis import Basis, TabularBasis, linear_values

TRACE_FLOOR = 1e-4
"""An eligibility trace below this is cut to zero (a visit adds the feature's weight, 1 on
the one-hot grid and tiles; at gamma lambda = 0.7 a trace falls below it 26 steps on)."""

class CopdacQ:
    """The weights of ``n_learners`` COPDAC-Q learners on one basis.

    Learner l's weights of feature f are row ``l * F + f`` of flat views, so one index
    reaches every (learner, feature); a step's features are what :meth:`encode` returns
    (the tabular basis's cells, ``(L,)``; else ``active``'s ``(idx, weight)``).

    Attributes
    ----------
    theta, w : (n_learners, n_features, d_a) actor and critic weights.
    v : (n_learners, n_features) baseline weights.
    updates : (n_learners,) updates each learner has made (``actor_warmup`` counts them).
    """

    def __init__(self, basis: Basis, n_learners: int, action_low: np.ndarray,
                 action_high: np.ndarray, *, gamma: float, alpha_theta: float, alpha_w: float,
                 alpha_v: float, clamp_theta: bool = True, actor_warmup: int = 0,
                 trace_decay: float = 0.0, natural: bool = False) -> None:
        self.basis = basis
        d_a = len(action_low)
        self.theta = np.zeros((n_learners, basis.n_features, d_a))
        self.w = np.zeros_like(self.theta)
        self.v = np.zeros((n_learners, basis.n_features))
        self.gamma, self.alpha_theta, self.alpha_w, self.alpha_v = gamma, alpha_theta, \
            alpha_w, alpha_v
        self.low, self.high = np.asarray(action_low), np.asarray(action_high)
        self.actor_warmup = actor_warmup
        self.updates = np.zeros(n_learners, dtype=np.int64)  # each learner's updates so far
        self._offset = np.arange(n_learners) * basis.n_features
        # flat views: one index per (learner, cell) is cheaper than two on the hot path
        self._theta = self.theta.reshape(-1, d_a)
        self._w = self.w.reshape(-1, d_a)
        self._v = self.v.reshape(-1)
        self.trace_decay = trace_decay
        self.natural = natural  # the actor steps along w itself (the natural gradient)
        # eligibility traces (trace_decay > 0) run in the sparse kernel on every basis
        self._one_hot = isinstance(basis, TabularBasis) and trace_decay == 0.0
        self._traces = _empty_traces(n_learners if trace_decay > 0.0 else 0,
                                     basis.n_features, d_a)
        # theta's clamp (Basis.clamp_divisor): on the grids mu(s), a sum of n_active
        # weight-1 entries, stays inside the bounds; the linear basis has none
        self.clamp_theta = clamp_theta and basis.clamp_divisor is not None
        self._bounds = np.stack([self.low, self.high]) / (basis.clamp_divisor or 1)
        # the features each action reads (a basis with action groups); theta stays 0
        # elsewhere: the actor step skips those entries and a biasing target has none
        mask = getattr(basis, "action_mask", lambda d: None)(d_a)
        self._masked = mask is not None
        self._reads = mask if self._masked else np.ones((1, d_a), dtype=bool)

    def start_episode(self) -> None:
        """A new learning episode: the eligibility traces start at zero."""
        e_v, e_w, _, n_listed, position = self._traces
        e_v[:], e_w[:], n_listed[:], position[:] = 0.0, 0.0, 0, -1

    def finite(self) -> np.ndarray:
        """(n_learners,) True where every weight of the learner (theta, w, v) is finite:
        a learner whose step sizes are too large overflows to inf, then NaN."""
        return (np.isfinite(self.theta).all(axis=(1, 2)) & np.isfinite(self.w).all(axis=(1, 2))
                & np.isfinite(self.v).all(axis=1))

    def stop(self, learners: np.ndarray) -> None:
        """Zero the weights of ``learners`` (a mask): a diverged learner then acts and is
        evaluated without NaNs while the caller keeps it out of updates and results."""
        self.theta[learners], self.w[learners], self.v[learners] = 0.0, 0.0, 0.0

    def feasible(self, theta: np.ndarray) -> np.ndarray:
        """``theta`` (..., F, d_a) inside the set the update keeps theta in: clamped to the
        action bounds / ``basis.clamp_divisor`` (if clamping; a biasing target, eq. 6.6, then pulls
        theta along a segment that stays inside it), and 0 where an action reads no feature
        (:meth:`GroupTileBasis.action_mask`)."""
        theta = np.clip(theta, *self._bounds) if self.clamp_theta else theta
        return np.where(self._reads, theta, 0.0) if self._masked else theta

    def encode(self, s: np.ndarray) -> Any:
        """The features of states ``(L, d_s)``, one row per learner, as :meth:`update`
        takes them."""
        return self.basis.index(s) if self._one_hot else self.basis.active(s)

    def mu(self, cells: Any, learners: np.ndarray | None = None) -> np.ndarray:
        """Deterministic actions ``(n, d_a)`` of the given learners (default: one row
        per learner) at the given features (:meth:`encode`)."""
        rows = self._offset if learners is None else learners * self.basis.n_features
        if self._one_hot:
            return self._theta.take(rows + cells, axis=0)
        idx, weight = cells
        out = np.empty((len(idx), self._theta.shape[1]))
        mu_rows(self._theta, self.basis.n_features, rows, idx, weight, out)
        return out

    def act(self, s: np.ndarray) -> np.ndarray:
        """mu(s) of each learner at its own state (row l: learner l)."""
        return linear_values(self.basis, self._theta, s, self._offset)

    def update(self, cells: Any, a: np.ndarray, r: np.ndarray, cells2: Any,
               terminated: np.ndarray, active: np.ndarray) -> np.ndarray:
        """One COPDAC-Q step for every learner (inactive ones unchanged); returns delta.

        Parameters
        ----------
        cells, cells2 : the features of s and s' (:meth:`encode`; the tabular basis's
            (L,) cells).
        a : (L, d_a) exploratory actions before clipping.
        r : (L,) rewards; terminated : (L,) no bootstrap where True.
        active : (L,) learners whose episode is still running.
        """
        if not self._one_hot:
            return self._update_sparse(cells, a, r, cells2, terminated, active)
        at, at2 = self._offset + cells, self._offset + cells2
        mu, w = self._theta.take(at, axis=0), self._w.take(at, axis=0)
        q = ((a - mu) * w).sum(axis=1) + self._v.take(at)
        bootstrap = np.where(terminated, 0.0, self._v.take(at2))  # no bootstrap at the end
        delta = np.where(active, r + self.gamma * bootstrap - q, 0.0)
        self.updates += active
        actor = active & (self.updates > self.actor_warmup)
        theta = mu + (self.alpha_theta * actor)[:, None] * w  # eq. 2.13: w before its update
        if self.clamp_theta:
            np.clip(theta, self.low, self.high, out=theta)
        self._theta[at] = theta
        self._w[at] = w + (self.alpha_w * delta)[:, None] * (a - mu)
        self._v[at] += self.alpha_v * delta
        return delta

    def _update_sparse(self, cells: tuple, a: np.ndarray, r: np.ndarray, cells2: tuple,
                       terminated: np.ndarray, active: np.ndarray) -> np.ndarray:
        """:meth:`update` on ``n_active`` weighted features: the same step, with phi(s)
        the weighted active features and the step sizes divided by ``n_active``.

        Compiled (:func:`sparse_step`): 20 arm learners on 8 tilings update 11x faster
        than with numpy's take / einsum / np.add.at, 21 us against 240 (``bench/learn.py``;
        fancy-index ``+=`` instead of np.add.at is no faster)."""
        (idx, weight), (idx2, weight2) = cells, cells2
        delta = np.empty(len(idx))
        sparse_step(self.kernel_args(idx.shape[1]), idx, weight, idx2, weight2,
                    np.asarray(a, dtype=np.float64), np.asarray(r, dtype=np.float64),
                    terminated, active, delta)
        return delta

    def kernel_args(self, m: int) -> tuple:
        """The learners' weights, traces and settings as :func:`sparse_step` takes them,
        the step sizes divided by the ``m`` features a state activates (the arrays
        themselves: the kernel updates them in place)."""
        return (self._theta, self._w, self._v, self._traces, self._offset, self.updates,
                self._bounds, self.gamma, self.trace_decay, self.alpha_theta / m,
                self.alpha_w / m, self.alpha_v / m, self.actor_warmup, self.clamp_theta,
                self._reads, self._masked, self.natural)


@numba.njit(cache=True, nogil=True)
def sparse_step(learners, idx, weight, idx2, weight2, a, r, terminated, active, delta
                ):  # pragma: no cover
    """:meth:`CopdacQ.update`'s loop on a sparse basis, learner by learner (their rows are
    disjoint, so this is numpy's order: every read before any write, then theta (clamped),
    w, v; np.add.at's too where a state activates a feature twice).  Sums run in feature
    order (:func:`mu_rows`'s; numpy's einsum and pairwise np.sum orders differ in the last
    ulp).  With ``trace_decay`` > 0 the critic's step runs along
    its eligibility ``traces`` (:func:`_empty_traces`) instead of phi(s) alone.
    ``learners``: :meth:`CopdacQ.kernel_args`."""
    (theta, w, v, traces, offset, updates, bounds, gamma, trace_decay, alpha_theta, alpha_w,
     alpha_v, warmup, clamp, reads, masked, natural) = learners
    n_features = len(theta) // len(offset)
    d_a = theta.shape[1]
    mu, w_phi = np.empty(d_a), np.empty(d_a)
    for i in range(len(idx)):
        o = offset[i]
        _check_features(idx[i], idx2[i], n_features)
        td = _td_error(theta, w, v, o, idx[i], weight[i], idx2[i], weight2[i], a[i], r[i],
                       terminated[i], gamma, mu, w_phi)
        delta[i] = td if active[i] else 0.0
        updates[i] += active[i]
        _actor_step(theta, w, o, idx[i], weight[i], w_phi,
                    alpha_theta * (active[i] and updates[i] > warmup), bounds, clamp, reads,
                    masked, natural)
        if trace_decay > 0.0:
            if active[i]:
                _trace_critic_step(w, v, traces, i, o, idx[i], weight[i], a[i], mu,
                                   gamma * trace_decay, alpha_w * delta[i], alpha_v * delta[i])
        else:
            _critic_step(w, v, o, idx[i], weight[i], a[i], mu, alpha_w * delta[i],
                         alpha_v * delta[i])


@numba.njit(cache=True, nogil=True)
def mu_rows(theta, n_features, rows, idx, weight, out):  # pragma: no cover - compiled
    """``out[i] = sum_j weight[i, j] theta[rows[i] + idx[i, j]]``: mu(s) of each row's
    learner (its weights from row ``rows[i]``), summed in feature order as
    :func:`_td_error` sums it (the learners' compiled episodes, :mod:`armrl.rl.fused`,
    and :meth:`CopdacQ.mu` give the same bits)."""
    for i in range(len(idx)):
        _check_features(idx[i], idx[i], n_features)
        for k in range(out.shape[1]):
            total = weight[i, 0] * theta[rows[i] + idx[i, 0], k]
            for j in range(1, idx.shape[1]):
                total += weight[i, j] * theta[rows[i] + idx[i, j], k]
            out[i, k] = total


@numba.njit(cache=True, nogil=True)
def _check_features(idx, idx2, n_features):  # pragma: no cover
    """An active feature outside the basis would write another learner's weights."""
    inside = True
    for j in range(len(idx)):
        inside &= 0 <= idx[j] < n_features
    for j in range(len(idx2)):
        inside &= 0 <= idx2[j] < n_features
    if not inside:
        raise IndexError("CopdacQ: an active feature outside the basis")


@numba.njit(cache=True, nogil=True)
def _td_error(theta, w, v, o, idx, weight, idx2, weight2, a, r, terminated, gamma, mu,
              w_phi):  # pragma: no cover
    """Eq. 2.11's delta = r + gamma V(s') - Q(s, a) of one learner, with
    Q(s, a) = (a - mu(s))^T (phi(s)^T w) + V(s); fills ``mu`` and ``w_phi``."""
    d_a, m, m2 = len(mu), len(idx), len(idx2)
    for k in range(d_a):
        mu[k] = weight[0] * theta[o + idx[0], k]
        w_phi[k] = weight[0] * w[o + idx[0], k]  # w^T phi(s)
        for j in range(1, m):
            mu[k] += weight[j] * theta[o + idx[j], k]
            w_phi[k] += weight[j] * w[o + idx[j], k]
    q = (a[0] - mu[0]) * w_phi[0]
    for k in range(1, d_a):
        q += (a[k] - mu[k]) * w_phi[k]
    v_s, v_s2 = weight[0] * v[o + idx[0]], weight2[0] * v[o + idx2[0]]
    for j in range(1, m):
        v_s += weight[j] * v[o + idx[j]]
    for j in range(1, m2):
        v_s2 += weight2[j] * v[o + idx2[j]]
    q += v_s
    bootstrap = 0.0 if terminated else v_s2  # no bootstrap at the end
    return r + gamma * bootstrap - q


@numba.njit(cache=True, nogil=True)
def _actor_step(theta, w, o, idx, weight, w_phi, actor, bounds, clamp, reads, masked,
                natural):  # pragma: no cover
    """Eq. 2.13: theta += alpha_theta phi(s) phi(s)^T w (w before its update), clamped;
    ``natural``: theta += alpha_theta w on the active features (the natural gradient,
    Silver et al. 2014 §4.3: with compatible features the Fisher metric's inverse turns
    phi phi^T w into w); ``masked``: only where action k reads feature f
    (``reads[f, k]``)."""
    for k in range(theta.shape[1]):
        step = actor * w_phi[k]
        for j in range(len(idx)):
            if masked and not reads[idx[j], k]:
                continue
            if natural:
                theta[o + idx[j], k] += actor * w[o + idx[j], k]
            else:
                theta[o + idx[j], k] += weight[j] * step
        if clamp:  # np.clip's: NaN stays NaN
            for j in range(len(idx)):
                f = o + idx[j]
                if theta[f, k] < bounds[0, k]:
                    theta[f, k] = bounds[0, k]
                elif theta[f, k] > bounds[1, k]:
                    theta[f, k] = bounds[1, k]


@numba.njit(cache=True, nogil=True)
def _critic_step(w, v, o, idx, weight, a, mu, alpha_w_delta, alpha_v_delta):  # pragma: no cover
    """Eq. 2.12 on phi(s): w += alpha_w delta phi(s) (a - mu(s)), v += alpha_v delta phi(s)."""
    for k in range(w.shape[1]):
        step = alpha_w_delta * (a[k] - mu[k])
        for j in range(len(idx)):
            w[o + idx[j], k] += weight[j] * step
    for j in range(len(idx)):
        v[o + idx[j]] += alpha_v_delta * weight[j]


def _empty_traces(n_learners: int, n_features: int, d_a: int) -> tuple:
    """Zero eligibility traces of ``n_learners``: ``e_v`` (L F,) and ``e_w`` (L F, d_a) by
    flat (learner, feature) row; ``listed`` (L, F) the rows whose traces are non-zero, the
    first ``n_listed`` (L,) of each learner's; ``position`` (L F,) each row's place there
    (-1: not listed).  A learner's trace touches the few features of its recent states,
    so a step visits those, not all F."""
    rows = n_learners * n_features
    return (np.zeros(rows), np.zeros((rows, d_a)), np.zeros((n_learners, n_features), np.int64),
            np.zeros(n_learners, np.int64), np.full(rows, -1, np.int64))


@numba.njit(cache=True, nogil=True)
def _trace_critic_step(w, v, traces, i, o, idx, weight, a, mu, decay, alpha_w_delta,
                       alpha_v_delta):  # pragma: no cover
    """Eq. 2.12 along accumulating traces (TD(lambda), Sutton & Barto 2018 §12.2) of
    learner ``i`` (rows from ``o``): e <- gamma lambda e + grad, then w += alpha_w delta
    e_w and v += alpha_v delta e_v.  A trace decayed below :data:`TRACE_FLOOR` is cut to
    zero and unlisted."""
    e_v, e_w, listed, n_listed, position = traces
    d_a = w.shape[1]
    p = 0
    while p < n_listed[i]:  # decay, unlisting the traces that fall below the floor
        f = listed[i, p]
        e_v[f] *= decay
        for k in range(d_a):
            e_w[f, k] *= decay
        if abs(e_v[f]) < TRACE_FLOOR:
            e_v[f] = 0.0
            for k in range(d_a):
                e_w[f, k] = 0.0
            last = n_listed[i] - 1  # the last listed row takes its place
            listed[i, p], position[listed[i, last]] = listed[i, last], p
            position[f] = -1
            n_listed[i] = last
        else:
            p += 1
    for j in range(len(idx)):
        f = o + idx[j]
        if position[f] < 0:
            position[f], listed[i, n_listed[i]] = n_listed[i], f
            n_listed[i] += 1
        e_v[f] += weight[j]
        for k in range(d_a):
            e_w[f, k] += weight[j] * (a[k] - mu[k])
    for p in range(n_listed[i]):
        f = listed[i, p]
        v[f] += alpha_v_delta * e_v[f]
        for k in range(d_a):
            w[f, k] += alpha_w_delta * e_w[f, k]
