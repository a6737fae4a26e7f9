"""Environments (SPEC 2): arm, cart-pole, mountain car, and a Gymnasium adapter."""

from armrl.envs.arm import ArmEnv
from armrl.envs.cartpole import CartPoleEnv
from armrl.envs.core import ArmrlEnv, VectorEnv
from armrl.envs.mountaincar import MountainCarEnv
from armrl.envs.registry import ENVS, make_env, parse_param_strings, resolve_params
from armrl.envs.spaces import Box

__all__ = ["ENVS", "ArmEnv", "ArmrlEnv", "Box", "CartPoleEnv", "MountainCarEnv", "VectorEnv",
           "make_env", "parse_param_strings", "resolve_params"]
