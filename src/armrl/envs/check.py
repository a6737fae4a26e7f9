"""``check_env``: does an environment keep armrl's environment contract?

Like Gymnasium's ``check_env``: a function to run on your own environment (a
subclass of :class:`~armrl.envs.core.ArmrlEnv`, or a ``gym:<id>``) before a
stage uses it.  The contract is documented in :class:`~armrl.envs.core.ArmrlEnv`.
Each check is also a function of its own (``check_bounds``, ...), so that a test
can run one of them over many seeds.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from numbers import Integral, Real

import numpy as np

from armrl.envs.core import STARTS, ArmrlEnv, VectorEnv
from armrl.envs.registry import ENVS, GYM_PREFIX, make_env
from armrl.envs.spaces import Box
from armrl.errors import ArmrlError, ParameterError

Check = Callable[..., None]
MAX_LIMIT_STEPS = 10_000  # longer time limits are not stepped through by check_time_limit


class EnvContractError(ArmrlError):
    """An environment breaks the contract of :class:`~armrl.envs.core.ArmrlEnv`
    (raised by :func:`check_env`, naming the environment, the check and what failed)."""


class _Broken(Exception):
    """A failed requirement inside one check; its decorator names the env and the check."""


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise _Broken(message)


def _check(what: str) -> Callable[[Check], Check]:
    """Make a check raise :class:`EnvContractError` naming ``what`` on any failure,
    including an exception the environment itself raised (chained)."""
    def wrap(fn: Check) -> Check:
        @functools.wraps(fn)
        def run(env: ArmrlEnv, seed: int = 0, **kwargs: float) -> None:
            try:
                fn(env, seed, **kwargs)
            except _Broken as exc:
                raise EnvContractError(f"check_env: {_who(env)}: {what}: {exc}") from None
            except Exception as exc:
                raise EnvContractError(f"check_env: {_who(env)}: {what}: the environment "
                                       f"raised {type(exc).__name__}: {exc}") from exc
        return run
    return wrap


def _who(env: ArmrlEnv) -> str:
    try:
        return f"{type(env).__name__} {env!r}"
    except Exception:  # a broken params must not hide the real failure
        return type(env).__name__


def _states(x: object, shape: tuple[int, ...], space: Box, what: str) -> None:
    """``x`` is a float array of ``shape`` whose rows lie in ``space``."""
    _require(isinstance(x, np.ndarray), f"{what} is a {type(x).__name__}, not a numpy array")
    _require(x.shape == shape, f"{what} has shape {x.shape}, expected {shape}")
    _require(np.issubdtype(x.dtype, np.floating), f"{what} has dtype {x.dtype}, not float")
    rows = x.reshape(-1, shape[-1])
    out = ~np.all((rows >= space.low) & (rows <= space.high), axis=1)
    _require(not out.any(), f"{what}: row {np.flatnonzero(out)[:1].tolist()} "
                            f"{rows[out][0].tolist() if out.any() else ''} is outside {space}")


def _flags(x: object, n: int, what: str) -> None:
    _require(isinstance(x, np.ndarray) and x.shape == (n,) and x.dtype == bool,
             f"{what} must be a bool array of shape ({n},), got {x!r}")


def _refused(call: Callable[..., object], **kwargs: object) -> bool:
    """True if ``call(**kwargs)`` raises ParameterError."""
    try:
        call(**kwargs)
    except ParameterError:
        return True
    return False


def _inside(inner: Box, outer: Box) -> bool:
    return bool(np.all(inner.low >= outer.low) and np.all(inner.high <= outer.high))


@_check("declarations")
def check_declarations(env: ArmrlEnv, seed: int = 0) -> None:
    """Names, spaces, ``gamma``, ``max_episode_steps``, ``dt``, discrete actions, and
    ``params`` making the same environment again through ``make_env`` (if registered)."""
    _require(isinstance(getattr(env, "name", None), str) and env.name != "", "no name")
    for attr in ("state_names", "action_names"):
        names = getattr(env, attr, None)
        _require(isinstance(names, tuple) and len(names) > 0
                 and all(isinstance(x, str) for x in names),
                 f"{attr} must be a non-empty tuple of str, got {names!r}")
    d_s, d_a = len(env.state_names), len(env.action_names)
    for attr, d in (("observation_space", d_s), ("action_space", d_a), ("start_space", d_s),
                    ("sampling_space", d_s)):
        box = getattr(env, attr, None)
        _require(isinstance(box, Box), f"{attr} must be an armrl Box, got {box!r}")
        _require(box.shape == (d,), f"{attr} has shape {box.shape}, expected ({d},) "
                                    f"(one entry per name)")
    gamma = getattr(env, "gamma", None)
    _require(isinstance(gamma, Real) and not isinstance(gamma, bool) and 0 < gamma <= 1,
             f"gamma must be a number in (0, 1], got {gamma!r}")
    steps = getattr(env, "max_episode_steps", None)
    _require(isinstance(steps, Integral) and not isinstance(steps, bool) and steps >= 1,
             f"max_episode_steps must be an int >= 1, got {steps!r}")
    _require(hasattr(env, "dt"), "declares no dt (seconds per step, or None for an "
                                 "environment without physical time)")
    dt = env.dt
    _require(dt is None or (isinstance(dt, Real) and not isinstance(dt, bool)
                            and math.isfinite(dt) and dt > 0),
             f"dt must be None or a finite number of seconds > 0, got {dt!r}")
    if env.discrete_actions is not None:
        values = np.asarray(env.discrete_actions, dtype=float)
        _require(values.size > 0 and bool(np.all((values[:, None] >= env.action_space.low)
                                                  & (values[:, None] <= env.action_space.high))),
                 f"discrete_actions {env.discrete_actions} must lie in {env.action_space}")
    params = env.params
    _require(isinstance(params, dict), f"params must be a dict, got {params!r}")
    if env.name in ENVS or env.name.startswith(GYM_PREFIX):
        again = make_env(env.name, trusted=True, **params).params
        _require(again == params, f"make_env({env.name!r}, **params) has params {again}, "
                                  f"not {params}")


@_check("reset and step")
def check_reset_step(env: ArmrlEnv, seed: int = 0) -> None:
    """Gymnasium's single-environment API: what ``reset`` and ``step`` return, the
    applied action, ``sample_actions``, ``is_success`` and explicit start states."""
    d_s, d_a = len(env.state_names), len(env.action_names)
    out = env.reset(seed=seed)
    _require(isinstance(out, tuple) and len(out) == 2, "reset must return (obs, info)")
    _states(out[0], (d_s,), env.observation_space, "reset's obs")
    _require(isinstance(out[1], dict), f"reset's info is a {type(out[1]).__name__}, not a dict")
    actions = env.sample_actions(np.random.default_rng(seed), 3)
    _states(actions, (3, d_a), env.action_space, "sample_actions(rng, 3)")
    out = env.step(actions[0])
    _require(isinstance(out, tuple) and len(out) == 5,
             "step must return (obs, reward, terminated, truncated, info)")
    obs, reward, terminated, truncated, info = out
    _states(obs, (d_s,), env.observation_space, "step's obs")
    _require(isinstance(reward, float), f"step's reward is a {type(reward).__name__}, not float")
    _require(isinstance(terminated, bool) and isinstance(truncated, bool),
             f"step's terminated and truncated must be bool, got {terminated!r}, {truncated!r}")
    _require(isinstance(info, dict) and "action" in info,
             "step's info must be a dict holding the applied 'action'")
    _states(np.asarray(info["action"]), (d_a,), env.action_space, "step's info['action']")
    success = env.is_success(np.array([True, False]), np.array([False, True]))
    _flags(success, 2, "is_success(terminated, truncated)")
    _require(isinstance(env.has_success, bool), f"has_success must be a bool, got "
                                                f"{env.has_success!r}")
    _require(env.has_success or not success.any(),
             "declares no success (has_success False) but is_success gives True")
    if not _settable(env, seed):
        return  # declared: this environment cannot start from a given state
    state = env.vector(1, rng=np.random.default_rng(seed)).reset(start=_wide(env))[0]
    obs, _ = env.reset(options={"state": state})
    _require(np.array_equal(obs, state), f"reset(options={{'state': {state.tolist()}}}) "
                                         f"starts at {obs.tolist()}")


@_check("batch form")
def check_batch_api(env: ArmrlEnv, seed: int = 0) -> None:
    """``vector(n, rng)``: its generator, what ``reset`` / ``step`` return, ``done``,
    ``subset``, and a batch of no environments refused."""
    d_s, d_a, n = len(env.state_names), len(env.action_names), 4
    rng = np.random.default_rng(seed)
    batch = env.vector(n, rng=rng)
    _require(isinstance(batch, VectorEnv) and batch.n == n, f"vector({n}) is {batch!r}")
    _require(batch.rng is rng, "vector(n, rng=rng) must draw from rng (batch.rng is rng)")
    _states(batch.reset(), (n, d_s), env.observation_space, "the batch's reset")
    _flags(batch.done, n, "done after reset")
    _require(not batch.done.any(), "done must be all False after reset")
    out = batch.step(env.sample_actions(np.random.default_rng(seed + 1), n))
    _require(isinstance(out, tuple) and len(out) == 5,
             "the batch's step must return (obs, reward, terminated, truncated, applied)")
    s2, reward, terminated, truncated, applied = out
    _states(s2, (n, d_s), env.observation_space, "the batch's step obs")
    _require(isinstance(reward, np.ndarray) and reward.shape == (n,)
             and np.issubdtype(reward.dtype, np.floating),
             f"the batch's reward must be a float array of shape ({n},), got {reward!r}")
    _flags(terminated, n, "the batch's terminated")
    _flags(truncated, n, "the batch's truncated")
    _states(applied, (n, d_a), env.action_space, "the batch's applied actions")
    _require(np.array_equal(batch.done, terminated | truncated),
             "done must be terminated | truncated after the first step")
    keep = np.arange(n) % 2 == 0
    sub = batch.subset(keep)
    _require(sub.n == int(keep.sum()) and sub.rng is batch.rng
             and np.array_equal(sub.state, s2[keep]),
             "subset(keep) must hold the kept rows and share the batch's generator")
    _require(_refused(env.vector, n=0), "vector(0) must raise ParameterError")


def _settable(env: ArmrlEnv, seed: int) -> bool:
    """Whether ``env`` starts from given states: a reset to one of its own starts is not
    refused (a ParameterError declares it cannot)."""
    try:
        state = env.vector(1, rng=np.random.default_rng(seed)).reset(start=_wide(env))[0]
        env.reset(options={"state": state})
    except ParameterError:
        return False
    return True


def _wide(env: ArmrlEnv) -> str:
    """``"sampling"``, or ``"eval"`` for an environment that refuses the sampling starts."""
    try:
        env.start_box("sampling")
    except ParameterError:
        return "eval"
    return "sampling"


def _rollout(env: ArmrlEnv, seed: int, steps: int = 50) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = [env.reset(seed=seed)[0]]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.sample_actions(rng, 1)[0])
        out.append(np.r_[obs, reward, terminated, truncated])
        if terminated or truncated:
            break
    return out


def _batch_rollout(env: ArmrlEnv, seed: int, steps: int = 10) -> list[np.ndarray]:
    batch = env.vector(5)
    out = [batch.reset(seed=seed, start=_wide(env))]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        s2, reward, terminated, truncated, _ = batch.step(env.sample_actions(rng, 5))
        out.append(np.c_[s2, reward, terminated, truncated])
    return out


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@_check("same seed")
def check_seeding(env: ArmrlEnv, seed: int = 0) -> None:
    """The same seed gives the same rollout, single and batch (``reset(seed=)`` and
    ``vector(n, rng=np.random.default_rng(seed))``)."""
    _require(_same(_rollout(env, seed), _rollout(env, seed)),
             f"two rollouts after reset(seed={seed}) with the same actions differ")
    _require(_same(_batch_rollout(env, seed), _batch_rollout(env, seed)),
             f"two batch rollouts after reset(seed={seed}) with the same actions differ")
    starts = [env.vector(5, rng=np.random.default_rng(seed)).reset() for _ in range(2)]
    _require(np.array_equal(*starts), "two batches given generators of the same seed start "
                                      "differently")


@_check("start boxes")
def check_starts(env: ArmrlEnv, seed: int = 0) -> None:
    """``start_space`` inside ``sampling_space`` inside the bounds; every reset start of
    :data:`STARTS` draws inside its box, single and batch (``"zero"`` may be refused)."""
    _require(_inside(env.sampling_space, env.observation_space),
             f"sampling_space {env.sampling_space} is not inside {env.observation_space}")
    _require(_inside(env.start_space, env.sampling_space),
             f"start_space {env.start_space} is not inside sampling_space {env.sampling_space}")
    d_s = len(env.state_names)
    settable = _settable(env, seed)  # else it may refuse the sampling starts too
    for start in STARTS:
        batch = env.vector(50, rng=np.random.default_rng(seed))
        try:
            box = env.start_box(start)
        except ParameterError:
            _require(start == "zero" or (start == "sampling" and not settable),
                     f"start {start!r} is refused")
            _require(_refused(batch.reset, start=start)
                     and _refused(env.reset, options={"start": start}),
                     f"start_box refuses {start!r} but a reset accepts it")
            continue
        _require(_inside(box, env.observation_space), f"start {start!r}: {box} is outside "
                                                      f"the bounds")
        _require(start != "zero" or (not box.low.any() and not box.high.any()),
                 f"start 'zero' draws from {box}, not the zero state")
        s = batch.reset(start=start)
        _states(s, (50, d_s), box, f"the batch's reset(start={start!r})")
        obs, _ = env.reset(seed=seed, options={"start": start})
        _states(obs, (d_s,), box, f"reset(options={{'start': {start!r}}})")
    _require(_refused(env.start_box, start="middle"),
             f"start_box('middle') must raise ParameterError (starts are {STARTS})")


@_check("bounds")
def check_bounds(env: ArmrlEnv, seed: int = 0, scale: float = 1000.0) -> None:
    """States stay in the bounds, and applied actions in theirs, under actions of
    ``scale`` times the action bounds' size (two rows at +-1e9 times it); a batch of 32
    from the sampling starts, each episode restarted when it ends."""
    n, d_a = 32, len(env.action_names)
    bounds = np.abs(np.r_[env.action_space.low, env.action_space.high])
    size = max(1.0, float(bounds[np.isfinite(bounds)].max(initial=0.0)))
    rng = np.random.default_rng(seed)
    batch = env.vector(n, rng=rng)
    s = batch.reset(start=_wide(env))
    _states(s, s.shape, env.observation_space, "the sampling starts")
    for t in range(min(env.max_episode_steps, 100)):
        a = scale * size * rng.standard_normal((n, d_a))
        a[0], a[1] = 1e9 * size, -1e9 * size
        alive = ~batch.done
        s2, _, _, _, applied = batch.step(a)
        _states(s2[alive], s2[alive].shape, env.observation_space,
                f"the states after step {t + 1} (actions up to {np.abs(a).max():.3g})")
        _states(applied[alive], applied[alive].shape, env.action_space,
                f"the applied actions of step {t + 1}")
        if batch.done.any():
            batch.reset(mask=batch.done, start=_wide(env))


@_check("batch equals singles")
def check_batch_equals_singles(env: ArmrlEnv, seed: int = 0) -> None:
    """A batch of 5 gives, bit for bit, what 5 single episodes from the same starts with
    the same actions give, until each ends (skipped if the environment cannot start from
    a given state, as a ``gym:<id>`` MuJoCo task; tests/envs/test_mujoco_batch.py compares
    its batch with Gymnasium's loop)."""
    n, steps = 5, 30
    batch = env.vector(n, rng=np.random.default_rng(seed))
    starts = batch.reset(start=_wide(env))
    try:
        env.reset(options={"state": starts[0]})
    except ParameterError:
        return
    rng = np.random.default_rng(seed + 1)
    record = []
    for _ in range(steps):
        actions = env.sample_actions(rng, n)
        record.append((actions, *(np.copy(x) for x in batch.step(actions))))
    for i in range(n):
        env.reset(options={"state": starts[i]})
        for t, (actions, s2, reward, terminated, truncated, applied) in enumerate(record):
            obs, r, term, trunc, info = env.step(actions[i])
            _require(np.array_equal(obs, s2[i]) and (r, term, trunc)
                     == (reward[i], terminated[i], truncated[i])
                     and np.array_equal(info["action"], applied[i]),
                     f"row {i} of the batch differs from a single environment at step {t + 1}"
                     f": batch {s2[i].tolist()}, {reward[i]}, {terminated[i]}, {truncated[i]}"
                     f"; single {obs.tolist()}, {r}, {term}, {trunc}")
            if term or trunc:
                break


@_check("time limit")
def check_time_limit(env: ArmrlEnv, seed: int = 0) -> None:
    """Zero actions (clipped): no episode is truncated before ``max_episode_steps``,
    every one has ended at it (not stepped if the limit exceeds 10 000 steps)."""
    if env.max_episode_steps > MAX_LIMIT_STEPS:
        return
    n = 3
    batch = env.vector(n, rng=np.random.default_rng(seed))
    batch.reset()
    zeros = np.zeros((n, len(env.action_names)))
    for t in range(1, env.max_episode_steps + 1):
        alive = ~batch.done
        _, _, terminated, truncated, _ = batch.step(zeros)
        if t < env.max_episode_steps:
            _require(not truncated[alive].any(), f"truncated at step {t}, before the limit "
                                                 f"max_episode_steps={env.max_episode_steps}")
        else:
            _require(bool(np.all((terminated | truncated)[alive])),
                     f"not ended at max_episode_steps={env.max_episode_steps}")
        if batch.done.all():
            break
    _require(bool(batch.done.all()), "done is not all True at the time limit")


CHECKS: tuple[Check, ...] = (check_declarations, check_reset_step, check_batch_api,
                             check_seeding, check_starts, check_bounds,
                             check_batch_equals_singles, check_time_limit)


def check_env(env: ArmrlEnv, seed: int = 0) -> None:
    """Check ``env`` against armrl's environment contract (:class:`ArmrlEnv`); returns
    None or raises on the first check that fails.

    The checks, in order: the declarations (names, spaces, ``gamma``,
    ``max_episode_steps``, ``dt``, ``params`` round trip through ``make_env``
    where registered); ``reset`` / ``step`` shapes and types; the batch form
    ``vector(n, rng)``; the same seed giving the same rollout; the start boxes
    of :data:`~armrl.envs.STARTS`; states staying in bounds under actions far
    outside the action bounds; a batch of n equal to n single environments;
    truncation at the time limit.

    Parameters
    ----------
    env : the environment; it is reset and stepped (its state afterwards is arbitrary).
    seed : seed of every draw the checks make.

    Raises
    ------
    EnvContractError
        Naming the environment, the check and what failed; an exception the
        environment raised during a check is chained to it.

    Examples
    --------
    >>> from armrl.envs import check_env, make_env
    >>> check_env(make_env("arm", resistance=3.0))
    """
    for check in CHECKS:
        check(env, seed)
