"""Stage ``sample``: transitions from a simulator, random or from a saved policy (SPEC 4.2)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armrl.envs import make_env, parse_param_strings
from armrl.envs.core import ArmrlEnv
from armrl.io.transitions import Transitions, write_transitions
from armrl.params import Choice, Interval, build_params
from armrl.rl.policies import load_policy
from armrl.rl.rollout import rollout_policy, sample_random
from armrl.stages.base import InputSpec, StageContext, StageSpec


@dataclass(frozen=True)
class SampleParams:
    """Parameters of ``sample``.

    Attributes
    ----------
    n : number of transitions; the last episode is cut there.
    episode_steps : episode length limit; default 10 for random samples
        (§5.3.2), the environment's own limit for policy rollouts.
    start : ``"auto"`` (sampling starts for random samples, evaluation starts
        for policy rollouts), ``"eval"`` or ``"sampling"``.
    """

    n: int = 3000
    episode_steps: int | None = None
    start: str = "auto"

    constraints: ClassVar = {"n": Interval(1), "episode_steps": Interval(1),
                             "start": Choice(("auto", "eval", "sampling"))}


def sample(env: ArmrlEnv, params: SampleParams, rng: np.random.Generator,
           policy_path: str | os.PathLike | None = None) -> Transitions:
    """Random transitions (no policy) or whole-episode rollouts of a saved policy."""
    if policy_path is None:
        start = "sampling" if params.start == "auto" else params.start
        return sample_random(env, params.n, rng, episode_steps=params.episode_steps or 10,
                             start=start)
    start = "eval" if params.start == "auto" else params.start
    return rollout_policy(env, load_policy(policy_path), params.n, rng,
                          episode_steps=params.episode_steps, start=start)


def summarize(tr: Transitions) -> dict:
    """A few numbers about a batch of transitions, for stage records and the CLI."""
    return {"transitions": len(tr), "episodes": tr.n_episodes,
            "terminated": int(tr.terminated.sum()),
            "mean_reward": float(np.nanmean(tr.r)) if np.isfinite(tr.r).any() else None}


def run(ctx: StageContext) -> dict:
    tr = sample(ctx.make_env(), ctx.params, ctx.rng(), ctx.inputs.get("policy"))
    write_transitions(ctx.outputs["transitions"], tr)
    return summarize(tr)


STAGE = StageSpec(
    name="sample",
    help="transitions from the task's simulator: uniform random, or rollouts of a policy",
    params=SampleParams,
    run=run,
    outputs={"transitions": "transitions.parquet"},
    inputs={"policy": InputSpec("policy artifact to roll out (random actions if absent)",
                                optional=True)},
)


def sample_to_file(env_name: str, param_strings: tuple[str, ...] | list[str],
                   output: str | os.PathLike, *, seed: int = 0,
                   policy_path: str | os.PathLike | None = None, **values) -> dict:
    """``armrl sample``: make the environment, sample, write ``output``; returns the summary."""
    env = make_env(env_name, **parse_param_strings(param_strings))
    params = build_params(SampleParams, values, "sample")
    tr = sample(env, params, np.random.default_rng(seed), policy_path)
    write_transitions(output, tr)
    return summarize(tr)
