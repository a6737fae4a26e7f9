"""The environment registry: names, declared parameters, ``make_env``.

Declared apart from the environments' code: an entry names its class as
``"module:Class"``, imported when an environment is made, so that listing the
environments, checking a manifest's task parameters or printing ``--help`` imports
none of them (nor numba; docs/design.md §14, "Start-up")."""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from armrl.errors import ParameterError
from armrl.io.names import GYM_PREFIX, PLAIN_DOMAIN_RULE, is_plain_domain
from armrl.params import Choice, Interval, coerce

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv


@dataclass(frozen=True)
class EnvParam:
    """One declared parameter of a registered environment."""

    name: str
    type: type
    default: Any
    help: str
    constraint: Interval | Choice | None = None
    task: bool = True
    """Part of the task (its dynamics or reward); False: only where evaluation starts."""

    def coerce(self, env: str, value: Any) -> Any:
        """``value`` (a CLI string or a YAML value) converted and checked, or ParameterError."""
        where = f"{env}: parameter '{self.name}'"
        value = coerce(where, self.type, value)
        if self.constraint is not None:
            self.constraint.check(where, value)
        return value


@dataclass(frozen=True)
class EnvEntry:
    """A registered environment: its class (``"module:Class"``, imported by :meth:`load`)
    and declared parameters."""

    cls: str
    params: tuple[EnvParam, ...]
    help: str

    def load(self) -> type[ArmrlEnv]:
        """The environment class."""
        module, _, name = self.cls.partition(":")
        return getattr(importlib.import_module(module), name)


ARM_WORKSPACE = (-0.02, 0.15)
"""The arm's position bounds (m), where its goal may lie: ``ArmEnv.x_min, ArmEnv.x_max``
(a test checks they agree)."""

REACH_WORKSPACE = ((-0.02, 0.15), (-0.08, 0.08), (-0.08, 0.08))
"""The reaching pen's position bounds (m) per axis x, y, z (``armrl.envs.reach``): x as
the arm's, y and z across the movement axis; where a goal point may lie."""


@dataclass(frozen=True)
class GoalPoint:
    """A goal of 2 or 3 coordinates (x first), each inside the workspace's axis."""

    def check(self, where: str, value: tuple[float, ...]) -> None:
        if len(value) not in (2, 3):
            raise ParameterError(f"{where}: expected 2 or 3 coordinates (x, y[, z]) in m, "
                                 f"got {len(value)}")
        for axis, v, (lo, hi) in zip("xyz", value, REACH_WORKSPACE, strict=False):
            if not lo <= v <= hi:
                raise ParameterError(f"{where}: {axis} = {v:g} m is outside the workspace "
                                     f"[{lo:g}, {hi:g}]")


ENVS: dict[str, EnvEntry] = {
    "arm": EnvEntry("armrl.envs.arm:ArmEnv", (
        EnvParam("resistance", float, 0.0, "resistance constant k (N s/m)", Interval(0.0)),
        EnvParam("goal", float, 0.0792, "goal position (m from home)",
                 Interval(*ARM_WORKSPACE)),
        EnvParam("start", str, "random", "evaluation starts (what the reset start 'eval' draws): "
                 "uniform over the bounds or (0, 0)", Choice(("random", "zero")), task=False),
    ), "pen moved to a goal against a resistance (thesis §3.3.5)"),
    "reach": EnvEntry("armrl.envs.reach:ReachEnv", (
        EnvParam("resistance", float, 0.0, "resistance constant k (N s/m), on every axis",
                 Interval(0.0)),
        EnvParam("goal", tuple[float, ...], (0.06, 0.03), "goal point (m from home, x first; "
                 "2 coordinates: the plane, 3: space), e.g. goal=0.06,0.03,-0.02",
                 GoalPoint()),
        EnvParam("start", str, "random", "evaluation starts: uniform over the bounds or home "
                 "at rest", Choice(("random", "zero")), task=False),
    ), "pen moved to a goal point in the plane or in space against a resistance"),
    "cartpole": EnvEntry("armrl.envs.cartpole:CartPoleEnv", (
        EnvParam("pole_mass", float, 1.0, "pole mass (kg)", Interval(1e-6)),
        EnvParam("discrete", bool, False, "actions in {-1, 1} instead of [-1, 1]"),
    ), "pole balancing, angle and angular velocity (thesis §3.3.7)"),
    "mountaincar": EnvEntry("armrl.envs.mountaincar:MountainCarEnv", (),
                            "continuous mountain car, plateau reward (thesis §4.2.1)"),
    "pendulum": EnvEntry("armrl.envs.pendulum:PendulumEnv", (
        EnvParam("g", float, 10.0, "gravitational acceleration (m/s^2)", Interval(0.0)),
    ), "pendulum swing-up on (theta, thetadot), Gymnasium's Pendulum-v1 (docs/datasets.md)"),
}


