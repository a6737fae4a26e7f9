"""Stage ``evaluate``: returns, success rate and steps of a saved policy on the true reward."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armrl.envs import make_env, parse_param_strings
from armrl.envs.core import ArmrlEnv
from armrl.io.atomic import atomic_write_text
from armrl.io.transitions import write_transitions
from armrl.params import Choice, Interval, build_params
from armrl.rl.learn import START_CHOICES
from armrl.rl.policies import load_policy
from armrl.rl.rollout import EpisodeBatch, checked_act, evaluate, to_transitions
from armrl.stages.base import InputSpec, StageContext, StageSpec


@dataclass(frozen=True)
class EvaluateParams:
    """Parameters of ``evaluate``.

    Attributes
    ----------
    episodes : number of evaluation episodes.
    start : ``"random"`` (the domain's evaluation starts) or ``"zero"``.
    """

    episodes: int = 100
    start: str = "random"

    constraints: ClassVar = {"episodes": Interval(1), "start": Choice(tuple(START_CHOICES))}


def evaluate_policy(env: ArmrlEnv, policy_path: str | os.PathLike, params: EvaluateParams,
                    rng: np.random.Generator, trajectories: str | os.PathLike | None = None
                    ) -> dict:
    """Evaluate a policy artifact; optionally write its episodes; returns the summary dict."""
    act = checked_act(env, load_policy(policy_path))
    keep: list[EpisodeBatch] = []
    ev = evaluate(env, act, params.episodes, rng, start=START_CHOICES[params.start], keep=keep)
    if trajectories is not None:
        flats, first = [], 0
        for eb in keep:
            flats.append(eb.flat(first_episode=first))
            first += eb.alive.shape[0]
        write_transitions(trajectories, to_transitions(
            env, {k: np.concatenate([f[k] for f in flats]) for k in flats[0]}))
    return {**ev.summary(), "episodes": params.episodes,
            "min_return": float(ev.returns.min()), "max_return": float(ev.returns.max())}


def evaluate_to_files(env_name: str, param_strings, policy_path: str, *, seed: int,
                      trajectories: str | None = None, **values) -> dict:
    """``armrl evaluate``."""
    env = make_env(env_name, **parse_param_strings(param_strings))
    params = build_params(EvaluateParams, values, "evaluate")
    return evaluate_policy(env, policy_path, params, np.random.default_rng(seed), trajectories)


def run(ctx: StageContext) -> dict:
    summary = evaluate_policy(ctx.make_env(), ctx.inputs["policy"], ctx.params, ctx.rng(),
                              ctx.outputs["trajectories"])
    atomic_write_text(ctx.outputs["evaluation"], json.dumps(summary, indent=2) + "\n")
    return summary


STAGE = StageSpec(
    name="evaluate",
    help="evaluate a policy on the task's true reward",
    params=EvaluateParams,
    run=run,
    outputs={"evaluation": "evaluation.json", "trajectories": "trajectories.parquet"},
    inputs={"policy": InputSpec("policy artifact to evaluate")},
)
