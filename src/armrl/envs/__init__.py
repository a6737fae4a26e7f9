"""Environments: arm, cart-pole, mountain car (thesis §3.3.5, §3.3.7, §4.2.1), pendulum, and a
Gymnasium adapter; :func:`check_env` checks any of them, or your own, against the contract
documented in :class:`ArmrlEnv`."""

from armrl.envs.arm import ArmEnv
from armrl.envs.cartpole import CartPoleEnv
from armrl.envs.check import EnvContractError, check_env
from armrl.envs.core import STARTS, ArmrlEnv, VectorEnv
from armrl.envs.mountaincar import MountainCarEnv
from armrl.envs.pendulum import PendulumEnv
from armrl.envs.registry import (
    ENVS,
    describe_envs,
    make_env,
    parse_param_strings,
    resolve_params,
)
from armrl.envs.spaces import Box

__all__ = ["ENVS", "STARTS", "ArmEnv", "ArmrlEnv", "Box", "CartPoleEnv", "EnvContractError",
           "MountainCarEnv", "PendulumEnv", "VectorEnv", "check_env", "describe_envs", "make_env",
           "parse_param_strings", "resolve_params"]
