"""Stage ``evaluate``: returns, success rate and steps of a saved policy on the true reward."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from armrl.envs.spaces import STARTS
from armrl.io.atomic import atomic_write_text
from armrl.io.provenance import of_env
from armrl.io.transitions import write_transitions
from armrl.params import Choice, Interval, check_memory
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv


@dataclass(frozen=True)
class EvaluateParams:
    """Parameters of ``evaluate``.

    Attributes
    ----------
    episodes : number of evaluation episodes.
    start : where episodes start, a word of :data:`armrl.envs.STARTS` (``"eval"``: the
        domain's evaluation starts; ``"zero"``; ``"sampling"``).
    """

    episodes: int = 100
    start: str = "eval"

    constraints: ClassVar = {"episodes": Interval(1), "start": Choice(STARTS)}


def evaluate_policy(env: ArmrlEnv, policy_path: str | os.PathLike, params: EvaluateParams,
                    rng: np.random.Generator, trajectories: str | os.PathLike | None = None
                    ) -> dict:
    """Evaluate a policy artifact; optionally write its episodes; returns the summary dict."""
    from armrl.rl.policies import load_policy
    from armrl.rl.rollout import EpisodeBatch, checked_act, evaluate, to_transitions

    act = checked_act(env, load_policy(policy_path, of_env(env)))
    keep: list[EpisodeBatch] = []
    ev = evaluate(env, act, params.episodes, rng, start=params.start, keep=keep)
    if trajectories is not None:
        flats, first = [], 0
        for eb in keep:
            flats.append(eb.flat(first_episode=first))
            first += eb.alive.shape[0]
        write_transitions(trajectories, to_transitions(
            env, {k: np.concatenate([f[k] for f in flats]) for k in flats[0]}))
    return {**ev.summary(env), "episodes": params.episodes,
            "min_return": float(ev.returns.min()), "max_return": float(ev.returns.max())}


def run(ctx: StageContext) -> dict:
    env = ctx.make_env()
    # per episode its return, success and length; with -o every step's row as well
    row = 8 * (2 * len(env.state_names) + len(env.action_names) + 6)
    steps = env.max_episode_steps if ctx.outputs.get("trajectories") else 0
    check_memory(ctx.params.episodes * (24.0 + 2 * row * steps),
                 f"--episodes {ctx.params.episodes}")
    summary = evaluate_policy(env, ctx.inputs["policy"], ctx.params, ctx.rng(),
                              ctx.outputs.get("trajectories"))
    if ctx.outputs.get("evaluation"):
        atomic_write_text(ctx.outputs["evaluation"], json.dumps(summary, indent=2) + "\n")
    return summary


def _render(summary: dict, ctx: StageContext) -> str:
    from armrl.rl.rollout import success_text

    return (f"{summary['episodes']} episodes: mean return {summary['mean_return']:.2f} "
            f"(min {summary['min_return']:.1f}, max {summary['max_return']:.1f}), "
            f"{success_text(summary['success_rate'])}, mean steps {summary['mean_steps']:.1f}")


STAGE = StageSpec(
    name="evaluate",
    help="Evaluate a saved policy on the true reward: return, success rate, steps.",
    params=EvaluateParams,
    run=run,
    outputs={"evaluation": "evaluation.json", "trajectories": "trajectories.parquet"},
    inputs={"policy": InputSpec("policy artifact (from learn, fqi or models)")},
    command=Command(
        "evaluate", env=True, output="trajectories", output_required=False, render=_render,
        output_help="Write the evaluation episodes as transitions (Parquet).", examples="""\
  armrl evaluate --policy out/policy_best.joblib --env arm --param resistance=3.0 \\
      --param goal=0.0792 --episodes 100 --json"""),
)
