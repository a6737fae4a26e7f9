"""Stage ``expert``: train a DPG expert on the true reward and roll it out (§4.5.3).

The thesis's IRL protocol for domains with a known reward: the expert's
policy, then ``n`` transitions of it (whole episodes from the evaluation
starts) as the demonstrations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from armrl.io.provenance import of_env
from armrl.io.transitions import write_transitions
from armrl.params import Interval, params_dict
from armrl.rl.params import LearnParams
from armrl.stages.base import StageContext, StageSpec
from armrl.stages.sample import summarize


@dataclass(frozen=True)
class ExpertParams(LearnParams):
    """``learn`` settings for the expert plus the number of demonstration transitions.

    Attributes
    ----------
    n : transitions rolled out from the expert's best policy.
    """

    n: int = 3000

    constraints: ClassVar = {**LearnParams.constraints, "n": Interval(1)}


def run(ctx: StageContext) -> dict:
    from armrl.rl.learn import learn
    from armrl.rl.policies import save_policy
    from armrl.rl.rollout import declared_rate, rollout_policy

    env = ctx.make_env()
    rng = ctx.rng()
    result = learn(env, ctx.params, rng)
    policy = result.best_policy()
    save_policy(ctx.outputs["policy"], policy, {**params_dict(ctx.params), **result.champion},
                of_env(env))
    demos = rollout_policy(env, policy, ctx.params.n, rng, start=ctx.params.start)
    write_transitions(ctx.outputs["transitions"], demos)
    return {"expert_return": result.champion["mean_return"],
            "expert_success_rate": declared_rate(env, result.champion["success_rate"]),
            **summarize(demos)}


STAGE = StageSpec(
    name="expert",
    help="a DPG expert trained on the true reward, and its demonstrations",
    params=ExpertParams,
    run=run,
    outputs={"policy": "policy.joblib", "transitions": "transitions.parquet"},
)
