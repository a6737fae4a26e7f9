"""Stage ``fqi``: continuous-action Fitted Q-Iteration on stored transitions (Alg. 5.3, 5.4)."""

from __future__ import annotations

import json
from pathlib import Path

from armrl.io.atomic import atomic_write_text
from armrl.io.hashing import file_ref
from armrl.io.provenance import of_env
from armrl.io.tables import write_table
from armrl.params import check_memory, check_time, params_dict
from armrl.rl.params import FQIParams
from armrl.stages.base import Command, InputSpec, StageContext, StageSpec
from armrl.stages.samples import REWARD_HELP, REWARD_WORDS, read_samples, rewards_for, samples_env


def run(ctx: StageContext) -> dict:
    """Read and join the samples, relabel them, run FQI, write the outputs; returns the
    summary."""
    from armrl.rl.fqi import fitted_q_iteration
    from armrl.rl.policies import save_policy

    paths = ctx.paths("samples", "more_samples")
    samples = read_samples(paths)
    env = samples_env(samples)
    # an ensemble's trees: up to 2 n / min_leaf nodes each, a few 8-byte arrays per node
    params = ctx.params
    check_memory(params.ensemble * 2.0 * len(samples) / params.leaf_size * 8 * 8,
                 f"--ensemble {params.ensemble} on {len(samples):,} transitions")
    # every iteration fits a tree on every transition: at least ~0.1 us per transition
    # (one tree at 15,000 transitions takes 10-60 ms, docs/design.md §6.6)
    iterations = params.n_init + params.n_fqi + 1
    check_time(1e-7 * iterations * params.ensemble * len(samples),
               f"--n-init {params.n_init} + --n-fqi {params.n_fqi} iterations"
               f"{f' x --ensemble {params.ensemble}' if params.ensemble > 1 else ''} on "
               f"{len(samples):,} transitions")
    reward = ctx.inputs.get("reward")
    r = rewards_for(samples, env, reward, str(paths[0]))
    result = fitted_q_iteration(samples, env, ctx.params, ctx.rng(), reward=r,
                                progress=ctx.progress, where=str(paths[0]))
    ctx.timings["fqi_s"] = result.time_s
    box = {k: v for k, v in result.settings.items() if k in ("basis_low", "basis_high",
                                                              "box_from")}
    meta = {**params_dict(ctx.params), **box, "samples": [file_ref(p) for p in paths],
            "reward": file_ref(reward) if isinstance(reward, Path) else reward or "true"}
    save_policy(ctx.outputs["pi_tree"], result.pi_tree, meta, of_env(env))
    save_policy(ctx.outputs["pi_linear"], result.pi_linear, meta, of_env(env))
    write_table(ctx.outputs["iterations"], result.log, meta=meta)
    summary = {"transitions": len(samples), "domain": env.name, "env_params": env.params,
               **result.settings,
               "last": {k: v[-1] for k, v in result.log.items()}}
    atomic_write_text(ctx.outputs["summary"], json.dumps(summary, indent=2) + "\n")
    return summary


def _render(summary: dict, ctx: StageContext) -> str:
    last = summary["last"]
    return (f"{summary['iterations']} iterations on {summary['transitions']} transitions in "
            f"{ctx.timings['fqi_s']:.1f} s; last Q-model {last['nodes']} nodes, depth "
            f"{last['depth']}, Bellman residual {last['bellman_residual']:.4g}; wrote "
            f"{ctx.outputs['summary'].parent}")


STAGE = StageSpec(
    name="fqi",
    help="Fitted Q-Iteration with continuous actions on regression trees (Ch. 5): pi_tree "
         "and pi_linear.",
    params=FQIParams,
    run=run,
    outputs={"pi_tree": "pi_tree.joblib", "pi_linear": "pi_linear.joblib",
             "iterations": "iterations.parquet", "summary": "summary.json"},
    inputs={"samples": InputSpec("transitions (repeatable: random and expert samples are "
                                 "joined)", many=True),
            "more_samples": InputSpec("more transitions (e.g. expert samples)", optional=True,
                                      manifest_only=True),
            "reward": InputSpec(REWARD_HELP, optional=True, words=REWARD_WORDS)},
    command=Command(
        "fqi", output="*", output_kind="folder", render=_render,
        options={"n_jobs": ("--jobs", "-j")},
        output_help="Folder for pi_tree.joblib, pi_linear.joblib, iterations.parquet, "
                    "summary.json.",
        examples="""\
  armrl fqi --samples random.parquet --samples expert.parquet --reward reward.joblib \\
      --gamma 0.99 --n-init 100 --n-fqi 5 --max-depth 30 -o fqi/
  armrl fqi --samples random.parquet --ensemble 50 --jobs 2 -o fqi/"""),
)
