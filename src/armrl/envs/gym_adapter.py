"""Run any Gymnasium environment with Box spaces through armrl's stages.

gymnasium is optional: it is imported here only, when ``make_env("gym:<id>")``
is called.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv, VectorEnv
from armrl.envs.spaces import Box
from armrl.errors import ParameterError
from armrl.params import Interval, coerce

_ADAPTER_KEYS = {"gamma": 0.99, "success": "terminated"}


class GymnasiumEnv(ArmrlEnv):
    """A Gymnasium environment behind armrl's environment contract.

    Description
        The wrapped environment, stepped through armrl's API; its batch form
        steps ``n`` copies in a Python loop.

    Action Space
        The wrapped ``Box`` action space, flattened; actions are clipped to it.

    Observation Space
        The wrapped ``Box`` observation space, flattened and read as float64,
        named ``o0, o1, ...`` (units: the wrapped environment's).

    Rewards
        The wrapped environment's reward.

    Starting State
        The wrapped environment's own ``reset`` draws every start: the reset
        starts ``"eval"`` and ``"sampling"`` are the same (their box is the
        state bounds); ``"zero"`` and a given start state are refused with a
        ParameterError.

    Episode End
        The wrapped environment's termination and truncation, and
        truncation at its ``max_episode_steps`` (1000 if it declares none).

    Arguments
        The Gymnasium id, ``gamma`` (default 0.99), ``success``
        (``"terminated"`` or ``"truncated"``: which episode end counts as a
        success, default ``"terminated"``), and any keyword argument of
        ``gymnasium.make``.  Both spaces must be ``Box``.

    Transition equations
        The wrapped environment's; ``dt`` is its ``unwrapped.dt`` (seconds
        per step) if it has one, else None.
    """

    def __init__(self, env_id: str, **params: Any) -> None:
        try:
            import gymnasium
        except ImportError:
            raise ParameterError(
                f"gym:{env_id}: gymnasium is not installed (pip install gymnasium)") from None
        self.env_id = env_id
        self.name = f"gym:{env_id}"
        self._options = {k: params.pop(k, v) for k, v in _ADAPTER_KEYS.items()}
        if self._options["success"] not in ("terminated", "truncated"):
            raise ParameterError(f"gym:{env_id}: parameter 'success' must be terminated or "
                                 f"truncated, got {self._options['success']!r}")
        where = f"gym:{env_id}: parameter 'gamma'"
        self.gamma = coerce(where, float, self._options["gamma"])
        Interval(0.0, 1.0).check(where, self.gamma)
        self._make_kwargs = params
        try:
            self.gym_env = gymnasium.make(env_id, **params)
        except Exception as exc:  # gymnasium raises many kinds for a bad id or kwargs
            raise ParameterError(f"gym:{env_id}: cannot make it ({exc})") from exc
        obs, act = self.gym_env.observation_space, self.gym_env.action_space
        if not (isinstance(obs, gymnasium.spaces.Box) and isinstance(act, gymnasium.spaces.Box)):
            raise ParameterError(f"gym:{env_id}: needs Box observation and action spaces")
        self.state_names = tuple(f"o{i}" for i in range(int(np.prod(obs.shape))))
        self.action_names = tuple(f"u{i}" for i in range(int(np.prod(act.shape))))
        self.observation_space = Box(obs.low.ravel(), obs.high.ravel())
        self.action_space = Box(act.low.ravel(), act.high.ravel())
        self.start_space = self.sampling_space = self.observation_space
        dt = getattr(self.gym_env.unwrapped, "dt", None)
        self.dt = None if dt is None else float(dt)
        spec = self.gym_env.spec
        self.max_episode_steps = int(spec.max_episode_steps) if spec and spec.max_episode_steps \
            else 1000
        super().__init__()

    @property
    def params(self) -> dict[str, Any]:
        return {**self._options, **self._make_kwargs}

    def start_box(self, start: str) -> Box:
        """The state bounds for ``"eval"`` and ``"sampling"``; ``"zero"`` is refused (the
        wrapped environment's own reset draws every start)."""
        if start == "zero":
            raise ParameterError(f"{self.name}: cannot start from the zero state (the wrapped "
                                 "environment's reset draws every start)")
        return super().start_box(start)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if options and ("state" in options):
            raise ParameterError(f"gym:{self.env_id}: cannot start from a given state")
        self.start_box((options or {}).get("start", "eval"))  # validates the word
        obs, info = self.gym_env.reset(seed=seed)
        self._elapsed = 0
        return np.asarray(obs, dtype=np.float64).ravel(), info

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
        flag = terminated if self._options["success"] == "terminated" else truncated
        return np.asarray(flag, dtype=bool)

    def vector(self, n: int, rng: np.random.Generator | None = None) -> VectorEnv:
        return LoopVectorEnv(self, n, rng)


class LoopVectorEnv(VectorEnv):
    """The batch form of a wrapped Gymnasium environment: ``n`` copies in a Python loop."""

    def __init__(self, env: GymnasiumEnv, n: int, rng: np.random.Generator | None = None) -> None:
        super().__init__(env, n, rng)
        self.copies = [GymnasiumEnv(env.env_id, **env._options, **env._make_kwargs)
                       for _ in range(n)]

    def reset(self, *, seed: int | None = None, mask: np.ndarray | None = None,
              start: str = "eval", state: np.ndarray | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.env.start_box(start)  # validates the name; the wrapped env draws its own starts
        if state is not None:
            raise ParameterError(f"gym:{self.env.env_id}: cannot start from a given state")
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        for i in idx:
            sub_seed = int(self.rng.integers(2**31 - 1))
            self.state[i] = self.copies[i].reset(seed=sub_seed)[0]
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
