"""Run any Gymnasium environment with Box spaces through armrl's stages.

gymnasium is optional: it is imported here only, when ``make_env("gym:<id>")``
is called.
"""

from __future__ import annotations

import math
import re
import warnings
from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv, VectorEnv
from armrl.envs.gym_tasks import GYM_TASKS
from armrl.envs.mujoco_batch import MUJOCO_TASKS, MujocoVectorEnv
from armrl.envs.spaces import Box
from armrl.errors import ArmrlWarning, ParameterError
from armrl.params import Choice, Interval, coerce

_ADAPTER_KEYS = {"gamma": 0.99, "success": "auto"}
LINEAR_STEPS = {"alpha_theta": 0.03, "alpha_w": 0.3}
"""The linear basis's step sizes on a wrapped task (divided by its d + 1 active features,
as every basis's are; the generic 0.003 / 0.1 learned nothing on InvertedPendulum-v5).
The actor ten times slower than the critic: ``bench/gym_mujoco.py``, 20 learners x 500
cycles, 3 seeds, the learners' last 20 cycles with alpha_theta 0.03 against 0.3:
InvertedPendulum-v5 155.3 +- 21.2 against 7.3 +- 1.3, Reacher-v5 -11.4 +- 0.4 against
-59.0 +- 7.3 (Gymnasium's loop; on the batched stepping 161.4 +- 11.9 and -11.2 +- 0.1 at
0.03: docs/learner.md)."""
MUJOCO_SPREAD = (0.1, 0.5)
"""A MuJoCo task's ``"sampling"`` starts: its own reset, then every qpos moved by up to
0.1 and every qvel by up to 0.5 (uniformly; radians or metres, and per second): wider
than the tasks' reset noise (0.01 to 0.1), as the built-in domains' sampling starts are
wider than their evaluation starts (docs/datasets.md)."""
SUCCESS_WORDS = ("auto", "terminated", "truncated", "none")
_INT = re.compile(r"[+-]?\d+")


def mujoco_warnings_once() -> None:
    """Route MuJoCo's own warnings (printed by its C library to stderr, one per model it
    compiles: HalfCheetah-v5's file warns of a deprecated attribute for every copy) to
    one :class:`ArmrlWarning` per kind of message; a handler set by someone else is kept."""
    try:
        import mujoco
    except ImportError:
        return
    if mujoco.get_mju_user_warning() is not None:
        return
    seen: set[str] = set()

    def warn(text: str) -> None:
        kind = re.sub(r"-?\d[\d.eE+-]*", "#", text)  # the same warning at another time or DOF
        if kind not in seen:
            seen.add(kind)
            warnings.warn(f"MuJoCo: {text}", ArmrlWarning, stacklevel=2)

    mujoco.set_mju_user_warning(warn)


def typed_value(value: Any) -> Any:
    """A ``gymnasium.make`` keyword value: a command-line string read as an int
    (``"50"``), a finite float (``"9.81"``), a bool (``true`` / ``false``) or None
    (``none`` / ``null``), else kept as a string; any other value as it is."""
    if not isinstance(value, str):
        return value
    word = value.strip()
    if _INT.fullmatch(word):
        return int(word)
    if word.lower() in ("true", "false"):
        return word.lower() == "true"
    if word.lower() in ("none", "null"):
        return None
    try:
        number = float(word)
    except ValueError:
        return value
    return number if math.isfinite(number) else value


