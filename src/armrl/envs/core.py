"""The environment contract shared by every stage, and its batch form.

A built-in environment subclasses :class:`ArmrlEnv` and writes its physics
once, vectorised over rows (``dynamics``, ``outcome``).  The
Gymnasium single-environment API (``reset`` / ``step``) and the batch form
(:class:`VectorEnv`, N environments stepped together with numpy) both call
those same functions, so a batch of N equals N single environments by
construction (and a contract test checks it).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import numba
import numpy as np

from armrl.envs.spaces import STARTS, Box
from armrl.errors import ParameterError

_ROW = numba.types.float64[::1]
STEP_SIGNATURE = numba.types.boolean(_ROW, _ROW, _ROW, _ROW, _ROW)
"""``terminated = step(s, a, constants, s2, reward)`` on one row (a compiled ``cfunc``):
:meth:`ArmrlEnv.dynamics` of state ``s`` under the applied action ``a`` into ``s2`` and
:meth:`ArmrlEnv.outcome`'s reward into ``reward[0]``, with the same bits."""


class StepKernel(NamedTuple):
    """A built-in environment's compiled one-row step (:meth:`ArmrlEnv.step_kernel`)."""

    step: Any  # a numba cfunc of STEP_SIGNATURE
    constants: np.ndarray  # (k,) float64: its task's constants, in the order it reads them


