"""Gymnasium's MuJoCo tasks stepped as a batch: one call into MuJoCo's rollout per step.

A wrapped Gymnasium environment steps one copy at a time through Python
(:class:`~armrl.envs.gym_adapter.LoopVectorEnv`).  For the tasks of
:data:`MUJOCO_TASKS` a batch instead hands every copy's simulator state and control to
``mujoco.rollout`` (its C thread pool: one chunk of copies per core, at least
:data:`ROWS_PER_THREAD` copies a chunk), then computes each task's
observation, reward and termination for all copies at once in numpy, as Gymnasium's
``step`` of that task computes them for one (``gymnasium/envs/mujoco/<task>_v5.py``):
the action written to ``ctrl`` as float32, ``frame_skip`` simulator steps, the
control cost in float32 (as Gymnasium's under NumPy 2).
Starts are the wrapped environment's own resets (and their ``"sampling"``
perturbations), drawn as the loop draws them.

The differences from the loop (docs/datasets.md): MuJoCo's rollout starts the
constraint solver of every control step from zero acceleration, where Gymnasium's loop
starts it from the previous step's (``qacc_warmstart``; the rollout hands none back).
Where no constraint is active the states are bit-identical; where one is (a joint
limit, a contact) they agree to the solver's tolerance, and chaotic contact dynamics
(HalfCheetah's feet) drift apart over an episode.  A task that reads body positions
(Reacher's fingertip) runs its last simulator step per copy in Python, where Gymnasium
reads them: ``data.xpos`` after the step, which the RK4 integrator leaves at its last
stage's state (millimetres from the final state's at full torques).  The batch is
deterministic: the same starts and actions give the same bytes for any batch size or
thread count.
"""

from __future__ import annotations

import atexit
import os
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from armrl.envs.core import VectorEnv
from armrl.trees.threads import available_cores

ROWS_PER_THREAD = 8
"""Copies per rollout chunk below which one more thread costs more than it gives."""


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
    process (a forked child makes its own: :func:`_forget_inherited_pools`) and closed at
    its exit."""
    if threads not in _POOLS:
        from mujoco import rollout
        _POOLS[threads] = rollout.Rollout(nthread=threads)
    return _POOLS[threads]


def _close_pools() -> None:
    for pool in _POOLS.values():
        pool.close()
    _POOLS.clear()


atexit.register(_close_pools)


def _forget_inherited_pools() -> None:
    """In a forked child: the parent's pools hold threads the child does not have, so
    destroying them there aborts or hangs; they are kept alive, unused, for good."""
    import ctypes
    for pool in _POOLS.values():
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(pool.rollout_))
    _POOLS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_inherited_pools)


class Simulator:
    """A task's model, its state layout, scratch simulator data, and the last simulator
    step of a task that reads body positions."""

    def __init__(self, task_env: Any, task: MujocoTask) -> None:
        import mujoco
        self.mujoco = mujoco
        self.model = model = task_env.model
        self.bodies = np.array([model.body(name).id for name in task.bodies], dtype=np.intp)
        self.names = task.bodies
        self.kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.size = mujoco.mj_stateSize(model, self.kind)
        self.qpos_at = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
        self.nq, self.nv = model.nq, model.nv
        state = mujoco.mjtState
        self.kind_with_control = self.kind | state.mjSTATE_WARMSTART | state.mjSTATE_CTRL
        self.warmstart_at = mujoco.mj_stateSize(  # the fields before warmstart: bit order
            model, int(self.kind) & (int(state.mjSTATE_WARMSTART) - 1))
        self.threads = available_cores()
        self.datas = [mujoco.MjData(model) for _ in range(self.threads)]
        """Scratch data of the rollout's threads (every call passes the states in)."""

    def state_of(self, data: Any) -> np.ndarray:
        out = np.empty(self.size)
        self.mujoco.mj_getState(self.model, data, out, self.kind)
        return out

    def qpos(self, state: np.ndarray) -> np.ndarray:
        return state[..., self.qpos_at:self.qpos_at + self.nq]

    def qvel(self, state: np.ndarray) -> np.ndarray:
        at = self.qpos_at + self.nq
        return state[..., at:at + self.nv]

    def rollout(self, states: np.ndarray, control: np.ndarray, frames: int,
                chunks: int) -> np.ndarray:
        """The states after ``frames`` simulator steps of each row under its control,
        split into ``chunks`` (more than 1: on the thread pool)."""
        n = len(states)
        out = np.empty((n, frames, self.size))
        threads = self.threads if chunks > 1 else 0
        _pool(threads).rollout(
            [self.model] * n, self.datas[:max(1, threads)], states,
            np.repeat(control[:, None, :], frames, axis=1), nstep=frames,
            skip_checks=True, state=out, sensordata=np.empty((n, frames, 0)),
            chunk_size=-(-n // chunks))
        return np.ascontiguousarray(out[:, -1])

    def last_frame(self, states: np.ndarray,
                   control: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """One simulator step of each row in Python, for the body positions Gymnasium
        reads after it (``data.xpos``: under RK4, its last stage's, not the final
        state's).  Its solver starts from zero acceleration, as the rollout's first
        simulator step does (Gymnasium's starts from the step before's)."""
        mj, model, data = self.mujoco, self.model, self.datas[0]
        n, cut = len(states), self.warmstart_at
        start = np.concatenate([states[:, :cut], np.zeros((n, self.nv)), control,
                                states[:, cut:]], axis=1)  # warmstart and ctrl set too
        after = np.empty_like(states)
        out = np.empty((n, len(self.bodies), 3))
        xpos, ids, kind, full = data.xpos, self.bodies, self.kind, self.kind_with_control
        for row, new, pos in zip(start, after, out, strict=True):
            mj.mj_setState(model, data, row, full)
            mj.mj_step(model, data)
            mj.mj_getState(model, data, new, kind)
            xpos.take(ids, axis=0, out=pos)
        return after, {name: out[:, k] for k, name in enumerate(self.names)}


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

    def reset(self, *, seed: int | None = None, mask: np.ndarray | None = None,
              start: str = "eval", state: np.ndarray | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        template = self._template
        if state is not None:
            template.given_start(np.asarray(state))  # refused: no state of a MuJoCo task
        starts = template.start_rows(self.rng, len(idx), start)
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
        control = action.astype(np.float64)
        frames = self._task_env.frame_skip - (len(task.bodies) > 0)  # the rollout's share
        chunks = max(1, min(sim.threads, self.n // ROWS_PER_THREAD))
        after = sim.rollout(self.physics, control, frames, chunks) if frames else self.physics
        xpos = {}
        if task.bodies:
            after, xpos = sim.last_frame(after, control)
        phys = Physics(sim.qpos(self.physics), sim.qpos(after), sim.qvel(after), xpos,
                       action, self._task_env)
        obs = task.observe(phys)
        terminated = task.terminated(obs)
        reward = np.asarray(task.reward(phys, obs, terminated), dtype=np.float64)
        self.elapsed += 1
        truncated = self.elapsed >= env.max_episode_steps  # as the loop's (Gymnasium's) flag
        self.done |= terminated | truncated
        self.physics, self.state = after, obs
        return obs, reward, terminated, truncated, applied
