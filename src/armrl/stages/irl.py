"""Stage ``irl``: a reward from expert and random transitions (SPEC 4.3, thesis Ch. 4)."""

from __future__ import annotations

import json
import os

import numpy as np

from armrl.envs import make_env
from armrl.errors import InputDataError
from armrl.io.atomic import atomic_write_text
from armrl.io.transitions import Transitions, read_transitions
from armrl.irl import IRLParams, fit_irl
from armrl.params import build_params, params_dict
from armrl.rl.reward import save_reward
from armrl.stages.base import InputSpec, StageContext, StageSpec


def irl_from_files(expert_path: str | os.PathLike, random_path: str | os.PathLike,
                   params: IRLParams, rng: np.random.Generator, output: str | os.PathLike
                   ) -> dict:
    """Read both transition files, fit the reward, save it (with the report in its
    sidecar params); returns the report."""
    expert, random = read_transitions(expert_path), read_transitions(random_path)
    env = _env_of(expert, random, expert_path, random_path)
    result = fit_irl(expert, random, env, params, rng)
    save_reward(output, result.reward, {**params_dict(params), "report": result.report,
                                        "domain": env.name, "env_params": env.params,
                                        "expert": str(expert_path), "random": str(random_path)})
    return result.report


def irl_command(expert: str, random: str, output: str, *, seed: int, **values) -> dict:
    """``armrl irl``."""
    params = build_params(IRLParams, values, "irl")
    return irl_from_files(expert, random, params, np.random.default_rng(seed), output)


def run(ctx: StageContext) -> dict:
    report = irl_from_files(ctx.inputs["expert"], ctx.inputs["random"], ctx.params, ctx.rng(),
                            ctx.outputs["reward"])
    atomic_write_text(ctx.outputs["report"], json.dumps(report, indent=2) + "\n")
    return report


def _env_of(expert: Transitions, random: Transitions, expert_path, random_path):
    """The domain both files come from (their metadata), the random file's parameters."""
    if expert.domain and random.domain and expert.domain != random.domain:
        raise InputDataError(f"{expert_path}: domain {expert.domain!r} differs from "
                             f"{random_path}'s {random.domain!r}")
    domain = random.domain or expert.domain
    if not domain:
        raise InputDataError(f"{random_path}: metadata names no domain")
    params = random.params if random.domain else expert.params
    return make_env(domain, **params)


STAGE = StageSpec(
    name="irl",
    help="inverse RL (D-, T-, CT-CSIRL): a reward from expert and random transitions",
    params=IRLParams,
    run=run,
    outputs={"reward": "reward.joblib", "report": "report.json"},
    inputs={"expert": InputSpec("expert transitions (demonstrations)"),
            "random": InputSpec("random transitions from the task's simulator")},
)