class GymnasiumEnv(ArmrlEnv):
    """A Gymnasium environment behind armrl's environment contract.

    Description
        The wrapped environment, stepped through armrl's API; its batch form
        steps ``n`` copies in a Python loop, or for the MuJoCo tasks of
        :data:`~armrl.envs.mujoco_batch.MUJOCO_TASKS` all at once through MuJoCo's
        rollout.  What armrl knows of some ids beyond
        their spaces (:data:`armrl.envs.gym_tasks.GYM_TASKS`: Pendulum-v1,
        MountainCarContinuous-v0) adds their true reward, starts and success.

    Action Space
        The wrapped ``Box`` action space, flattened; actions are clipped to it.

    Observation Space
        The wrapped ``Box`` observation space, flattened and read as float64,
        named ``o0, o1, ...`` (units: the wrapped environment's).

    Rewards
        The wrapped environment's reward.  ``outcome`` (the true reward of stored
        transitions, ``--reward true``) recomputes it from (s, a, s') for a known
        id; for any other id it is a ParameterError saying so.

    Starting State
        ``"eval"``: the wrapped environment's own ``reset``.  For a known id,
        ``"sampling"`` draws the wrapped state uniformly over a declared wide box
        (Pendulum-v1: any angle, |thetadot| <= 8; MountainCarContinuous-v0: the
        state bounds) and sets it, and a given start state is set (an observation
        of a state: for Pendulum-v1, cos^2 + sin^2 = 1).  For a MuJoCo task,
        ``"sampling"`` is its own reset with the simulator's qpos and qvel perturbed
        (:data:`MUJOCO_SPREAD`), and a given start is refused.  For any other id both
        are refused with a ParameterError, and ``"zero"`` always is.

    Episode End
        The wrapped environment's termination and truncation, and
        truncation at its ``max_episode_steps`` (1000 if it declares none).
        An evaluation steps at most :attr:`max_batch` copies at once: in the
        loop each holds its own simulator (a MuJoCo model and data, about 1.2 MB
        for HalfCheetah-v5); a MuJoCo batch holds a state vector per copy.

    Arguments
        The Gymnasium id, ``gamma`` (default 0.99), ``success`` (which episode end
        counts as a success: ``"auto"``, the default, is the known id's declared
        success and none for any other id; ``"terminated"``, ``"truncated"`` or
        ``"none"``), and any keyword argument of ``gymnasium.make`` (command-line
        strings read by :func:`typed_value`).  Both spaces must be ``Box``.

    Transition equations
        The wrapped environment's; ``dt`` is its ``unwrapped.dt`` (seconds
        per step) if it has one, else None.
    """

    max_batch = 128  # copies stepped at once by an evaluation (ArmrlEnv.max_batch)

    def __init__(self, env_id: str, **params: Any) -> None:
        try:
            import gymnasium
        except ImportError:
            raise ParameterError(
                f"gym:{env_id}: gymnasium is not installed (pip install gymnasium)") from None
        self.env_id = env_id
        self.name = f"gym:{env_id}"
        params = {k: typed_value(v) for k, v in params.items()}
        self._options = {k: params.pop(k, v) for k, v in _ADAPTER_KEYS.items()}
        Choice(SUCCESS_WORDS).check(f"gym:{env_id}: parameter 'success'",
                                    self._options["success"])
        where = f"gym:{env_id}: parameter 'gamma'"
        self.gamma = coerce(where, float, self._options["gamma"])
        Interval(0.0, 1.0).check(where, self.gamma)
        self._make_kwargs = params
        mujoco_warnings_once()
        try:
            self.gym_env = gymnasium.make(env_id, **params)
        except gymnasium.error.DependencyNotInstalled as exc:  # e.g. a MuJoCo task
            raise ParameterError(
                f"gym:{env_id}: needs a package that is not installed ({exc}); for "
                "Gymnasium's MuJoCo tasks: pip install 'armrl[mujoco]'") from None
        except Exception as exc:  # gymnasium raises many kinds for a bad id or kwargs
            raise ParameterError(f"gym:{env_id}: cannot make it ({exc})") from exc
        obs, act = self.gym_env.observation_space, self.gym_env.action_space
        if not (isinstance(obs, gymnasium.spaces.Box) and isinstance(act, gymnasium.spaces.Box)):
            raise ParameterError(f"gym:{env_id}: needs Box observation and action spaces")
        self.task = GYM_TASKS.get(env_id)
        self.recomputes_reward = self.task is not None
        unwrapped = self.gym_env.unwrapped
        self._mujoco = self.task is None and all(  # a MuJoCo task's simulator state
            hasattr(unwrapped, k) for k in ("set_state", "init_qpos", "init_qvel", "_get_obs"))
        self.state_names = tuple(f"o{i}" for i in range(int(np.prod(obs.shape))))
        self.action_names = tuple(f"u{i}" for i in range(int(np.prod(act.shape))))
        self.observation_space = Box(obs.low.ravel(), obs.high.ravel())
        self.action_space = Box(act.low.ravel(), act.high.ravel())
        self.start_space = self.sampling_space = self.observation_space
        if self.task is not None:
            dtype = obs.dtype  # the wrapped observations' rounding keeps them in the box
            self.start_space = Box(np.asarray(self.task.eval_low, dtype).astype(float),
                                   np.asarray(self.task.eval_high, dtype).astype(float))
        success = self._options["success"]
        self.success = (self.task.success if self.task else None) if success == "auto" \
            else None if success == "none" else success
        self.has_success = self.success is not None
        dt = getattr(self.gym_env.unwrapped, "dt", None)
        self.dt = None if dt is None else float(dt)
        spec = self.gym_env.spec
        self.max_episode_steps = int(spec.max_episode_steps) if spec and spec.max_episode_steps \
            else 1000
        super().__init__()

    @property
    def params(self) -> dict[str, Any]:
        return {**self._options, **self._make_kwargs}

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The known id's reward and termination of the transitions; a ParameterError
        for any other id (its reward is the wrapped step's only)."""
        if self.task is None:
            raise ParameterError(
                f"reward 'true': {self.name}: armrl cannot recompute this environment's "
                f"reward from (s, a, s') (known: {', '.join(GYM_TASKS)}); give 'own' (the "
                "stored rewards) or a reward artifact")
        return self.task.outcome(s, self.control(a), s2, self._make_kwargs)

    def irl_defaults(self) -> dict[str, Any]:
        """A MuJoCo task's CT-CSIRL: the reward read off the score tree
        (``reward_model: score``) with the density Q (``score_q: density``), mapped onto
        [0, 1] with the end the worst (``absorbing: worst``: Gymnasium's MuJoCo tasks end
        only on a failure, or never, and the map sets the density's scale).
        ``bench/gym_irl.py``, 3 seeds: InvertedPendulum-v5 275.0 +- 14.8 against the
        true-reward learners' 264.1 +- 12.6 (the thesis's reward 23.9), Reacher-v5 -9.6
        +- 0.2 against -9.0 +- 0.2 (the thesis's -9.5 +- 0.4; docs/irl.md, "The
        episode's end").  Any other task: none (``IRLParams``' own defaults)."""
        if not self._mujoco:
            return {}
        return {"reward_model": "score", "score_q": "density", "absorbing": "worst"}

    def dpg_defaults(self) -> dict[str, Any]:
        """The generic defaults over the observation bounds, infinite ones kept: the
        learner's box then comes from data (:func:`armrl.rl.params.data_box`).  Beyond two
        observation dimensions the linear basis, whose features grow linearly with them
        (the one-hot grid's 12 ** d cells do not: 12^10 on Reacher-v5), with its own step
        sizes (:data:`LINEAR_STEPS`): ``bench/gym_mujoco.py``, 20 learners x 500 cycles,
        3 seeds, the kept policy on 100 episodes: InvertedPendulum-v5 1000.0 +- 0.0 (the
        one-hot grid and the generic step sizes: about 26, the zero action 24.1),
        Reacher-v5 -9.0 +- 0.4 (zero action -11.9) (docs/learner.md)."""
        box = self.observation_space
        out = {**super().dpg_defaults(), "basis_low": tuple(map(float, box.low)),
               "basis_high": tuple(map(float, box.high))}
        if len(self.state_names) > 2:
            out.update(basis="linear", bases={"linear": dict(LINEAR_STEPS)})
        return out

    @property
    def random_start(self) -> str:
        """``"sampling"`` for a known id or a MuJoCo task; ``"eval"`` (the wrapped reset)
        for any other, whose state armrl cannot set."""
        return "sampling" if self.task is not None or self._mujoco else "eval"

    def start_box(self, start: str) -> Box:
        """``"eval"``: a box holding the wrapped reset's starts; ``"sampling"``: the
        observations of the declared sampling box (refused for an unknown id, as is
        ``"zero"``: the wrapped environment's reset draws those starts)."""
        if start == "zero":
            raise ParameterError(f"{self.name}: cannot start from the zero state (the wrapped "
                                 "environment's reset draws every start)")
        if start == "sampling" and self.task is None and not self._mujoco:
            raise ParameterError(f"{self.name}: start 'sampling': armrl cannot set this "
                                 f"environment's state (known: {', '.join(GYM_TASKS)}); use "
                                 "start 'eval' (the wrapped reset)")
        return super().start_box(start)

    def draw_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` sampling starts: for a known id, observations ``(n, d_s)`` of wrapped
        states drawn uniformly over the sampling box (rounded as the wrapped environment
        rounds its observations); for a MuJoCo task, perturbations ``(n, nq + nv)`` of
        the wrapped reset's simulator state, uniform within :data:`MUJOCO_SPREAD`."""
        if self._mujoco:
            unwrapped = self.gym_env.unwrapped
            spread = np.concatenate([np.full(len(unwrapped.init_qpos), MUJOCO_SPREAD[0]),
                                     np.full(len(unwrapped.init_qvel), MUJOCO_SPREAD[1])])
            return rng.uniform(-spread, spread, (n, len(spread)))
        task = self.task
        state = rng.uniform(task.state_low, task.state_high, size=(n, len(task.state_low)))
        obs = task.to_obs(state.astype(task.state_dtype).astype(np.float64))
        return obs.astype(self.gym_env.observation_space.dtype).astype(np.float64)

    def given_start(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` clipped to the bounds, if it observes a state; a ParameterError for an
        unknown id or an observation of no state."""
        if self.task is None:
            raise ParameterError(f"{self.name}: cannot start from a given state (known: "
                                 f"{', '.join(GYM_TASKS)})")
        obs = self.observation_space.clip(np.asarray(obs, dtype=np.float64).reshape(-1))
        if not np.allclose(self.task.to_obs(self.task.from_obs(obs[None])), obs[None],
                           rtol=0.0, atol=1e-6):
            raise ParameterError(f"{self.name}: start state {obs.tolist()} is the "
                                 "observation of no state")
        return obs

    def start_rows(self, rng: np.random.Generator, n: int, start: str = "eval",
                   state: np.ndarray | None = None) -> list:
        """What :meth:`start_at` is given for each of ``n`` copies a batch resets: the
        given ``state`` (see :meth:`given_start`), the ``"sampling"`` draws from ``rng``,
        or None (the wrapped reset)."""
        if state is not None:
            rows = np.broadcast_to(np.asarray(state, dtype=np.float64),
                                   (n, len(self.state_names)))
            return [self.given_start(obs) for obs in rows]
        self.start_box(start)  # validates the word
        return list(self.draw_starts(rng, n)) if start == "sampling" else [None] * n

    def start_at(self, seed: int | None, obs: np.ndarray | None) -> np.ndarray:
        """The wrapped ``reset(seed=seed)``, then (if ``obs`` is given: see
        :meth:`given_start`) its state set to the one ``obs`` observes, or for a MuJoCo
        task (``obs`` a row of :meth:`draw_starts`) its simulator's qpos and qvel moved by
        that perturbation; returns the observation."""
        wrapped, _ = self.gym_env.reset(seed=seed)
        self._elapsed = 0
        if obs is None:
            return np.asarray(wrapped, dtype=np.float64).ravel()
        if self._mujoco:
            unwrapped = self.gym_env.unwrapped
            nq = len(unwrapped.init_qpos)
            unwrapped.set_state(unwrapped.data.qpos + obs[:nq], unwrapped.data.qvel + obs[nq:])
            return np.asarray(unwrapped._get_obs(), dtype=np.float64).ravel()
        state = self.task.from_obs(obs[None])[0]
        self.gym_env.unwrapped.state = np.asarray(state, dtype=self.task.state_dtype)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """As :meth:`ArmrlEnv.reset`; a given start state is an observation of a state."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = options or {}
        if "state" in options:
            return self.start_at(seed, self.given_start(options["state"])).copy(), {}
        start = options.get("start", "eval")
        self.start_box(start)  # validates the word
        obs = self.draw_starts(self._rng, 1)[0] if start == "sampling" else None
        return self.start_at(seed, obs).copy(), {}

    def step(self, action):
        a = self.control(np.asarray(action, dtype=np.float64).reshape(1, -1))[0]
        obs, reward, terminated, truncated, info = self.gym_env.step(
            a.reshape(self.gym_env.action_space.shape).astype(self.gym_env.action_space.dtype))
        self._elapsed += 1
        truncated = bool(truncated) or (not terminated and self._elapsed >= self.max_episode_steps)
        info = {**info, "action": a}
        return np.asarray(obs, dtype=np.float64).ravel(), float(reward), bool(terminated), \
            truncated, info

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """The declared success (``success``); all False where none is declared."""
        if self.success is None:
            return np.zeros(np.shape(terminated), dtype=bool)
        flag = terminated if self.success == "terminated" else truncated
        return np.asarray(flag, dtype=bool)

    def vector(self, n: int, rng: np.random.Generator | None = None) -> VectorEnv:
        """A MuJoCo task of :data:`~armrl.envs.mujoco_batch.MUJOCO_TASKS` as one batched
        rollout per step (:class:`~armrl.envs.mujoco_batch.MujocoVectorEnv`); any other
        environment as ``n`` copies in a Python loop."""
        if self._mujoco and self.env_id in MUJOCO_TASKS:
            return MujocoVectorEnv(self, n, rng)
        return LoopVectorEnv(self, n, rng)


class LoopVectorEnv(VectorEnv):
    """The batch form of a wrapped Gymnasium environment: ``n`` copies in a Python loop."""

    def __init__(self, env: GymnasiumEnv, n: int, rng: np.random.Generator | None = None) -> None:
        super().__init__(env, n, rng)
        self.copies = [GymnasiumEnv(env.env_id, **env.params) for _ in range(n)]

    def reset(self, *, seed: int | None = None, mask: np.ndarray | None = None,
              start: str = "eval", state: np.ndarray | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        for i, obs in zip(idx, self.env.start_rows(self.rng, len(idx), start, state),
                          strict=True):
            self.state[i] = self.copies[i].start_at(int(self.rng.integers(2**31 - 1)), obs)
        self.elapsed[idx] = 0
        self.done[idx] = False
        return self.state.copy()

    def subset(self, keep: np.ndarray) -> LoopVectorEnv:
        out = object.__new__(LoopVectorEnv)
        VectorEnv.__init__(out, self.env, int(np.count_nonzero(keep)), self.rng)
        out.copies = [c for c, k in zip(self.copies, keep, strict=True) if k]
        out.state = self.state[keep]
        out.elapsed, out.done = self.elapsed[keep], self.done[keep]
        return out

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions, dtype=np.float64).reshape(self.n, -1)
        out = [copy.step(a) for copy, a in zip(self.copies, actions, strict=True)]
        s2 = np.stack([o[0] for o in out])
        reward = np.array([o[1] for o in out])
        terminated = np.array([o[2] for o in out])
        truncated = np.array([o[3] for o in out])
        applied = np.stack([o[4]["action"] for o in out])
        self.elapsed += 1
        self.done |= terminated | truncated
        self.state = s2
        return s2, reward, terminated, truncated, applied
