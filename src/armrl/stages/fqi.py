"""Stage ``fqi``: continuous-action Fitted Q-Iteration on stored transitions (SPEC 4.5)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from armrl.envs import make_env
from armrl.envs.core import ArmrlEnv
from armrl.errors import InputDataError
from armrl.io.atomic import atomic_write_text
from armrl.io.tables import write_table
from armrl.io.transitions import Transitions, concat_transitions, read_transitions
from armrl.params import build_params, params_dict
from armrl.rl.fqi import FQIParams, fitted_q_iteration
from armrl.rl.policies import save_policy
from armrl.rl.reward import load_reward
from armrl.stages.base import InputSpec, StageContext, StageSpec

OUTPUTS = {"pi_tree": "pi_tree.joblib", "pi_tabular": "pi_tabular.joblib",
           "iterations": "iterations.parquet", "summary": "summary.json"}


def rewards_for(samples: Transitions, env: ArmrlEnv, reward: str | os.PathLike | None,
                where: str) -> np.ndarray:
    """The rewards FQI backs up: a reward artifact's, the environment's true reward
    (``"true"``), or the samples' own (``None``; every one must then be known)."""
    if reward is None:
        missing = np.flatnonzero(~np.isfinite(samples.r))
        if missing.size:
            raise InputDataError(f"{where}: row {missing[0]}, column 'r': unknown reward; give "
                                 "--reward REWARD.joblib or --reward true to relabel")
        return samples.r
    if str(reward) == "true":
        return env.outcome(samples.s, samples.a, samples.s2)[0]
    return load_reward(reward).reward(samples.s, samples.a)


def fqi_to_folder(sample_paths: list, out_dir: str | os.PathLike, params: FQIParams,
                  rng: np.random.Generator, reward: str | os.PathLike | None = None,
                  progress=None) -> dict:
    """Read and join the samples, relabel, run FQI, write the outputs; returns the summary."""
    samples = concat_transitions([read_transitions(p) for p in sample_paths],
                                 [str(p) for p in sample_paths])
    if not samples.domain:
        raise InputDataError(f"{sample_paths[0]}: metadata names no domain")
    env = make_env(samples.domain, **samples.params)
    r = rewards_for(samples, env, reward, str(sample_paths[0]))
    result = fitted_q_iteration(samples, env, params, rng, reward=r, progress=progress)
    out = {k: Path(out_dir) / v for k, v in OUTPUTS.items()}
    meta = {**params_dict(params), "samples": [str(p) for p in sample_paths],
            "reward": None if reward is None else str(reward)}
    save_policy(out["pi_tree"], result.pi_tree, meta)
    save_policy(out["pi_tabular"], result.pi_tabular, meta)
    write_table(out["iterations"], result.log, meta=meta)
    summary = {"transitions": len(samples), "domain": env.name, "env_params": env.params,
               **result.settings, "time_s": float(np.sum(result.log["time_s"])),
               "last": {k: v[-1] for k, v in result.log.items()}}
    atomic_write_text(out["summary"], json.dumps(summary, indent=2) + "\n")
    return summary


def fqi_command(samples: list[str], out_dir: str, *, reward: str | None, seed: int,
                progress=None, **values) -> dict:
    """``armrl fqi``."""
    params = build_params(FQIParams, values, "fqi")
    return fqi_to_folder(samples, out_dir, params, np.random.default_rng(seed), reward, progress)


def run(ctx: StageContext) -> dict:
    paths = [p for key in ("samples", "more_samples") if (p := ctx.inputs.get(key))]
    return fqi_to_folder(paths, ctx.outputs["pi_tree"].parent, ctx.params, ctx.rng(),
                         ctx.inputs.get("reward") or "true")


STAGE = StageSpec(
    name="fqi",
    help="continuous-action FQI on transitions: pi_tree and pi_tabular",
    params=FQIParams,
    run=run,
    outputs=OUTPUTS,
    inputs={"samples": InputSpec("transitions (e.g. random samples)"),
            "more_samples": InputSpec("more transitions (e.g. expert samples)", optional=True),
            "reward": InputSpec("reward artifact to relabel with (else the true reward)",
                                optional=True)},
)
