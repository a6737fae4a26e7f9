"""COPDAC-Q deterministic policy gradient on a tabular basis (Silver et al. 2014; thesis
eq. 2.11-2.13, docs/design.md §8), for many learners in lockstep.

Per learner, with phi(s) the one-hot cell of s (so grad_theta mu(s) = phi(s)):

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

``a`` is the exploratory action *before* the environment clips it (docs/design.md
§8.4: the clipped one biases ``a - mu(s)`` when mu saturates, and theta runs
away); theta is clamped to the action bounds.  Truncation is not
termination: a truncated step still bootstraps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.params import Interval
from armrl.rl.basis import TabularBasis


@dataclass(frozen=True)
class DPGParams:
    """COPDAC-Q settings; ``None`` takes the domain's registered default (docs/design.md §8.3).

    Attributes
    ----------
    gamma : discount (default: the domain's).
    alpha_theta : actor step size (default: the domain's).
    alpha_w : critic step size (default: the domain's).
    alpha_v : baseline step size (default: the domain's).
    sigma : standard deviation of the Gaussian exploration noise (default: the domain's).
    bins : bins per state dimension of the tabular basis (default: the domain's).
    clamp_theta : keep theta inside the action bounds.
    """

    gamma: float | None = None
    alpha_theta: float | None = None
    alpha_w: float | None = None
    alpha_v: float | None = None
    sigma: float | None = None
    bins: tuple[int, ...] | None = None
    clamp_theta: bool = True

    constraints: ClassVar = {"gamma": Interval(0.0, 1.0), "alpha_theta": Interval(0.0),
                             "alpha_w": Interval(0.0), "alpha_v": Interval(0.0),
                             "sigma": Interval(0.0)}

    def resolve(self, env: ArmrlEnv) -> dict[str, Any]:
        """Every setting, with the domain's defaults filled in."""
        out = {**env.dpg_defaults(), "gamma": env.gamma}
        for key in ("gamma", "alpha_theta", "alpha_w", "alpha_v", "sigma", "bins"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if len(out["bins"]) != len(env.state_names):
            raise ParameterError(f"bins: need one entry per state dimension "
                                 f"{env.state_names}, got {list(out['bins'])}")
        out["bins"] = tuple(int(b) for b in out["bins"])
        out["clamp_theta"] = self.clamp_theta
        return out


class CopdacQ:
    """The weights of ``n_learners`` COPDAC-Q learners on one tabular basis.

    Attributes
    ----------
    theta, w : (n_learners, n_features, d_a) actor and critic weights.
    v : (n_learners, n_features) baseline weights.
    updates : (n_learners,) updates each learner has made (``actor_warmup`` counts them).
    """

    def __init__(self, basis: TabularBasis, n_learners: int, action_low: np.ndarray,
                 action_high: np.ndarray, *, gamma: float, alpha_theta: float, alpha_w: float,
                 alpha_v: float, clamp_theta: bool = True, actor_warmup: int = 0) -> None:
        self.basis = basis
        d_a = len(action_low)
        self.theta = np.zeros((n_learners, basis.n_features, d_a))
        self.w = np.zeros_like(self.theta)
        self.v = np.zeros((n_learners, basis.n_features))
        self.gamma, self.alpha_theta, self.alpha_w, self.alpha_v = gamma, alpha_theta, \
            alpha_w, alpha_v
        self.low, self.high = np.asarray(action_low), np.asarray(action_high)
        self.clamp_theta = clamp_theta
        self.actor_warmup = actor_warmup
        self.updates = np.zeros(n_learners, dtype=np.int64)  # each learner's updates so far
        self._offset = np.arange(n_learners) * basis.n_features
        # flat views: one index per (learner, cell) is cheaper than two on the hot path
        self._theta = self.theta.reshape(-1, d_a)
        self._w = self.w.reshape(-1, d_a)
        self._v = self.v.reshape(-1)

    def mu(self, cells: np.ndarray, learners: np.ndarray | None = None) -> np.ndarray:
        """Deterministic actions ``(n, d_a)`` of the given learners (default: one row
        per learner) in the given cells."""
        rows = self._offset if learners is None else learners * self.basis.n_features
        return self._theta.take(rows + cells, axis=0)

    def update(self, cells: np.ndarray, a: np.ndarray, r: np.ndarray, cells2: np.ndarray,
               terminated: np.ndarray, active: np.ndarray) -> np.ndarray:
        """One COPDAC-Q step for every learner (inactive ones unchanged); returns delta.

        Parameters
        ----------
        cells, cells2 : (L,) basis cells of s and s'.
        a : (L, d_a) exploratory actions before clipping.
        r : (L,) rewards; terminated : (L,) no bootstrap where True.
        active : (L,) learners whose episode is still running.
        """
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
