"""Provenance: the domain an artifact was made on, and the one rule that says whether
two artifacts may be combined (docs/design.md §3.3, docs/security.md).

A provenance record is plain data::

    {"domain": "arm", "env_params": {"resistance": 0.0, "goal": 0.0528},
     "states": ["theta", "omega"], "actions": ["tau"]}

It sits in every policy, reward and task-model sidecar (key ``"provenance"``) and in
a model library's index.  The rule (:func:`mismatch`): the domain name must be the
same (a ``gym:<id>`` domain: the same id) and so must the state and action variables;
the parameters may differ.  Another arm task (another goal or resistance) is a
transfer source, the thesis's point (Ch. 6); cart-pole is not.  No parameter of
armrl's domains changes the spaces: cart-pole's ``discrete`` keeps the action bounds
and maps an action to the nearer of {-1, 1} when applied, so a policy or reward of
the continuous task applies to the discrete one and back.  A parameter that did
change the variables (a gym environment's) is caught by the variables' names.

Artifacts saved before armrl recorded provenance have none (:func:`recorded` gives
None): they load with one warning naming the file, unchecked.  A reward saved by
``irl`` before then recorded ``domain`` and ``env_params`` among its params: that is
read as its provenance.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

from armrl.errors import ArmrlWarning, ArtifactError, InputDataError

KEY = "provenance"


class HasSpaces(Protocol):
    """An environment as provenance sees it (:class:`armrl.envs.core.ArmrlEnv`)."""

    name: str
    params: dict
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]


def provenance(domain: str, env_params: Mapping[str, Any], states: Sequence[str],
               actions: Sequence[str]) -> dict:
    """A provenance record (module docstring)."""
    return {"domain": str(domain), "env_params": dict(env_params), "states": list(states),
            "actions": list(actions)}


def of_env(env: HasSpaces) -> dict:
    """The provenance of what is made on ``env``."""
    return provenance(env.name, env.params, env.state_names, env.action_names)


def of_transitions(tr: Any) -> dict:
    """The provenance of what is made from transitions (their metadata)."""
    return provenance(tr.domain, tr.params, tr.state_names, tr.action_names)


def recorded(meta: Mapping[str, Any], where: str) -> dict | None:
    """The provenance a sidecar or index records, None if it records none; ArtifactError
    naming ``where`` if the record is malformed (a forged or damaged sidecar)."""
    found = meta.get(KEY)
    if found is None:
        params = meta.get("params")
        if isinstance(params, Mapping) and isinstance(params.get("domain"), str):
            return {"domain": params["domain"], "env_params": params.get("env_params") or {}}
        return None
    if not isinstance(found, Mapping) or not isinstance(found.get("domain"), str):
        raise ArtifactError(f"{where}: '{KEY}' must be an object naming its 'domain'")
    for key in ("states", "actions"):
        if key in found and not (isinstance(found[key], list)
                                 and all(isinstance(v, str) for v in found[key])):
            raise ArtifactError(f"{where}: '{KEY}.{key}' must be a list of names")
    return dict(found)


def mismatch(expected: Mapping[str, Any], found: Mapping[str, Any]) -> str | None:
    """Why ``found`` cannot be combined with ``expected`` (None: it can)."""
    if found["domain"] != expected["domain"]:
        return f"domain {found['domain']!r}"
    for key, label in (("states", "state"), ("actions", "action")):
        if key in found and key in expected and list(found[key]) != list(expected[key]):
            return (f"{found['domain']!r} {label} variables ({', '.join(found[key])}), not "
                    f"({', '.join(expected[key])})")
    return None


def same_domain(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Whether artifacts of provenance ``a`` and ``b`` may be combined."""
    return mismatch(a, b) is None


def check_domain(where: str, what: str, expected: Mapping[str, Any],
                 found: Mapping[str, Any] | None, against: str = "this command's domain"
                 ) -> None:
    """Refuse (InputDataError naming ``where``) a ``what`` of another domain than
    ``expected``'s (``against``: whose that is); warn once and accept one that records
    none (saved before armrl recorded provenance)."""
    if found is None:
        warnings.warn(f"{where}: {what} records no domain (saved before armrl recorded "
                      f"provenance); used on {expected['domain']!r} unchecked", ArmrlWarning,
                      stacklevel=3)
        return
    why = mismatch(expected, found)
    if why is not None:
        raise InputDataError(f"{where}: {what} made on {why}; {against} is "
                             f"{expected['domain']!r}")
