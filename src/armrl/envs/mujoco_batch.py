"""Gymnasium's MuJoCo tasks stepped as a batch: one call into MuJoCo's rollout per step.

A wrapped Gymnasium environment steps one copy at a time through Python
(:class:`~armrl.envs.gym_adapter.LoopVectorEnv`).  For the tasks of
:data:`MUJOCO_TASKS` a batch instead hands every copy's simulator state and control to
``mujoco.rollout`` (its C thread pool, one thread per core), then computes each task's
observation, reward and termination for all copies at once in numpy, as Gymnasium's
``step`` of that task computes them for one (``gymnasium/envs/mujoco/<task>_v5.py``):
the action written to ``ctrl`` as float32, ``frame_skip`` simulator steps, positions of
bodies by forward kinematics at the step's final state.
Starts are the wrapped environment's own resets (and their ``"sampling"``
perturbations), drawn as the loop draws them.

One difference from the loop (docs/datasets.md): MuJoCo's rollout starts the constraint
solver of every control step from zero acceleration, where Gymnasium's loop starts it
from the previous step's (``qacc_warmstart``; the rollout returns no warmstart to hand
back).  Where no constraint is active the states are bit-identical; where one is (a
joint limit, a contact) they agree to the solver's tolerance, and chaotic contact
dynamics (HalfCheetah's feet) drift apart over an episode.  And Gymnasium reads body
positions from ``data.xpos`` after the step, which the RK4 integrator (InvertedPendulum,
Reacher) leaves at its last stage's state, about 1e-7 m from the step's final state where
the batch computes them.  The batch is deterministic:
the same starts and actions give the same bytes for any batch size or thread count.
"""

from __future__ import annotations

import atexit
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.envs.core import VectorEnv
from armrl.trees.threads import available_cores

ROWS_PER_THREAD = 8
"""Copies per rollout thread below which one more thread costs more than it gives."""


@dataclass(frozen=True)
class Physics:
    """One batch step's simulator arrays, each with a row per copy."""

    qpos_before: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    xpos: dict[str, np.ndarray]
    action: np.ndarray
    """The control as Gymnasium passes it (float32)."""
    task_env: Any
    """The wrapped task (``env.unwrapped``): its reward weights and options."""


@dataclass(frozen=True)
class MujocoTask:
    """What a task's ``step`` computes from the simulator, for many copies at once."""

    observe: Callable[[Physics], np.ndarray]
    reward: Callable[[Physics, np.ndarray, np.ndarray], np.ndarray]
    """``(physics, obs, terminated) -> reward``."""
    terminated: Callable[[np.ndarray], np.ndarray]
    bodies: tuple[str, ...] = ()
    """The bodies whose world positions the task reads."""


def _never(obs: np.ndarray) -> np.ndarray:
    return np.zeros(len(obs), dtype=bool)


def _control_cost(p: Physics, weight: float) -> np.ndarray:
    return weight * np.square(p.action).sum(axis=1)  # float32, as Gymnasium's


def _pendulum_obs(p: Physics) -> np.ndarray:
    return np.concatenate([p.qpos, p.qvel], axis=1)


def _pendulum_fell(obs: np.ndarray) -> np.ndarray:
    return ~np.isfinite(obs).all(axis=1) | (np.abs(obs[:, 1]) > 0.2)


def _reacher_vec(p: Physics) -> np.ndarray:
    return p.xpos["fingertip"] - p.xpos["target"]


def _reacher_obs(p: Physics) -> np.ndarray:
    theta = p.qpos[:, :2]
    return np.concatenate([np.cos(theta), np.sin(theta), p.qpos[:, 2:], p.qvel[:, :2],
                           _reacher_vec(p)[:, :2]], axis=1)


def _reacher_reward(p: Physics, obs: np.ndarray, terminated: np.ndarray) -> np.ndarray:
    dist = -np.sqrt(np.square(_reacher_vec(p)).sum(axis=1)) * p.task_env._reward_dist_weight
    return dist - _control_cost(p, p.task_env._reward_control_weight)


def _cheetah_obs(p: Physics) -> np.ndarray:
    skip = int(p.task_env._exclude_current_positions_from_observation)
    return np.concatenate([p.qpos[:, skip:], p.qvel], axis=1)


def _cheetah_reward(p: Physics, obs: np.ndarray, terminated: np.ndarray) -> np.ndarray:
    env = p.task_env
    velocity = (p.qpos[:, 0] - p.qpos_before[:, 0]) / env.dt
    return env._forward_reward_weight * velocity - _control_cost(p, env._ctrl_cost_weight)


MUJOCO_TASKS: dict[str, MujocoTask] = {
    "InvertedPendulum-v5": MujocoTask(
        _pendulum_obs, lambda p, obs, terminated: (~terminated).astype(np.float64),
        _pendulum_fell),
    "Reacher-v5": MujocoTask(_reacher_obs, _reacher_reward, _never,
                             bodies=("fingertip", "target")),
    "HalfCheetah-v5": MujocoTask(_cheetah_obs, _cheetah_reward, _never),
}
"""The MuJoCo tasks armrl steps as a batch; any other runs Gymnasium's loop."""


_POOLS: dict[int, Any] = {}
_SHARED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Per wrapped environment: its private copy for resets, that copy's task, the Simulator."""


def _pool(threads: int):
    """A rollout thread pool of ``threads`` threads (0: the calling thread), made once per
    process and closed at its exit."""
    if threads not in _POOLS:
        from mujoco import rollout
        if not _POOLS:
            atexit.register(_close_pools)
        _POOLS[threads] = rollout.Rollout(nthread=threads)
    return _POOLS[threads]


