"""Fig. 4.2 (thesis §4.5.3-4.5.4): CT-CSIRL on the arm, every resistance x goal.

Per combination: 10 synthetic demonstrations (``synth-logs`` + ``preprocess``),
3000 random transitions, CT-CSIRL (depth 20), then 20 learners x 500 cycles x
10 evaluation episodes from random starts on the CT-CSIRL reward, beside 20
learners on the true sparse reward with the same settings.  Printed per
combination and averaged: mean return and success rate over the last 50
cycles, and the demonstrations' own steps to the goal.  Then Fig. 4.2(b):
k = 3.0, goal 0.1017, 2 learners x 1000 cycles x 3 evaluation episodes from
the zero state: the cycle of the first success.

Targets: averaged over the combinations, CT-CSIRL learners >= -150
with success >= 90%, and no worse than the true-reward learners; from the
zero state the goal is reached; the whole protocol in < 15 min.
configs/thesis/fig4_2_arm.yaml is the same protocol as an ``armrl run`` manifest.

    python bench/fig4_2.py [--cycles 500] [--jobs 2] [--combos all|3|3.0:0.0726,0.5:0.0726]
    [--seed 0]
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
import time

import numpy as np
from joblib import Parallel, delayed

from armrl.envs import make_env
from armrl.haptics.demonstrations import PreprocessParams, preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.rl.learn import LearnParams, learn
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import GOALS, RESISTANCES, SynthLogsParams, synth_logs


def demonstrations(k: float, goal: float, seed: int):
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(goal,), resistances=(k,), trials=10,
                                                 seed=seed))
        demos, report = preprocess(f"{tmp}/raw", PreprocessParams())
    return demos, float(np.mean([t.steps for t in report.trials]))


def combination(k: float, goal: float, cycles: int, seed: int) -> dict:
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(
        [seed, int(k * 10), int(goal * 1e4)]).spawn(4)]
    env = make_env("arm", resistance=k, goal=goal, start="random")
    t0 = time.perf_counter()
    demos, demo_steps = demonstrations(k, goal, seed)
    random = sample_random(env, 3000, rngs[0])
    reward = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20),
                     rngs[1]).reward
    params = LearnParams(learners=20, cycles=cycles, eval_episodes=10)
    window = min(50, cycles)
    out = {"k": k, "goal": goal, "demo_steps": demo_steps}
    for label, fn, rng in (("ct", reward.reward, rngs[2]), ("true", None, rngs[3])):
        res = learn(env, params, rng, reward=fn)
        out[f"{label}_return"] = float(res.mean_return[-window:].mean())
        out[f"{label}_success"] = float(res.success_rate[-window:].mean())
        out[f"{label}_steps"] = float(res.mean_steps[-window:].mean())
    out["time_s"] = time.perf_counter() - t0
    return out


def zero_start(cycles: int, seed: int) -> dict:
    k, goal = 3.0, 0.1017
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence([seed, 7]).spawn(3)]
    env = make_env("arm", resistance=k, goal=goal, start="zero")
    demos, demo_steps = demonstrations(k, goal, seed)
    random = sample_random(env, 3000, rngs[0])
    reward = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20),
                     rngs[1]).reward
    res = learn(env, LearnParams(learners=2, cycles=cycles, eval_episodes=3, start="zero"),
                rngs[2], reward=reward.reward)
    return {"first_success": res.first_success_cycle.tolist(), "demo_steps": demo_steps,
            "last_return": float(res.mean_return[-50:].mean()),
            "best_steps": float(np.min(res.mean_steps))}


def chosen_combos(text: str) -> list[tuple[float, float]]:
    """``all``, a number of combinations taken evenly, or ``k:goal,k:goal,...``."""
    combos = list(itertools.product(RESISTANCES, GOALS))
    if text == "all":
        return combos
    if ":" in text:
        return [(float(k), float(g)) for k, g in (pair.split(":") for pair in text.split(","))]
    return combos[:: max(1, len(combos) // int(text))][: int(text)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=500)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--combos", default="all",
                        help="'all' (25), a number taken evenly, or k:goal pairs, comma-separated")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    combos = chosen_combos(args.combos)
    t0 = time.perf_counter()
    window = min(50, args.cycles)
    print(f"Fig. 4.2(a): 20 learners x {args.cycles} cycles x 10 evaluation episodes, random "
          f"starts; last {window} cycles (return / success); rows as they finish")
    print(f"{'k':>4s} {'goal':>7s} {'demo steps':>10s} {'CT-CSIRL':>16s} {'true reward':>16s}"
          f" {'time':>6s}", flush=True)
    rows = []
    for r in Parallel(n_jobs=args.jobs, return_as="generator_unordered")(
            delayed(combination)(k, g, args.cycles, args.seed) for k, g in combos):
        rows.append(r)
        print(f"{r['k']:4.1f} {r['goal']:7.4f} {r['demo_steps']:10.0f} "
              f"{r['ct_return']:8.1f} / {r['ct_success']:4.0%} "
              f"{r['true_return']:8.1f} / {r['true_success']:4.0%} {r['time_s']:5.0f}s",
              flush=True)
    mean = {key: np.mean([r[key] for r in rows]) for key in rows[0] if key != "k"}
    spread = {key: np.std([r[key] for r in rows]) for key in ("ct_return", "true_return")}
    print(f"mean over {len(rows)} combinations: CT-CSIRL {mean['ct_return']:.1f} "
          f"(sd {spread['ct_return']:.1f}) / {mean['ct_success']:.0%}; true reward "
          f"{mean['true_return']:.1f} (sd {spread['true_return']:.1f}) / "
          f"{mean['true_success']:.0%}; demonstrations {mean['demo_steps']:.0f} steps")
    ok = mean["ct_return"] >= -150 and mean["ct_success"] >= 0.9
    print(f"target CT-CSIRL >= -150 with >= 90% success: {'met' if ok else 'NOT met'}; "
          f"floor CT-CSIRL >= true reward: "
          f"{'met' if mean['ct_return'] >= mean['true_return'] else 'NOT met'}")
    zero = zero_start(2 * args.cycles, args.seed)
    total = time.perf_counter() - t0
    print(f"Fig. 4.2(b) zero state, k 3.0, goal 0.1017, 2 learners x {2 * args.cycles} cycles: "
          f"first success at cycles {zero['first_success']} (-1 = never), last-50 return "
          f"{zero['last_return']:.1f}, best evaluation {zero['best_steps']:.0f} steps "
          f"(demonstrations {zero['demo_steps']:.0f})")
    print(f"whole protocol: {total:.0f} s (target < 900 s)")


if __name__ == "__main__":
    main()
