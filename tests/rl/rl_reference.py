"""The numpy versions the learner's compiled loops replaced, kept as their references.

``tile_active``, ``sparse_values``, ``update_sparse``, ``arm_dynamics`` and
``arm_outcome`` are the numpy code of ``TileBasis.active``, the sparse branch of
``linear_values``, ``CopdacQ._update_sparse`` and the arm's ``dynamics`` and
``outcome`` before they were compiled.  The arm's compiled step does the same
arithmetic in the same order: the same bits.  The compiled loops sum
the active features in feature order; numpy's einsum sums them in the order of its
SIMD lanes and ``np.sum`` pairwise, so they agree to the last ulp or so.  With
``in_order=True`` the references sum in feature order too, and must then agree to the
bit.
"""

from __future__ import annotations

import numpy as np

from armrl.envs.arm import ArmEnv
from armrl.rl.basis import TileBasis
from armrl.rl.dpg import CopdacQ


def tile_active(basis: TileBasis, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The numpy ``TileBasis.active``."""
    u = (np.asarray(s, dtype=np.float64) - basis._low) * basis._scale
    tile = u[:, None, :] + basis._offset  # (n, T, d_s) in tile widths of each tiling
    np.fmax(tile, 0.0, out=tile)  # as TabularBasis.index: NaN goes to the first tile
    np.fmin(tile, basis._top.T, out=tile)
    idx = tile.astype(np.int64) @ basis._strides + basis._first
    return idx, np.ones(idx.shape)


def _in_order(x: np.ndarray) -> np.ndarray:
    """Sum over axis 1 from its first entry to its last."""
    total = x[:, 0]
    for j in range(1, x.shape[1]):
        total = total + x[:, j]
    return total


def sparse_values(table: np.ndarray, offset, idx: np.ndarray, weight: np.ndarray,
                  in_order: bool = False) -> np.ndarray:
    """The numpy ``sum_j weight[:, j] table[offset + idx[:, j]]`` (take + einsum)."""
    rows = table.take(np.asarray(offset)[..., None] + idx, axis=0)  # (n, m, ...)
    if in_order:
        return _in_order(weight.reshape(*weight.shape, *(1,) * (rows.ndim - 2)) * rows)
    return np.einsum("ij,ij...->i...", weight, rows)


def update_sparse(agent: CopdacQ, cells: tuple, a: np.ndarray, r: np.ndarray, cells2: tuple,
                  terminated: np.ndarray, active: np.ndarray,
                  in_order: bool = False) -> np.ndarray:
    """The numpy ``CopdacQ._update_sparse`` (three np.add.at scatters; fancy-index ``+=``
    where no feature repeats, as on tiles, is no faster)."""
    def total(x):  # (L, m, ...) -> (L, ...)
        return _in_order(x) if in_order else x.sum(axis=1)

    (idx, weight), (idx2, weight2) = cells, cells2
    m = idx.shape[1]
    at = agent._offset[:, None] + idx  # (L, m) flat rows
    theta, w = agent._theta.take(at, axis=0), agent._w.take(at, axis=0)  # (L, m, d_a)
    if in_order:
        mu, w_phi = total(weight[:, :, None] * theta), total(weight[:, :, None] * w)
    else:
        mu = np.einsum("ij,ijk->ik", weight, theta)
        w_phi = np.einsum("ij,ijk->ik", weight, w)  # w^T phi(s): (L, d_a)
    q = total((a - mu) * w_phi) + total(weight * agent._v.take(at))
    v2 = total(weight2 * agent._v.take(agent._offset[:, None] + idx2))
    bootstrap = np.where(terminated, 0.0, v2)  # no bootstrap at the end
    delta = np.where(active, r + agent.gamma * bootstrap - q, 0.0)
    agent.updates += active
    actor = active & (agent.updates > agent.actor_warmup)
    # scattered with np.add.at: right even if a state activated a feature twice
    step = (agent.alpha_theta / m * actor)[:, None] * w_phi  # eq. 2.13: w before its update
    np.add.at(agent._theta, at, weight[:, :, None] * step[:, None, :])
    if agent.clamp_theta:
        agent._theta[at] = np.clip(agent._theta[at], agent.low / m, agent.high / m)
    step = (agent.alpha_w / m * delta)[:, None] * (a - mu)
    np.add.at(agent._w, at, weight[:, :, None] * step[:, None, :])
    np.add.at(agent._v, at, (agent.alpha_v / m * delta)[:, None] * weight)
    return delta


def arm_dynamics(env: ArmEnv, s: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The numpy ``ArmEnv.dynamics``: eq. 3.1-3.4, then the state bounds."""
    x, xdot, f = s[:, 0], s[:, 1], a[:, 0]
    xddot = (f - env.resistance * xdot) / env.mass
    out = np.empty_like(s)
    xdot2 = np.add(xdot, xddot * env.dt, out=out[:, 1])
    x2 = np.add(xddot * (env.dt * env.dt / 2) + xdot2 * env.dt, x, out=out[:, 0])
    hit = (x2 <= env.x_min) | (x2 >= env.x_max)
    np.minimum(np.maximum(x2, env.x_min, out=x2), env.x_max, out=x2)
    np.minimum(np.maximum(xdot2, -env.xdot_max, out=xdot2), env.xdot_max, out=xdot2)
    xdot2[hit] = 0.0
    return out


def arm_outcome(env: ArmEnv, s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The numpy ``ArmEnv.outcome``."""
    terminated = ((np.abs(s2[:, 0] - env.goal) <= env.goal_tolerance)
                  & (np.abs(s2[:, 1]) <= env.velocity_tolerance))
    return terminated - 1.0, terminated


def step_bookkeeping(elapsed: np.ndarray, terminated: np.ndarray, max_steps: int,
                     done: np.ndarray) -> np.ndarray:
    """VectorEnv.step's bookkeeping as it was in numpy (in place; returns truncated)."""
    elapsed += 1
    truncated = (elapsed >= max_steps) & ~terminated
    done |= terminated | truncated
    return truncated