def make_env(name: str, /, *, trusted: bool = False, **params: Any) -> ArmrlEnv:
    """Make a registered environment (or ``"gym:<id>"`` for a wrapped Gymnasium one).

    ``gym:<module>:<id>`` (gymnasium imports ``<module>`` first) is made only when
    ``trusted``: the user typed it (``--env``); a name read from a file is data and
    must be plain (:func:`check_domain`).

    Examples
    --------
    >>> make_env("arm", resistance=3.0, goal=0.0792, start="zero")
    make_env('arm', resistance=3.0, goal=0.0792, start='zero')
    >>> make_env("cartpole", pole_mass="0.1", discrete="true").discrete
    True
    """
    check_domain(name, trusted)
    if name.startswith(GYM_PREFIX):
        from armrl.envs.gym_adapter import GymnasiumEnv

        return GymnasiumEnv(name[len(GYM_PREFIX):], **params)
    return ENVS[_known(name)].load()(**resolve_params(name, params))


def resolve_params(name: str, params: dict[str, Any], *, trusted: bool = False
                   ) -> dict[str, Any]:
    """Declared parameters of ``name`` with defaults filled in, each converted and checked
    (``name`` itself by :func:`check_domain`)."""
    check_domain(name, trusted)
    if name.startswith(GYM_PREFIX):
        return dict(params)
    entry = ENVS[_known(name)]
    declared = {p.name: p for p in entry.params}
    unknown = sorted(set(params) - set(declared))
    if unknown:
        known = ", ".join(declared) or "none"
        raise ParameterError(f"{name}: unknown parameter '{unknown[0]}' (known: {known})")
    return {p.name: p.coerce(name, params.get(p.name, p.default)) for p in entry.params}


def task_params(name: str, params: dict[str, Any]) -> dict[str, Any]:
    """What makes transitions of ``name`` with ``params`` a task (their dynamics and true
    reward): the declared task parameters with defaults filled in (a Gymnasium domain:
    every parameter given)."""
    resolved = resolve_params(name, params)
    if name.startswith(GYM_PREFIX):
        return resolved
    return {p.name: resolved[p.name] for p in ENVS[_known(name)].params if p.task}


def check_domain(name: str, trusted: bool = False) -> str:
    """``name``, if it may be made: a plain name (:func:`armrl.io.names.is_plain_domain`),
    or anything when ``trusted`` (typed by the user on the command line)."""
    if not trusted and not is_plain_domain(name):
        raise ParameterError(f"environment {name!r}: expected {PLAIN_DOMAIN_RULE}")
    return name


def describe_envs() -> str:
    """What ``armrl envs`` prints: each registered environment and its parameters."""
    from armrl.envs.gym_tasks import GYM_TASKS

    lines = []
    for name, entry in ENVS.items():
        lines.append(f"{name}: {entry.help}")
        lines += [f"    {p.name} ({p.type.__name__}, default {p.default!r}): {p.help}"
                  for p in entry.params]
    lines.append("gym:<id>: any Gymnasium environment with Box spaces (needs gymnasium); true "
                 f"reward, sampling starts and success known for {', '.join(GYM_TASKS)}")
    return "\n".join(lines)


def parse_param_strings(items: Iterable[str]) -> dict[str, str]:
    """``["k=v", ...]`` from the command line into a dict (values still strings)."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--param {item!r}: expected KEY=VALUE")
        if key.strip() in out:  # the last would silently win
            raise ParameterError(f"--param {key.strip()}: given twice "
                                 f"({out[key.strip()]!r} and {value.strip()!r})")
        out[key.strip()] = value.strip()
    return out


def _known(name: str) -> str:
    if not name:
        raise ParameterError(f"no environment named: give --env NAME (or a manifest's "
                             f"domain; known: {', '.join(ENVS)}, or gym:<id>)")
    if name not in ENVS:
        raise ParameterError(
            f"unknown environment {name!r} (known: {', '.join(ENVS)}, or gym:<id>)")
    return name
