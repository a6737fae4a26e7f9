"""Stage ``irl``: a reward from expert and random transitions (docs/design.md §7, thesis Ch. 4)."""

from __future__ import annotations

import json

import numpy as np

from armrl.errors import InputDataError
from armrl.io.atomic import atomic_write_text
from armrl.io.hashing import file_ref
from armrl.io.provenance import of_env
from armrl.io.transitions import Transitions
from armrl.irl.params import IRLParams
from armrl.params import params_dict
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec
from armrl.stages.samples import checked_transitions, samples_env


def run(ctx: StageContext) -> dict:
    """Read both transition files, fit the reward, save it (with the fit report in its
    sidecar params); returns the report."""
    from armrl.irl import fit_irl
    from armrl.rl.reward import save_reward

    expert_path, random_path = ctx.inputs["expert"], ctx.inputs["random"]
    expert, random = checked_transitions(expert_path), checked_transitions(random_path)
    _refuse_degenerate(expert, random, expert_path, random_path)
    env = _env_of(expert, random, expert_path, random_path)
    result = fit_irl(expert, random, env, ctx.params, ctx.rng())
    ctx.timings["fit_s"] = result.fit_time_s
    save_reward(ctx.outputs["reward"], result.reward,
                {**params_dict(ctx.params), "report": result.report, "domain": env.name,
                 "env_params": env.params, "expert": file_ref(expert_path),
                 "random": file_ref(random_path)}, of_env(env))
    if ctx.outputs.get("report"):
        atomic_write_text(ctx.outputs["report"], json.dumps(result.report, indent=2) + "\n")
    return result.report


def _refuse_degenerate(expert: Transitions, random: Transitions, expert_path, random_path
                       ) -> None:
    """IRL learns how demonstrations differ from random samples: not from one
    transition, nor from the random samples themselves (docs/design.md §3.1)."""
    if len(expert) < 2:
        raise InputDataError(f"{expert_path}: {len(expert)} expert transition; IRL needs at "
                             "least 2 (demonstrations of the task)")
    if len(expert) == len(random) and np.array_equal(_sorted_rows(expert),
                                                     _sorted_rows(random)):
        raise InputDataError(f"{expert_path}: the same transitions as {random_path} "
                             "(--random); give demonstrations as --expert")


def _sorted_rows(tr: Transitions) -> np.ndarray:
    rows = np.column_stack([tr.s, tr.a, tr.s2])
    return rows[np.lexsort(rows.T[::-1])]


def _env_of(expert: Transitions, random: Transitions, expert_path, random_path):
    """The domain both files come from (their metadata), the random file's parameters (or,
    without them, the expert file's: of several tasks, those they share, the others at
    their defaults; :func:`~armrl.stages.samples.samples_env`); the reward records them."""
    if expert.domain and random.domain and expert.domain != random.domain:
        raise InputDataError(f"{expert_path}: domain {expert.domain!r} differs from "
                             f"{random_path}'s {random.domain!r}")
    domain = random.domain or expert.domain
    if not domain:
        raise InputDataError(f"{random_path}: metadata names no domain")
    return samples_env(random if random.domain else expert)


def _render(report: dict, ctx: StageContext) -> str:
    ll = report["score_held_out_log_likelihood"]
    sizes = "; ".join(f"{k.replace('_', ' ')}: depth {v['depth']}, {v['leaves']} leaves"
                      for k, v in report.items() if k.endswith("_tree"))
    return "\n".join([
        f"{ctx.params.algorithm}: {report['expert_transitions']} expert + "
        f"{report['random_transitions']} random transitions, gamma {report['gamma']}",
        f"  score held-out log-likelihood per sample: {'n/a' if ll is None else f'{ll:.4f}'} "
        f"(train {report['score_train_log_likelihood']:.4f})",
        f"  reward range [{report['reward_range'][0]:.4g}, {report['reward_range'][1]:.4g}], "
        f"fit RMSE {report['reward_fit_rmse']:.4g}" + (f"; {sizes}" if sizes else ""),
        *_mapped(report),
        f"  wrote {ctx.outputs['reward']} ({ctx.timings['fit_s']:.2f} s)"])


def _mapped(report: dict) -> list[str]:
    """The line that says how the reward was mapped for its episode ends, if it was."""
    onto = {"worst": "[0, 1] (an episode's end the worst step)",
            "best": "[-1, 0] (an episode's end the best step)"}.get(report.get("absorbing"))
    return [f"  learners see it mapped onto {onto} (absorbing {report['absorbing']})"] \
        if onto else []


STAGE = StageSpec(
    name="irl",
    help="Learn a reward from demonstrations with cascaded supervised IRL (D-, T-, CT-CSIRL).",
    params=IRLParams,
    run=run,
    outputs={"reward": "reward.joblib", "report": "report.json"},
    inputs={"expert": InputSpec("expert transitions (demonstrations), Parquet"),
            "random": InputSpec("random transitions from the task's simulator, Parquet")},
    command=Command(
        "irl", output="reward", output_help="Reward artifact to write (.joblib).",
        options={"min_samples_leaf": ("--min-leaf",)}, render=_render, examples="""\
  armrl irl --expert demos.parquet --random random.parquet --algorithm ct-csirl \\
      --gamma 0.99 --max-depth 20 -o reward.joblib
  armrl irl --expert expert.parquet --random random.parquet --algorithm d-csirl \\
      --features tabular -o reward.joblib"""),
)
