"""Fig. 4.2 (thesis §4.5.3-4.5.4): CT-CSIRL on the arm, every resistance x goal.

Per combination: 10 synthetic demonstrations (``synth-logs`` + ``preprocess``),
3000 random transitions, CT-CSIRL (depth 20), then 20 learners x 500 cycles x
10 evaluation episodes from random starts on the CT-CSIRL reward, beside 20
learners on the true sparse reward with the same settings.  Printed per
combination and averaged: mean return and success rate over the last 50
cycles, the mean return over cycles 1-100, and the demonstrations' own steps to
the goal.  Every learner runs on each basis of ``--bases`` (paired: the same
generators): ``default`` (the arm's default, tile coding) and ``tabular``
(the thesis's 12 x 12 one-hot grid, what configs/thesis/fig4_2_arm.yaml runs).
Then Fig. 4.2(b): k = 3.0, goal 0.1017, 2 learners x 1000 cycles x 3
evaluation episodes from the zero state on the first basis: the cycle of the
first success.

Targets: the thesis's, averaged over the combinations, CT-CSIRL learners >=
-150 with success >= 90%, and no worse than the true-reward learners; from the
zero state the goal is reached; the whole protocol (one basis) in < 15 min.
Beyond the thesis, on the default basis (docs/learner.md): both the CT-CSIRL and
the true-reward learners >= -80 with >= 97% success on average, no combination
below -150 or 85%, and over cycles 1-100 at least 1.5x better (less negative)
than the tabular basis.

    python bench/fig4_2.py [--cycles 500] [--jobs 2] [--combos all|3|3.0:0.0726,0.5:0.0726]
    [--seed 0] [--bases default tabular] [--score-q probability|density]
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
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import GOALS, RESISTANCES, SynthLogsParams, synth_logs


def demonstrations(k: float, goal: float, seed: int):
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(goal,), resistances=(k,), trials=10),
                   seed)
        demos, report = preprocess(f"{tmp}/raw", PreprocessParams())
    return demos, float(np.mean([t.steps for t in report.trials]))


def basis_params(basis: str) -> dict:
    """LearnParams' basis keys for a ``--bases`` word (``default``: the domain's)."""
    return {} if basis == "default" else {"basis": basis}


def combination(k: float, goal: float, cycles: int, seed: int, bases: list[str],
                irl: dict | None = None) -> dict:
    seeds = np.random.SeedSequence([seed, int(k * 10), int(goal * 1e4)]).spawn(4)
    env = make_env("arm", resistance=k, goal=goal, start="random")
    t0 = time.perf_counter()
    demos, demo_steps = demonstrations(k, goal, seed)
    random = sample_random(env, 3000, np.random.default_rng(seeds[0]))
    reward = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20,
                                                   **(irl or {})),
                     np.random.default_rng(seeds[1])).reward
    window, early = min(50, cycles), min(100, cycles)
    out = {"k": k, "goal": goal, "demo_steps": demo_steps}
    for basis in bases:
        params = LearnParams(learners=20, cycles=cycles, eval_episodes=10,
                             **basis_params(basis))
        for label, fn, ss in (("ct", reward, seeds[2]), ("true", None, seeds[3])):
            res = learn(env, params, np.random.default_rng(ss), reward=fn)
            key = f"{basis} {label}"
            out[f"{key} return"] = float(res.mean_return[-window:].mean())
            out[f"{key} success"] = float(res.success_rate[-window:].mean())
            out[f"{key} early"] = float(res.mean_return[:early].mean())
    out["time_s"] = time.perf_counter() - t0
    return out


def zero_start(cycles: int, seed: int, basis: str, irl: dict | None = None) -> dict:
    k, goal = 3.0, 0.1017
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence([seed, 7]).spawn(3)]
    env = make_env("arm", resistance=k, goal=goal, start="zero")
    demos, demo_steps = demonstrations(k, goal, seed)
    random = sample_random(env, 3000, rngs[0])
    reward = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20,
                                                   **(irl or {})), rngs[1]).reward
    res = learn(env, LearnParams(learners=2, cycles=cycles, eval_episodes=3, start="zero",
                                 **basis_params(basis)), rngs[2], reward=reward)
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


def report(rows: list[dict], bases: list[str], cycles: int) -> None:
    """The mean over the combinations per basis and reward, and the targets."""
    window = min(50, cycles)
    print(f"mean over {len(rows)} combinations (sd over combinations); last {window} cycles "
          f"return / success; cycles 1-{min(100, cycles)} return; worst combination")
    mean = {key: np.mean([r[key] for r in rows]) for key in rows[0] if " " in key}
    sd = {key: np.std([r[key] for r in rows]) for key in mean}
    worst = {key: min(r[key] for r in rows) for key in mean}
    for basis in bases:
        for label, name in (("ct", "CT-CSIRL"), ("true", "true reward")):
            key = f"{basis} {label}"
            print(f"  {basis:8s} {name:12s} {mean[key + ' return']:7.1f} (sd "
                  f"{sd[key + ' return']:5.1f}) / {mean[key + ' success']:4.0%}   "
                  f"{mean[key + ' early']:7.1f}   worst {worst[key + ' return']:7.1f} / "
                  f"{worst[key + ' success']:4.0%}")
    first = bases[0]
    ok = mean[f"{first} ct return"] >= -150 and mean[f"{first} ct success"] >= 0.9
    floor = mean[f"{first} ct return"] >= mean[f"{first} true return"]
    print(f"thesis target ({first}) CT-CSIRL >= -150 with >= 90% success: "
          f"{'met' if ok else 'NOT met'}; floor CT-CSIRL >= true reward: "
          f"{'met' if floor else 'NOT met'}")
    if "default" in bases:
        for label in ("ct", "true"):
            key = f"default {label}"
            ok = (mean[key + " return"] >= -80 and mean[key + " success"] >= 0.97
                  and worst[key + " return"] >= -150 and worst[key + " success"] >= 0.85)
            print(f"default basis, {label}: mean >= -80 / 97%, none below -150 / 85%: "
                  f"{'met' if ok else 'NOT met'}", end="")
            if "tabular" in bases:
                gain = mean[f"tabular {label} early"] / mean[key + " early"]
                print(f"; cycles 1-100 x{gain:.2f} better than tabular (target 1.5): "
                      f"{'met' if gain >= 1.5 else 'NOT met'}", end="")
            print()


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=500)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--combos", default="all",
                        help="'all' (25), a number taken evenly, or k:goal pairs, comma-separated")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bases", nargs="+", default=["default", "tabular"],
                        choices=["default", "tabular", "tiles"])
    parser.add_argument("--score-q", choices=["probability", "density"], default=None,
                        help="CT-CSIRL's Q of its score (IRLParams.score_q; default: armrl's)")
    parser.add_argument("--r-hat", choices=["bellman", "agreement"], default=None,
                        help="what the reward model is fitted to (IRLParams.r_hat; default: "
                             "armrl's)")
    parser.add_argument("--reward-model", choices=["tree", "score"], default=None,
                        help="CT-CSIRL's reward (IRLParams.reward_model; default: armrl's)")
    args = parser.parse_args()
    irl = {"score_q": args.score_q, "r_hat": args.r_hat, "reward_model": args.reward_model}
    combos = chosen_combos(args.combos)
    t0 = time.perf_counter()
    window = min(50, args.cycles)
    print(f"Fig. 4.2(a): 20 learners x {args.cycles} cycles x 10 evaluation episodes, random "
          f"starts; last {window} cycles return / success (cycles 1-{min(100, args.cycles)} "
          f"return); rows as they finish")
    cols = "".join(f" {basis + ' CT-CSIRL':>23s} {basis + ' true':>23s}" for basis in args.bases)
    print(f"{'k':>4s} {'goal':>7s} {'demo steps':>10s}{cols} {'time':>6s}", flush=True)
    rows = []
    for r in Parallel(n_jobs=args.jobs, return_as="generator_unordered")(
            delayed(combination)(k, g, args.cycles, args.seed, args.bases, irl)
            for k, g in combos):
        rows.append(r)
        cells = "".join(f" {r[f'{b} {x} return']:7.1f} / {r[f'{b} {x} success']:4.0%}"
                        f" ({r[f'{b} {x} early']:6.1f})"
                        for b in args.bases for x in ("ct", "true"))
        print(f"{r['k']:4.1f} {r['goal']:7.4f} {r['demo_steps']:10.0f}{cells} "
              f"{r['time_s']:5.0f}s", flush=True)
    report(rows, args.bases, args.cycles)
    print(f"demonstrations: {np.mean([r['demo_steps'] for r in rows]):.0f} steps on average")
    zero = zero_start(2 * args.cycles, args.seed, args.bases[0], irl)
    total = time.perf_counter() - t0
    print(f"Fig. 4.2(b) zero state ({args.bases[0]} basis), k 3.0, goal 0.1017, 2 learners x "
          f"{2 * args.cycles} cycles: "
          f"first success at cycles {zero['first_success']} (-1 = never), last-50 return "
          f"{zero['last_return']:.1f}, best evaluation {zero['best_steps']:.0f} steps "
          f"(demonstrations {zero['demo_steps']:.0f})")
    print(f"whole protocol: {total:.0f} s on {len(args.bases)} bases (target < 900 s for one)")


if __name__ == "__main__":
    main()
