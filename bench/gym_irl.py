"""The IRL path on Gymnasium's tasks: expert -> CT-CSIRL -> learners, against learners on
the true reward (issue 24's target: within 20% of them; docs/irl.md, "The episode's end").

Per task and seed, configs/gym_mujoco.yaml's protocol in process: a DPG expert on the true
reward (10 learners x 200 cycles, its kept policy), 3,000 of its transitions and 5,000
random ones from the sampling starts, then per IRL variant of ``--variants`` CT-CSIRL
(depth 10) and 10 learners x 200 cycles on its reward; every learner set's kept policy
(``policy_best``) on 100 fresh episodes of the true reward.  Printed: each variant's mean
+- sd over seeds and its gap to the true-reward learners (the gap of the means, over the
true-reward learners' |mean|).  Variants (``IRLParams`` fields, ``-`` for the defaults):

    default         every field unset: the task's defaults (a MuJoCo task's:
                    ``density-worst``, docs/irl.md)
    thesis-zero     the thesis's: its reward tree on r_hat, its Q (eq. 4.6), the reward as
                    fitted (the learners' value 0 after an end)
    score-END       the score's own agreement (``reward_model: score``), the thesis's Q
    density-END     the same with the density Q (``score_q: density``)
    *-worst, *-best the reward mapped onto [0, 1] / [-1, 0] by its fitted range (the end
                    the worst / the best: ``absorbing``), *-zero as fitted

    python bench/gym_irl.py [--tasks InvertedPendulum-v5 Reacher-v5] [--seeds 0 1 2]
                            [--variants default thesis-zero] [--cycles 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.irl import IRLParams, fit_irl
from armrl.irl.params import ABSORBING
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import evaluate, rollout_policy, sample_random

VARIANTS = {"default": {}}
for _model, _q in (("thesis", ("tree", "probability")), ("score", ("score", "probability")),
                   ("density", ("score", "density"))):
    for _end in ABSORBING:
        VARIANTS[f"{_model}-{_end}"] = {"reward_model": _q[0], "score_q": _q[1],
                                        "absorbing": _end}


def kept_return(env, params: LearnParams, rng: np.random.Generator, reward=None) -> float:
    result = learn(env, params, rng, reward=reward)
    return float(evaluate(env, result.best_policy().act, 100,
                          np.random.default_rng(7)).returns.mean())


def one_seed(task: str, seed: int, variants: list[str], cycles: int) -> dict:
    env = make_env(f"gym:{task}")
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)]
    params = LearnParams(learners=10, cycles=cycles, eval_episodes=2, final_episodes=10)
    expert = learn(env, LearnParams(learners=10, cycles=200, eval_episodes=2,
                                    final_episodes=10), rngs[0]).best_policy()
    demos = rollout_policy(env, expert, 3000, rngs[0])
    random = sample_random(env, 5000, rngs[1])
    out = {"expert": float(evaluate(env, expert.act, 100, np.random.default_rng(7))
                           .returns.mean()),
           "true": kept_return(env, params, np.random.default_rng(rngs[2].integers(2**32)))}
    learn_seed = int(rngs[3].integers(2**32))
    for name in variants:
        fit = fit_irl(demos, random, env, IRLParams(max_depth=10, **VARIANTS[name]), rngs[1])
        out[name] = kept_return(env, params, np.random.default_rng(learn_seed), fit.reward)
        out[f"{name}:absorbing"] = fit.report.get("absorbing", "zero")
    return out


def main() -> None:
    stop_workers_on_signals()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["InvertedPendulum-v5", "Reacher-v5"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--variants", nargs="+", default=["default", "thesis-zero"],
                        choices=list(VARIANTS))
    parser.add_argument("--cycles", type=int, default=200)
    args = parser.parse_args()
    print(f"kept policy of 10 learners x {args.cycles} cycles on 100 episodes of the true "
          f"reward; mean +- sd over seeds {args.seeds}")
    for task in args.tasks:
        start = time.perf_counter()
        runs = []
        for seed in args.seeds:
            runs.append(one_seed(task, seed, args.variants, args.cycles))
            print(f"  {task} seed {seed}: " + ", ".join(
                f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}"
                for k, v in runs[-1].items()), flush=True)
        true = np.mean([r["true"] for r in runs])
        print(f"{task} ({time.perf_counter() - start:.0f} s)")
        for name in ["expert", "true", *args.variants]:
            values = np.array([r[name] for r in runs])
            gap = "" if name in ("expert", "true") else \
                f"  gap {(true - values.mean()) / abs(true):+.1%}"
            print(f"  {name:13s} {values.mean():9.1f} +- {values.std():6.1f}{gap}")


if __name__ == "__main__":
    main()
