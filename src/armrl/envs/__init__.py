"""Environments: arm, cart-pole, mountain car (thesis §3.3.5, §3.3.7, §4.2.1), pendulum, and a
Gymnasium adapter; :func:`check_env` checks any of them, or your own, against the contract
documented in :class:`ArmrlEnv`."""

from armrl.lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "ArmEnv": "arm",
    "CartPoleEnv": "cartpole",
    "EnvContractError": "check",
    "check_env": "check",
    "ArmrlEnv": "core",
    "STARTS": "spaces",
    "VectorEnv": "core",
    "MountainCarEnv": "mountaincar",
    "PendulumEnv": "pendulum",
    "ENVS": "registry",
    "describe_envs": "registry",
    "make_env": "registry",
    "parse_param_strings": "registry",
    "resolve_params": "registry",
    "Box": "spaces",
})
__all__ = sorted(__dir__())
