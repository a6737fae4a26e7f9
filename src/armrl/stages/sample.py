"""Stage ``sample``: simulator transitions, random or from a saved policy (docs/design.md §5.1)."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from armrl.envs.spaces import STARTS
from armrl.errors import ArmrlWarning, InputDataError
from armrl.io.provenance import of_env
from armrl.io.transitions import Transitions, write_transitions
from armrl.params import Choice, Interval, check_memory
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv


@dataclass(frozen=True)
class SampleParams:
    """Parameters of ``sample``.

    Attributes
    ----------
    n : number of transitions; the last episode is cut there.
    episode_steps : episode length limit; default 10 for random samples
        (§5.3.2), the environment's own limit for policy rollouts.
    start : where episodes start: ``"auto"`` (random samples: ``"sampling"`` where the
        environment can be set to a state, else ``"eval"``, said in a warning; policy
        rollouts: ``"eval"``) or one of the environments' starts (``"eval"``,
        ``"sampling"``, ``"zero"``).
    """

    n: int = 3000
    episode_steps: int | None = None
    start: str = "auto"

    constraints: ClassVar = {"n": Interval(1), "episode_steps": Interval(1),
                             "start": Choice(("auto", *STARTS))}


def sample(env: ArmrlEnv, params: SampleParams, rng: np.random.Generator,
           policy_path: str | os.PathLike | None = None) -> Transitions:
    """Random transitions (no policy) or whole-episode rollouts of a saved policy."""
    from armrl.rl.policies import load_policy
    from armrl.rl.rollout import rollout_policy, sample_random

    if policy_path is None:
        start = env.random_start if params.start == "auto" else params.start
        if start != "sampling" and params.start == "auto":
            warnings.warn(f"{env.name}: random samples start from the evaluation starts "
                          f"(start {start!r}): armrl cannot set this environment's state",
                          ArmrlWarning, stacklevel=2)
        return sample_random(env, params.n, rng, episode_steps=params.episode_steps,
                             start=start)
    start = "eval" if params.start == "auto" else params.start
    return rollout_policy(env, load_policy(policy_path, of_env(env)), params.n, rng,
                          episode_steps=params.episode_steps, start=start)


def summarize(tr: Transitions) -> dict:
    """A few numbers about a batch of transitions, for stage records and the CLI."""
    return {"transitions": len(tr), "episodes": tr.n_episodes,
            "terminated": int(tr.terminated.sum()),
            "mean_reward": float(np.nanmean(tr.r)) if np.isfinite(tr.r).any() else None}


def run(ctx: StageContext) -> dict:
    env = ctx.make_env()
    # each row: s, s2, a, r, flags and ids as float64/int64, about three copies at a time
    row = 8 * (2 * len(env.state_names) + len(env.action_names) + 6)
    check_memory(3.0 * row * ctx.params.n, f"--n {ctx.params.n}")
    tr = sample(env, ctx.params, ctx.rng(), ctx.inputs.get("policy"))
    _refuse_non_finite(tr, ctx.inputs.get("policy") or env.name)
    write_transitions(ctx.outputs["transitions"], tr)
    return summarize(tr)


def _refuse_non_finite(tr: Transitions, where) -> None:
    """A policy whose weights are not finite (or an environment that overflowed) gives NaN
    or infinite actions and states, which no reader of transitions accepts: refused
    naming the policy, instead of a file armrl cannot read back."""
    bad = ~(np.isfinite(tr.a).all(axis=1) & np.isfinite(tr.s).all(axis=1)
            & np.isfinite(tr.s2).all(axis=1))
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputDataError(f"{where}: gave a non-finite action or state at row {row} of "
                             f"{len(tr)} (action {tr.a[row].tolist()}); nothing written")


def _render(summary: dict, ctx: StageContext) -> str:
    return (f"wrote {summary['transitions']} transitions ({summary['episodes']} episodes, "
            f"{summary['terminated']} reaching a terminal state) to "
            f"{ctx.outputs['transitions']}")


STAGE = StageSpec(
    name="sample",
    help="Write simulator transitions: uniform random actions, or rollouts of a policy.",
    params=SampleParams,
    run=run,
    outputs={"transitions": "transitions.parquet"},
    inputs={"policy": InputSpec("policy artifact to roll out instead of random actions",
                                optional=True)},
    command=Command(
        "sample", env=True, output="transitions", output_help="Transitions Parquet file.",
        render=_render, examples="""\
  armrl sample --env arm --param resistance=3.0 --param goal=0.0792 \\
      --n 3000 --episode-steps 10 --seed 0 -o random.parquet
  armrl sample --env cartpole --param pole_mass=0.1 --param discrete=true \\
      --policy expert.joblib --n 3000 -o expert.parquet"""),
)