class ArmrlEnv:
    """Base class: Gymnasium's API over vectorised dynamics.

    Subclasses set the class attributes below and the spaces in ``__init__``,
    and implement :meth:`dynamics`, :meth:`outcome`, :meth:`is_success` and
    :attr:`params`.  :func:`armrl.envs.check_env` checks an environment
    against this contract.

    Attributes
    ----------
    name : the registry name; ``make_env(name, **params)`` makes it again.
    state_names, action_names : one name per state / action dimension.
    gamma : the discount, in (0, 1].
    max_episode_steps : the time limit; the step that reaches it is truncated.
    dt : seconds of physical time per step, or None for an environment
        without physical time (its dynamics are defined per step).  Declared
        by every environment; the report's time axes use it ("step" if None).
    discrete_actions : None, or the allowed action values (actions are
        mapped to the nearest one).
    has_success : whether the task declares a success (:meth:`is_success`); False
        for a task that has none (a pendulum that never terminates): its
        ``is_success`` is all False, and evaluations report no success rate.
    max_batch : the most copies an evaluation steps at once (None: all its
        episodes in one batch); it bounds the memory of an environment whose
        copies are heavy (a wrapped simulator each), not its results.
    state_groups : groups of state dimensions that belong together (a position
        and its velocity), which the ``group_tiles`` basis tiles each on its own;
        None: each dimension alone.
    action_groups : with ``state_groups``, the group each action depends on (the
        force on an axis, that axis's); the ``group_tiles`` learner's action then
        reads only that group's tiles.  None: every action reads every group.
    observation_space : Box of the state bounds (states are kept inside it).
    action_space : Box of the action bounds (actions are clipped to it).
    start_space : Box the ``"eval"`` starts are drawn from (uniformly).
    sampling_space : Box the ``"sampling"`` starts are drawn from; it
        contains ``start_space``.

    Notes
    -----
    :data:`STARTS` = ``("eval", "sampling", "zero")`` is the one vocabulary
    of where a reset draws its start state from (``reset(options={"start":
    ...})``, ``VectorEnv.reset(start=...)``, :meth:`start_box`):

    ``"eval"`` (the default)
        ``start_space``, the task's evaluation starts.
    ``"sampling"``
        ``sampling_space``, the starts of random samples (thesis §5.3.2), at
        least as wide as the evaluation starts (README, Environments).
    ``"zero"``
        the all-zero state (the arm's recordings start there); a
        ParameterError if it lies outside the state bounds.

    A task parameter may choose what ``"eval"`` means for a task (the arm's
    ``start``); it does not add words to this vocabulary.
    """

    name: ClassVar[str]
    state_names: ClassVar[tuple[str, ...]]
    action_names: ClassVar[tuple[str, ...]]
    gamma: float
    max_episode_steps: int
    dt: float | None
    discrete_actions: tuple[float, ...] | None = None
    has_success: bool = True
    max_batch: int | None = None
    state_groups: tuple[tuple[int, ...], ...] | None = None
    action_groups: tuple[int, ...] | None = None
    observation_space: Box
    action_space: Box
    start_space: Box
    sampling_space: Box

    def __init__(self) -> None:
        self._rng = np.random.default_rng()
        self._state = np.zeros(len(self.state_names))
        self._elapsed = 0

    # -- physics, vectorised over rows: subclasses implement ---------------------------
    def dynamics(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Next states ``(n, d_s)`` from states ``(n, d_s)`` and controls ``(n, d_a)``."""
        raise NotImplementedError

    def outcome(self, s: np.ndarray, a: np.ndarray,
                s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True (evaluation) reward ``(n,)`` and termination ``(n,)`` bool of the transitions."""
        raise NotImplementedError

    def is_success(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """``(n,)`` bool: an episode that ended so counts as a success."""
        raise NotImplementedError

    def potential(self, s: np.ndarray) -> np.ndarray | None:
        """Phi(s) ``(n,)`` of potential-based shaping (Ng, Harada & Russell 1999): a
        learner told to shape (``shaping: potential``) learns on ``r + gamma Phi(s') -
        Phi(s)`` (Phi(s') 0 at a terminal state), which leaves the optimal policies as they
        are; None: the task declares no potential (the default)."""
        return None

    @property
    def params(self) -> dict[str, Any]:
        """The registry parameters this environment was made with."""
        raise NotImplementedError

    def irl_defaults(self) -> dict[str, Any]:
        """Per-domain IRL defaults (``armrl.irl.IRLParams`` fields left unset): none, the
        thesis's method, unless a domain measured better (docs/irl.md)."""
        return {}

    def dpg_defaults(self) -> dict[str, Any]:
        """Per-domain COPDAC-Q defaults that learn (docs/design.md): step sizes
        ``alpha_theta``, ``alpha_w``, ``alpha_v``, exploration ``sigma``, and
        the state basis (``bins``, ``basis_low``, ``basis_high``; optionally ``basis``, a
        kind of ``armrl.rl.basis.BASES``, and ``tilings`` for tiles: without them, the
        one-hot grid).

        The base gives a generic, untuned choice: the one-hot grid of 12 bins per
        state dimension over the (finite) state bounds.
        """
        low, high = self.observation_space.low, self.observation_space.high
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            low, high = self.start_space.low - 1.0, self.start_space.high + 1.0
        return {"alpha_theta": 0.003, "alpha_w": 0.1, "alpha_v": 0.5, "sigma": 1.0,
                "bins": (12,) * len(self.state_names),
                "basis_low": tuple(map(float, low)), "basis_high": tuple(map(float, high))}

    recomputes_reward = True
    """:meth:`outcome` computes the task's reward from (s, a, s') (``--reward true`` on
    stored transitions); False for a wrapped environment whose reward only its own step
    knows (every MuJoCo task)."""

    @property
    def random_start(self) -> str:
        """Where random samples start unless told (``sample --start auto``): a word of
        :data:`STARTS`, ``"sampling"`` (the base) or, for an environment whose state armrl
        cannot set, ``"eval"``."""
        return "sampling"

    def step_kernel(self) -> StepKernel | None:
        """The compiled one-row step of :meth:`dynamics` and :meth:`outcome`
        (:data:`STEP_SIGNATURE`), with which the learners run whole episodes in one
        compiled call (:mod:`armrl.rl.fused`); None (the default): the numpy path only.
        A subclass returns ``verified(self, kernel)``: None where the kernel's bits are
        not numpy's on this machine."""
        return None

    # -- provided -------------------------------------------------------------------------
    def control(self, a: np.ndarray) -> np.ndarray:
        """Actions ``(n, d_a)`` as applied: clipped to the bounds; for discrete
        actions the nearest allowed value (ties go to the larger one, so that a
        zero action still pushes: docs/design.md)."""
        a = np.minimum(np.maximum(a, self.action_space.low), self.action_space.high)
        if self.discrete_actions is None:
            return a
        values = np.asarray(self.discrete_actions)
        nearest = np.abs(a[..., None] - values[::-1]).argmin(axis=-1)
        return values[::-1][nearest]

    def sample_actions(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` uniform random actions ``(n, d_a)`` (uniform over the allowed set if discrete)."""
        if self.discrete_actions is None:
            return self.action_space.sample(rng, n)
        return rng.choice(np.asarray(self.discrete_actions), size=(n, len(self.action_names)))

    def start_box(self, start: str) -> Box:
        """The box a reset with ``start`` (one of :data:`STARTS`, see the class notes)
        draws from; a ParameterError for any other word."""
        if start not in STARTS:
            raise ParameterError(f"start: expected one of {STARTS}, got {start!r}")
        if start == "zero":
            zero = np.zeros(len(self.state_names))
            if not self.observation_space.contains(zero):
                raise ParameterError(f"start: the zero state is outside {self.name}'s bounds")
            return Box(zero, zero)
        return self.start_space if start == "eval" else self.sampling_space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns ``(obs, info)``.

        ``options`` may hold ``"state"`` (an explicit start state, clipped to
        the bounds) or ``"start"`` (one of :data:`STARTS`, default ``"eval"``).
        ``seed`` reseeds the environment's generator, as in Gymnasium.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = options or {}
        if "state" in options:
            self._state = self.observation_space.clip(np.asarray(options["state"], float))
        else:
            self._state = self.start_box(options.get("start", "eval")).sample(self._rng)
        self._elapsed = 0
        return self._state.copy(), {}

    def step(self, action):
        """Apply one action; returns ``(obs, reward, terminated, truncated, info)``."""
        s = self._state[None]
        a = self.control(np.asarray(action, dtype=np.float64).reshape(1, -1))
        s2 = self.dynamics(s, a)
        reward, terminated = self.outcome(s, a, s2)
        reward, terminated = float(reward[0]), bool(terminated[0])
        self._elapsed += 1
        truncated = not terminated and self._elapsed >= self.max_episode_steps
        self._state = s2[0]
        return self._state.copy(), reward, terminated, truncated, {"action": a[0]}

    def vector(self, n: int, rng: np.random.Generator | None = None) -> VectorEnv:
        """The batch form: ``n`` copies of this environment stepped together, drawing their
        starts from ``rng`` (a fresh unseeded generator if None; see :class:`VectorEnv`)."""
        return VectorEnv(self, n, rng)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"make_env({self.name!r}{', ' if args else ''}{args})"


class VectorEnv:
    """``n`` copies of a built-in environment, stepped together with numpy.

    There is no auto-reset: after an environment's episode ends, the caller
    resets it (``reset(mask=...)``) or ignores its further output.
    ``done`` tracks which episodes have ended since their last reset.

    Parameters
    ----------
    env : the environment copied ``n`` times.
    n : number of environments, at least 1.
    rng : the generator every start is drawn from (kept as ``self.rng``, used
        as given, not copied); None: a fresh unseeded one.  As in Gymnasium,
        ``reset(seed=...)`` replaces it by ``np.random.default_rng(seed)``.
    """

    def __init__(self, env: ArmrlEnv, n: int, rng: np.random.Generator | None = None) -> None:
        if n < 1:
            raise ParameterError(f"n: a batch needs at least one environment, got {n}")
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ParameterError(f"rng: expected a numpy Generator or None, got {rng!r}")
        self.env = env
        self.n = n
        self.rng = np.random.default_rng() if rng is None else rng
        self.state = np.zeros((n, len(env.state_names)))
        self.elapsed = np.zeros(n, dtype=np.int64)
        self.done = np.zeros(n, dtype=bool)

    def reset(self, *, seed: int | None = None, mask: np.ndarray | None = None,
              start: str = "eval", state: np.ndarray | None = None) -> np.ndarray:
        """(Re)start the episodes selected by ``mask`` (default all); returns ``(n, d_s)``.

        Starts are ``state`` (clipped to the bounds) or drawn from the box of
        ``start`` (one of :data:`STARTS`); ``seed`` replaces ``self.rng``.
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        self.state = self.state.copy()  # not in place: the last step returned this array
        if state is not None:
            new = np.asarray(state, dtype=np.float64)
            self.state[idx] = self.env.observation_space.clip(new)
        else:
            self.state[idx] = self.env.start_box(start).sample(self.rng, len(idx))
        self.elapsed[idx] = 0
        self.done[idx] = False
        return self.state.copy()

    def subset(self, keep: np.ndarray) -> VectorEnv:
        """A batch of the environments selected by the mask ``keep``, mid-episode, sharing
        this batch's generator (finished episodes can leave a batch)."""
        out = VectorEnv(self.env, int(np.count_nonzero(keep)), self.rng)
        out.state = self.state[keep]
        out.elapsed, out.done = self.elapsed[keep], self.done[keep]
        return out

    def step(self, actions: np.ndarray):
        """Step every environment; returns ``(obs, reward, terminated, truncated, applied)``."""
        env = self.env
        a = env.control(np.asarray(actions, dtype=np.float64).reshape(self.n, -1))
        s2 = env.dynamics(self.state, a)
        reward, terminated = env.outcome(self.state, a, s2)
        elapsed, done = self.elapsed, self.done
        if (type(terminated) is np.ndarray and terminated.dtype is _BOOL
                and terminated.shape == done.shape == elapsed.shape
                and elapsed.dtype is _INT64 and done.dtype is _BOOL):  # else numpy's casts
            truncated = np.empty(self.n, dtype=bool)
            advance(elapsed, terminated, env.max_episode_steps, done, truncated)
        else:
            self.elapsed += 1
            truncated = (self.elapsed >= env.max_episode_steps) & ~terminated
            self.done |= terminated | truncated
        self.state = s2
        return s2, reward, terminated, truncated, a


_BOOL, _INT64 = np.dtype(np.bool_), np.dtype(np.int64)  # (a dtype that is not these: numpy)


# The bookkeeping of VectorEnv.step, compiled: numpy paid its per-call overhead on six
# operations on 20 to 200 rows (elapsed += 1, >=, ~, &, |, |=); the same values.
# bench/learn.py ("step bookkeeping"), 20 rows: 1.6 us against 5.7 (x3.5), 3.2 against
# 12.3 on a busier machine (x3.8).
@numba.njit(cache=True, nogil=True)
def advance(elapsed, terminated, max_steps, done, truncated):  # pragma: no cover - compiled
    """One step of every episode: ``elapsed += 1``, ``truncated`` where the time limit
    is reached without termination, ``done |= terminated | truncated``."""
    for i in range(elapsed.shape[0]):
        elapsed[i] += 1
        truncated[i] = elapsed[i] >= max_steps and not terminated[i]
        done[i] = done[i] or terminated[i] or truncated[i]


@numba.njit(cache=True, nogil=True)
def control_row(a, low, high, values, out):  # pragma: no cover - compiled
    """:meth:`ArmrlEnv.control` of one action row into ``out``, the same values: clipped
    to ``[low, high]`` (NaN stays NaN), then, if ``values`` (the discrete actions in
    their order; empty: continuous) has any, the nearest of them: the first nearest
    from the last value back, as :meth:`ArmrlEnv.control` takes it."""
    for k in range(len(a)):
        x = a[k]
        if x < low[k]:
            x = low[k]
        elif x > high[k]:
            x = high[k]
        if len(values):  # the first minimum over the values from the largest down
            best, gap = values[-1], abs(x - values[-1])
            for j in range(len(values) - 2, -1, -1):
                if abs(x - values[j]) < gap:
                    best, gap = values[j], abs(x - values[j])
            x = best
        out[k] = x


@numba.njit(cache=True, nogil=True)
def clamp(x, low, high):  # pragma: no cover - compiled
    """np.clip of one value (NaN stays NaN)."""
    if x < low:
        return low
    if x > high:
        return high
    return x


_VERIFIED: dict[tuple, bool] = {}  # (class, params) -> the kernel gave numpy's bits


def verified(env: ArmrlEnv, kernel: StepKernel) -> StepKernel | None:
    """``kernel`` if it gives :meth:`ArmrlEnv.dynamics`' and :meth:`ArmrlEnv.outcome`'s
    bits on probe rows (checked once per task: 4096 states and actions over and beyond
    the bounds, NaN ones among them), else None.  A compiled sin or cos may round
    otherwise than numpy's on another machine; then the learners keep the numpy loop,
    whose bytes are the reference."""
    key = (type(env), tuple(sorted(env.params.items())))
    if key not in _VERIFIED:
        _VERIFIED[key] = _same_bits(env, kernel)
    return kernel if _VERIFIED[key] else None


def _same_bits(env: ArmrlEnv, kernel: StepKernel) -> bool:
    rng = np.random.default_rng(20261216)
    n, box, act = 4096, env.observation_space, env.action_space
    width, a_width = box.high - box.low, act.high - act.low
    s = rng.uniform(box.low - width / 4, box.high + width / 4, (n, len(box.low)))
    s[:8] = np.stack([box.low, box.high] * 4)
    s[8, 0] = np.nan
    a = rng.uniform(act.low - a_width / 4, act.high + a_width / 4, (n, len(act.low)))
    a[9] = np.nan
    with np.errstate(invalid="ignore", over="ignore"):
        a = env.control(a)
        s2 = env.dynamics(s, a)
        reward, terminated = env.outcome(s, a, s2)
    got_s2, got_reward = np.empty_like(s2), np.empty(n)
    got_terminated = np.empty(n, dtype=bool)
    step_rows(kernel.step, s, a, kernel.constants, got_s2, got_reward, got_terminated)
    return (got_s2.tobytes() == s2.tobytes() and got_reward.tobytes() == reward.tobytes()
            and np.array_equal(got_terminated, terminated))


@numba.njit(cache=True, nogil=True)
def step_rows(step, s, a, constants, s2, reward, terminated):  # pragma: no cover - compiled
    """A compiled one-row ``step`` (:data:`STEP_SIGNATURE`) over every row."""
    r = np.empty(1)
    for i in range(s.shape[0]):
        terminated[i] = step(s[i], a[i], constants, s2[i], r)
        reward[i] = r[0]


SHAPING_SPEED = 0.1
"""m/s: the reaching tasks' potential is minus the steps to the goal at this speed, a
fifth of the speed bound (about the demonstrations' mean speed): Phi(s) = -distance /
(SHAPING_SPEED * dt), -200 at 0.1 m (docs/learner.md)."""


def steps_to_goal(distance: np.ndarray, dt: float) -> np.ndarray:
    """Minus the steps to cover ``distance`` (m) at :data:`SHAPING_SPEED`: the reaching
    tasks' potential (:meth:`ArmrlEnv.potential`)."""
    return -np.asarray(distance) / (SHAPING_SPEED * dt)
