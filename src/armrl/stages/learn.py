"""Stage ``learn``: COPDAC-Q learners on the true or a learned reward (Fig. 4.2;
docs/design.md §8)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from armrl.io.provenance import of_env
from armrl.io.tables import write_table
from armrl.io.transitions import write_transitions
from armrl.params import check_memory, params_dict
from armrl.rl.params import LearnParams
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec
from armrl.stages.samples import read_demonstrations

if TYPE_CHECKING:
    from armrl.envs.core import ArmrlEnv
    from armrl.transfer import LearnResult

OUTPUTS = {"curve": "curve.parquet", "policy_best": "policy_best.joblib",
           "policy_final": "policy_final.joblib", "trajectories": "trajectories.parquet",
           "bias": "bias.parquet"}


def write_learn_outputs(env: ArmrlEnv, result: LearnResult, outputs: dict[str, Path],
                        params: dict) -> dict:
    """Write the curve, best and final policies and Fig. 4.3's trajectories; returns a summary."""
    from armrl.rl.policies import save_policy
    from armrl.rl.rollout import declared_rate
    from armrl.transfer import BIAS_COLUMNS

    C, L = result.mean_return.shape
    cycle, learner = np.meshgrid(np.arange(C), np.arange(L), indexing="ij")
    write_table(outputs["curve"], {
        "learner": learner.ravel(), "cycle": cycle.ravel(),
        "mean_return": result.mean_return.ravel(), "success_rate": result.success_rate.ravel(),
        "mean_steps": result.mean_steps.ravel(), "zero_return": result.zero_return.ravel(),
        "zero_success": result.zero_success.ravel(), "learn_steps": result.learn_steps.ravel(),
    }, meta={"domain": env.name, "env_params": env.params, "settings": _plain(result.settings)})
    champ = result.champion
    best_learner = champ["learner"]
    final_learner = int(np.nanargmax(result.mean_return[-1]))
    save_policy(outputs["policy_best"], result.best_policy(), {**params, **champ}, of_env(env))
    save_policy(outputs["policy_final"], result.policy(result.theta_final[final_learner]),
                {**params, "learner": final_learner, "cycle": C - 1}, of_env(env))
    write_transitions(outputs["trajectories"], _trajectories(env, result, best_learner))
    log = result.bias_log or {k: [] for k in BIAS_COLUMNS}
    write_table(outputs["bias"], {k: np.asarray(log[k], dtype=BIAS_COLUMNS[k]) for k in log},
                meta={"matchings": len(log["step"])})
    window = max(1, C // 10)
    return {"best_learner": best_learner, "best_cycle": champ["cycle"],
            "best_return": champ["mean_return"],
            "best_success_rate": declared_rate(env, champ["success_rate"]),
            "last_window": window,
            "last_mean_return": float(np.nanmean(result.mean_return[-window:])),
            "last_success_rate": declared_rate(env, np.nanmean(result.success_rate[-window:]))}


def learn_timings(result: LearnResult) -> dict[str, float]:
    """The learners' wall times and learning rate (``ctx.timings``, never the summary)."""
    return {"learn_s": result.learn_time_s, "eval_s": result.eval_time_s,
            "learn_steps_per_s": float(np.nansum(result.learn_steps)
                                       / max(result.learn_time_s, 1e-9))}


def _trajectories(env: ArmrlEnv, result: LearnResult, learner: int):
    """Episodes from the zero state (or the evaluation start) of the champion learner's
    policy after the first episode, at its first zero-state success, and the champion
    policy itself (Fig. 4.3)."""
    from armrl.rl.rollout import run_episodes, to_transitions

    start = "zero" if np.isfinite(result.zero_return).any() else "eval"
    snapshots = [("after_first_episode", result.theta_first[learner], 0)]
    if result.first_success_cycle[learner] >= 0:
        snapshots.append(("first_success", result.theta_first_success[learner],
                          int(result.first_success_cycle[learner])))
    snapshots.append(("best", result.best_policy().theta, int(result.champion["cycle"])))
    parts, labels = [], []
    for i, (label, theta, cycle) in enumerate(snapshots):
        eb = run_episodes(env, result.policy(theta).act, 1, np.random.default_rng(i),
                          start=start)
        parts.append(eb.flat(first_episode=i))
        labels += [(label, cycle)] * len(parts[-1]["episode"])
    tr = to_transitions(env, {k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
    tr.extra = {"label": np.array([lab for lab, _ in labels]),
                "cycle": np.array([c for _, c in labels], dtype=np.int64),
                "learner": np.full(len(labels), learner, dtype=np.int64)}
    return tr


def check_learn_memory(env: ArmrlEnv, params: LearnParams) -> None:
    """Refuse learners whose main arrays cannot fit (:func:`armrl.params.check_memory`):
    per learner, the curves (cycles x 8 values) and about a dozen weight vectors (actor,
    critic, kept snapshots) over the basis (its features, counted as
    :mod:`armrl.rl.basis` does, per action)."""
    from armrl.rl.basis import make_basis

    features = float(make_basis(params.resolve(env)).n_features)
    estimate = 8.0 * params.learners * (8 * params.cycles
                                        + 12 * features * len(env.action_names))
    check_memory(estimate, f"--learners {params.learners} x --cycles {params.cycles} with "
                           f"{features:,.0f} basis features (--bins, --tilings)")
    # the evaluation episodes of all learners step as one batch: a few state and action
    # rows and counters each
    width = 4 * len(env.state_names) + 2 * len(env.action_names) + 8
    episodes = max(params.eval_episodes, params.final_episodes)
    check_memory(8.0 * params.learners * episodes * width,
                 f"--learners {params.learners} x --eval-episodes {params.eval_episodes} / "
                 f"--final-episodes {params.final_episodes} evaluation episodes")


def run(ctx: StageContext) -> dict:
    from armrl.models import open_library
    from armrl.rl.policies import load_policy
    from armrl.rl.reward import load_reward
    from armrl.transfer import learn_with_transfer

    env = ctx.make_env()
    check_learn_memory(env, ctx.params)
    reward_path, bias_path = ctx.inputs.get("reward"), ctx.inputs.get("bias")
    domain = of_env(env)
    reward = None if reward_path in (None, "true") else load_reward(reward_path, domain)
    bias = load_policy(bias_path, domain) if bias_path else None
    library = open_library(ctx.inputs["library"]) if ctx.inputs.get("library") else None
    if library is not None:
        library.check_domain(domain)
    expert = (read_demonstrations([ctx.inputs["expert"]], env.state_names)
              if ctx.inputs.get("expert") else None)
    result = learn_with_transfer(env, ctx.params, ctx.rng(), reward=reward, bias=bias,
                                 library=library, expert=expert, progress=ctx.progress)
    ctx.timings.update(learn_timings(result))
    box = {k: result.settings[k] for k in ("basis_low", "basis_high", "box_from")
           if "box_from" in result.settings}  # a box from data: recorded with the policies
    return write_learn_outputs(env, result, ctx.outputs,
                               {"seed": ctx.seed, **params_dict(ctx.params), **box})


def _render(summary: dict, ctx: StageContext) -> str:
    from armrl.rl.rollout import success_text

    return (f"last {summary['last_window']} cycles: mean return "
            f"{summary['last_mean_return']:.1f}, {success_text(summary['last_success_rate'])}; "
            f"best {summary['best_return']:.1f} (learner {summary['best_learner']}, cycle "
            f"{summary['best_cycle']}); {ctx.timings['learn_steps_per_s']:,.0f} learning "
            "steps/s; "
            f"wrote {ctx.outputs['curve'].parent}")


def _plain(settings: dict) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.items()}


STAGE = StageSpec(
    name="learn",
    help="Learn policies with COPDAC-Q deterministic policy gradient (one-hot or tile basis).",
    params=LearnParams,
    run=run,
    outputs=OUTPUTS,
    inputs={"reward": InputSpec("reward to learn on: a reward artifact (from irl), or 'true' "
                                "(the true reward; the default)", optional=True,
                                words=("true",)),
            "bias": InputSpec("bias the policy gradient toward this policy (Alg. 6.2, eq. 6.6)",
                              optional=True),
            "library": InputSpec("model library: match, solve and bias as Alg. 6.1 (writes "
                                 "bias.parquet)", optional=True),
            "expert": InputSpec("with a library, this task's demonstrations: sources whose "
                                "demonstrations end elsewhere are not matched", optional=True)},
    command=Command(
        "learn", env=True, output="*", output_kind="folder", options={"library": ("--models",)},
        render=_render,
        output_help="Folder for curve.parquet, policy_best/final.joblib, trajectories.parquet, "
                    "bias.parquet.",
        examples="""\
  armrl learn --env arm --param resistance=0.0 --param goal=0.0528 --reward true \\
      --learners 20 --cycles 500 --eval-episodes 10 --start eval --seed 0 -o out/
  armrl learn --env cartpole --param pole_mass=0.1 --param discrete=true \\
      --reward reward.joblib --cycles 20 -o out/"""),
)