def _close_pools() -> None:
    for pool in _POOLS.values():
        pool.close()
    _POOLS.clear()


class Simulator:
    """A task's model, its state layout and the world positions of the bodies it reads."""

    def __init__(self, task_env: Any, task: MujocoTask) -> None:
        import mujoco
        self.mujoco = mujoco
        self.model = model = task_env.model
        self.bodies = {name: model.body(name).id for name in task.bodies}
        self.kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.size = mujoco.mj_stateSize(model, self.kind)
        self.qpos_at = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
        self.nq, self.nv = model.nq, model.nv
        self._scratch = mujoco.MjData(model)

    def state_of(self, data: Any) -> np.ndarray:
        out = np.empty(self.size)
        self.mujoco.mj_getState(self.model, data, out, self.kind)
        return out

    def qpos(self, state: np.ndarray) -> np.ndarray:
        return state[..., self.qpos_at:self.qpos_at + self.nq]

    def qvel(self, state: np.ndarray) -> np.ndarray:
        at = self.qpos_at + self.nq
        return state[..., at:at + self.nv]

    def positions(self, states: np.ndarray) -> dict[str, np.ndarray]:
        """The bodies' world positions ``(n, 3)`` at each state (forward kinematics)."""
        if not self.bodies:
            return {}
        model, data, kind = self.model, self._scratch, self.kind
        set_state, kinematics = self.mujoco.mj_setState, self.mujoco.mj_kinematics
        xpos, ids = data.xpos, np.fromiter(self.bodies.values(), dtype=np.intp)
        out = np.empty((len(states), len(ids), 3))
        for state, row in zip(states, out, strict=True):
            set_state(model, data, state, kind)
            kinematics(model, data)
            xpos.take(ids, axis=0, out=row)
        return {name: out[:, k] for k, name in enumerate(self.bodies)}


class MujocoVectorEnv(VectorEnv):
    """The batch form of a wrapped MuJoCo task of :data:`MUJOCO_TASKS`: ``n`` copies
    stepped by one rollout call per step (module docstring).

    Starts come from one private copy of the wrapped environment (one per ``env``, shared
    by its batches, which always reset it with a seed), reset as
    :class:`~armrl.envs.gym_adapter.LoopVectorEnv` resets each of its copies (the same
    seeds from ``rng``), so both forms start from the same states.
    """

    def __init__(self, env: Any, n: int, rng: np.random.Generator | None = None) -> None:
        super().__init__(env, n, rng)
        if env not in _SHARED:
            template = type(env)(env.env_id, **env.params)
            task_env = template.gym_env.unwrapped
            _SHARED[env] = (template, task_env, Simulator(task_env, MUJOCO_TASKS[env.env_id]))
        self._template, self._task_env, self._sim = _SHARED[env]
        self._task = MUJOCO_TASKS[env.env_id]
        self.physics = np.zeros((n, self._sim.size))
        threads = min(available_cores(), n // ROWS_PER_THREAD)
        self._threads = threads if threads > 1 else 0  # 0: rollout on the calling thread
        self._datas = [self._sim.mujoco.MjData(self._sim.model)
                       for _ in range(max(1, self._threads))]

    def reset(self, *, seed: int | None = None, mask: np.ndarray | None = None,
              start: str = "eval", state: np.ndarray | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        template = self._template
        template.start_box(start)  # validates the word
        if state is not None:
            template.given_start(np.asarray(state))  # refused: no state of a MuJoCo task
        starts = list(template.draw_starts(self.rng, len(idx))) if start == "sampling" \
            else [None] * len(idx)
        self.state = self.state.copy()  # not in place: the last step returned this array
        self.physics = self.physics.copy()
        for i, obs in zip(idx, starts, strict=True):
            self.state[i] = template.start_at(int(self.rng.integers(2**31 - 1)), obs)
            self.physics[i] = self._sim.state_of(self._task_env.data)
        self.elapsed[idx] = 0
        self.done[idx] = False
        return self.state.copy()

    def subset(self, keep: np.ndarray) -> MujocoVectorEnv:
        out = MujocoVectorEnv(self.env, int(np.count_nonzero(keep)), self.rng)
        out.state, out.physics = self.state[keep], self.physics[keep]
        out.elapsed, out.done = self.elapsed[keep], self.done[keep]
        return out

    def step(self, actions: np.ndarray):
        env, sim, task = self.env, self._sim, self._task
        applied = env.control(np.asarray(actions, dtype=np.float64).reshape(self.n, -1))
        action = applied.astype(self._task_env.action_space.dtype)
        frames = self._task_env.frame_skip
        control = np.repeat(action.astype(np.float64)[:, None, :], frames, axis=1)
        states = np.empty((self.n, frames, sim.size))
        _pool(self._threads).rollout(
            [sim.model] * self.n, self._datas, self.physics, control, nstep=frames,
            skip_checks=True, state=states, sensordata=np.empty((self.n, frames, 0)),
            chunk_size=-(-self.n // max(1, self._threads)))
        after = np.ascontiguousarray(states[:, -1])
        phys = Physics(sim.qpos(self.physics), sim.qpos(after), sim.qvel(after),
                       sim.positions(after), action, self._task_env)
        obs = task.observe(phys)
        terminated = task.terminated(obs)
        reward = np.asarray(task.reward(phys, obs, terminated), dtype=np.float64)
        self.elapsed += 1
        truncated = ~terminated & (self.elapsed >= env.max_episode_steps)
        self.done |= terminated | truncated
        self.physics, self.state = after, obs
        return obs, reward, terminated, truncated, applied
