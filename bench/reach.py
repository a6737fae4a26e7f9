"""Reaching in the plane and in space (issue 25's protocol; docs/learner.md), beside the
1-D arm.

Per task (goal point x resistance) and seed, on the domain's defaults (the reach task:
``group_tiles`` with potential shaping; the arm: tiles), from random starts:

- ``true``: 20 learners x 300 cycles x 10 evaluation episodes on the true reward;
- ``irl``: the same learners on a CT-CSIRL reward (depth 20) from 10 synthetic
  demonstrations (``synth-logs`` + ``preprocess`` of the task's point) and 3,000
  random transitions (``--irl-random N``), its reward model fitted to the thesis's
  inverse Bellman r_hat or (``--irl-r-hat agreement``) to the score's agreement, or
  (``--irl-reward-model score``) that agreement read off the score tree itself
  (docs/irl.md);
- ``fqi``: one-tree FQI (N_init 5, N_FQI 3) on 20,000 random transitions, its pi_tree
  on 100 episodes, and how many of those transitions reach the goal (a sparse reward
  needs some), and the median over episodes of the pen's closest approach to the goal;
  ``--fqi-ensemble N`` makes it an ensemble of N extra-trees (greedy actions by
  coordinate ascent, docs/design.md §6.5), ``--fqi-shaping`` relabels the rewards with
  the task's potential-based shaping (r + gamma Phi(s') - Phi(s), as its learners learn);
- ``plain``: ``true`` with the thesis's reward alone (``shaping: none``), to show
  what the shaping does (``--parts plain``);
- ``speed``: 20 learners x 100 cycles on the true reward, one process, the reach task in
  space and in the plane against the 1-D arm (its compiled episodes) measured in the
  same run: learning steps/s and the ratio to the arm's;
- ``transfer``: ``configs/reach.yaml`` (four reaches in space, each task's learners
  biased by the library of the tasks before, beside paired plain learners) run once per
  seed: per task, the library and plain learners' mean return over cycles 1-100 and the
  last 20, the gain over cycles 1-100, and the share of matching decisions that biased
  (target: the near source gives >= 25% over cycles 1-100; a far source is never
  matched and never costs more than 5%).

Printed per task: success and mean return over the last 50 cycles and the mean return
over cycles 1-100, the learning steps/s; then per part the mean +- sd over the seeds of
the tasks' means.  Targets (issue 25): in space, true-reward learners >= 95% success over
the last 50 cycles, CT-CSIRL learners within 10% of their return, FQI pi_tree >= 90%
success; 20 learners >= 100,000 learning steps/s.

    python bench/reach.py [--dims 3 2 1] [--seeds 0 1 2] [--parts true irl fqi transfer speed]
                          [--goals 5] [--resistances 0 3] [--cycles 300] [--jobs 2]
                          [--fqi-ensemble 1] [--fqi-n-fqi 3] [--fqi-shaping]
                          [--irl-r-hat bellman] [--irl-random 3000] [--irl-reward-model tree]
                          [--transfer-dims 3]
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
import time
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from armrl.envs import make_env
from armrl.haptics.demonstrations import preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.fqi import FQIParams, fitted_q_iteration
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import evaluate, sample_random
from armrl.stages.synth_logs import REACH_GOALS, SynthLogsParams, synth_logs

REPO = Path(__file__).resolve().parents[1]
ARM_GOALS = (0.0528, 0.0726, 0.0792, 0.1017, 0.1081)  # the thesis's, for the 1-D rows


def task_env(goal: tuple[float, ...], k: float):
    if len(goal) == 1:
        return make_env("arm", resistance=k, goal=goal[0], start="random")
    return make_env("reach", resistance=k, goal=goal, start="random")


def demonstrations(goal: tuple[float, ...], k: float, seed: int):
    params = SynthLogsParams(goals=(goal[0],), goal_y=tuple(goal[1:2]),
                             goal_z=tuple(goal[2:3]), resistances=(k,), trials=10)
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", params, seed)
        demos, _ = preprocess(f"{tmp}/raw")
    return demos


def summary(res, cycles: int) -> dict:
    window, early = min(50, cycles), min(100, cycles)
    return {"success": float(np.nanmean(res.success_rate[-window:])),
            "return": float(np.nanmean(res.mean_return[-window:])),
            "early": float(np.nanmean(res.mean_return[:early])),
            "steps_s": float(np.nansum(res.learn_steps) / max(res.learn_time_s, 1e-9))}


def one_task(goal: tuple[float, ...], k: float, seed: int, parts: list[str],
             cycles: int, fqi: dict, irl: dict) -> dict:
    env = task_env(goal, k)
    rngs = [np.random.default_rng(s) for s in
            np.random.SeedSequence([seed, round(k * 10), *(round(g * 1e4) % 2**32
                                                           for g in goal)]).spawn(6)]
    out: dict = {"goal": goal, "k": k, "seed": seed}
    params = LearnParams(learners=20, cycles=cycles, eval_episodes=10)
    t0 = time.perf_counter()
    if "true" in parts:
        out["true"] = summary(learn(env, params, rngs[0]), cycles)
    if "plain" in parts:
        out["plain"] = summary(learn(env, LearnParams(learners=20, cycles=cycles,
                                                      eval_episodes=10, shaping="none"),
                                     rngs[0]), cycles)
    if "irl" in parts:
        demos = demonstrations(goal, k, seed)
        random = sample_random(env, irl["random"], rngs[1])
        reward = fit_irl(demos, random, env, IRLParams(
            algorithm="ct-csirl", max_depth=20, r_hat=irl["r_hat"],
            reward_model=irl["reward_model"]), rngs[2]).reward
        out["irl"] = summary(learn(env, params, rngs[3], reward=reward), cycles)
    if "fqi" in parts:
        samples = sample_random(env, 20_000, rngs[4])
        reward = samples.r
        if fqi["shaping"]:
            reward = reward + env.gamma * np.where(samples.terminated, 0.0, env.potential(
                samples.s2)) - env.potential(samples.s)
        result = fitted_q_iteration(samples, env, FQIParams(
            n_init=5, n_fqi=fqi["n_fqi"], ensemble=fqi["ensemble"], n_jobs=1), rngs[5],
            reward=reward)
        keep = []
        ev = evaluate(env, result.pi_tree.act, 100, np.random.default_rng(7), keep=keep)
        d = len(goal)
        closest = np.concatenate([np.where(b.alive, np.linalg.norm(
            b.s2[..., :d] - np.asarray(goal), axis=-1), np.inf).min(axis=1) for b in keep])
        out["fqi"] = {"success": float(ev.success.mean()), "return": float(ev.returns.mean()),
                      "terminal": int(samples.terminated.sum()),
                      "closest_mm": 1000 * float(np.median(closest))}
    out["seconds"] = time.perf_counter() - t0
    return out


def transfer(seed: int, jobs: int, dims: int = 3) -> dict[str, dict]:
    """configs/reach.yaml on ``seed`` in a temporary folder (``dims`` 2: each goal point's
    first two coordinates, reaches in the plane): per task, library against plain over
    cycles 1-100 and the last 20, and the share of decisions that biased."""
    import pyarrow.parquet as pq
    import yaml

    from armrl.io.tables import read_table
    from armrl.pipeline import run

    doc = yaml.safe_load((REPO / "configs" / "reach.yaml").read_text())
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        doc.update(seed=seed, artifacts=f"{tmp}/artifacts")
        for task in doc["tasks"]:
            task["params"]["goal"] = task["params"]["goal"][:dims]
        path = Path(tmp) / "reach.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        report = run(path, jobs=jobs)
        if report.exit_code:
            raise SystemExit(f"configs/reach.yaml failed: {report.failed}")
        for task in (t["name"] for t in doc["tasks"]):
            folder = Path(tmp) / "artifacts" / doc["run"] / task
            curves = {}
            for stage in ("learn", "learn_plain"):
                cols = pq.read_table(folder / stage / "curve.parquet").to_pydict()
                cycle, value = np.array(cols["cycle"]), np.array(cols["mean_return"])
                per = np.array([np.nanmean(value[cycle == c]) for c in np.unique(cycle)])
                curves[stage] = (per[:100].mean(), per[-20:].mean())
            bias = folder / "learn" / "bias.parquet"
            decisions = read_table(bias)[0]["biasing"] if bias.exists() else []
            share = float(np.mean(decisions)) if len(decisions) else 0.0  # no library yet
            (lib, lib_last), (plain, plain_last) = curves["learn"], curves["learn_plain"]
            out[task] = {"library": lib, "plain": plain, "library_last": lib_last,
                         "plain_last": plain_last, "gain": (lib - plain) / abs(plain),
                         "biased": share}
    return out


def speed(seed: int) -> None:
    """Learning steps/s of 20 learners on the arm (the reference) and the reach task in
    the plane and in space, one after the other in this process."""
    rows = {}
    for name, goal in (("arm, 1-D (reference)", (0.0792,)), ("reach in the plane", (0.06, 0.03)),
                       ("reach in space", (0.06, 0.03, -0.02))):
        res = learn(task_env(goal, 0.0), LearnParams(learners=20, cycles=100, eval_episodes=1,
                                                     final_episodes=1),
                    np.random.default_rng(seed))
        rows[name] = (float(np.nansum(res.learn_steps) / res.learn_time_s), res.learn_time_s)
    reference = rows["arm, 1-D (reference)"][0]
    print("\n20 learners x 100 cycles, true reward, k 0: learning steps/s (learning time), "
          "ratio to the arm's")
    for name, (rate, seconds) in rows.items():
        print(f"  {name:22s} {rate:10,.0f} steps/s ({seconds:5.1f} s)  x{rate / reference:.3f}")


def report_transfer(runs: dict[int, dict[str, dict]]) -> None:
    print("\nconfigs/reach.yaml, library learners against paired plain ones (mean return "
          "over cycles 1-100 / the last 20; gain over cycles 1-100; decisions that biased)")
    for seed, tasks_ in runs.items():
        for task, v in tasks_.items():
            print(f"  seed {seed} {task:10s} library {v['library']:7.1f} / "
                  f"{v['library_last']:7.1f}  plain {v['plain']:7.1f} / {v['plain_last']:7.1f}"
                  f"  gain {v['gain']:+6.1%}  biased {v['biased']:4.0%}")
    for task in next(iter(runs.values())):
        gains = [runs[s][task]["gain"] for s in runs]
        biased = [runs[s][task]["biased"] for s in runs]
        print(f"  {task:10s} gain over cycles 1-100 {np.mean(gains):+.1%} +- {np.std(gains):.1%} "
              f"over seeds {list(runs)}; biased {np.mean(biased):.0%}")


def tasks(dims: list[int], n_goals: int, resistances: list[float]) -> list[tuple]:
    out = []
    for d in dims:
        goals = [(g,) for g in ARM_GOALS] if d == 1 else [g[:d] for g in REACH_GOALS]
        out += list(itertools.product(goals[:n_goals], resistances))
    return out


def print_row(r: dict, parts: list[str]) -> None:
    goal = ",".join(f"{g:g}" for g in r["goal"])
    cells = []
    for part in parts:
        v = r[part]
        if part == "fqi":
            cells.append(f"fqi {v['success']:4.0%} {v['return']:7.1f} "
                         f"({v['terminal']} terminal, closest {v['closest_mm']:.1f} mm)")
        else:
            cells.append(f"{part} {v['success']:4.0%} {v['return']:7.1f} / {v['early']:7.1f} "
                         f"{v['steps_s'] / 1e3:5.0f}k/s")
    print(f"  {len(r['goal'])}-D goal {goal:>16} k {r['k']:g} seed {r['seed']}: "
          + "; ".join(cells) + f"  ({r['seconds']:.0f} s)", flush=True)


def report(rows: list[dict], parts: list[str], dims: list[int]) -> None:
    print("\nmean +- sd over seeds of the tasks' means (success, return over the last 50 "
          "cycles; return over cycles 1-100)")
    for d in dims:
        mine = [r for r in rows if len(r["goal"]) == d]
        seeds = sorted({r["seed"] for r in mine})
        for part in parts:
            per_seed = {key: [np.mean([r[part][key] for r in mine if r["seed"] == s])
                              for s in seeds]
                        for key in mine[0][part]}
            text = ", ".join(f"{key} {np.mean(v):.3g} +- {np.std(v):.2g}"
                             for key, v in per_seed.items())
            worst = min(r[part]["success"] for r in mine)
            print(f"  {d}-D {part:5s} ({len(mine) // len(seeds)} tasks x {len(seeds)} seeds): "
                  f"{text}; worst task's success {worst:.0%}")
        if {"true", "irl"} <= set(parts):
            gap = [abs(r["irl"]["return"] - r["true"]["return"]) / abs(r["true"]["return"])
                   for r in mine]
            print(f"  {d}-D CT-CSIRL within 10% of the true-reward return: "
                  f"{np.mean(np.array(gap) <= 0.1):.0%} of the tasks (mean gap {np.mean(gap):.0%})")


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dims", type=int, nargs="+", default=[3, 2, 1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--parts", nargs="+", default=["true", "irl", "fqi"],
                        choices=["true", "plain", "irl", "fqi", "transfer", "speed"])
    parser.add_argument("--goals", type=int, default=5, help="the first N goals")
    parser.add_argument("--resistances", type=float, nargs="+", default=[0.0, 3.0])
    parser.add_argument("--cycles", type=int, default=300)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--transfer-dims", type=int, default=3, choices=[2, 3],
                        help="--parts transfer: configs/reach.yaml in space, or its goals' "
                             "first two coordinates (the plane)")
    parser.add_argument("--fqi-ensemble", type=int, default=1)
    parser.add_argument("--fqi-n-fqi", type=int, default=3)
    parser.add_argument("--fqi-shaping", action="store_true")
    parser.add_argument("--irl-r-hat", choices=["bellman", "agreement"], default=None)
    parser.add_argument("--irl-random", type=int, default=3000)
    parser.add_argument("--irl-reward-model", choices=["tree", "score"], default=None)
    args = parser.parse_args()
    fqi = {"ensemble": args.fqi_ensemble, "n_fqi": args.fqi_n_fqi, "shaping": args.fqi_shaping}
    irl = {"r_hat": args.irl_r_hat, "random": args.irl_random,
           "reward_model": args.irl_reward_model}
    if "speed" in args.parts:
        speed(args.seeds[0])
        args.parts = [p for p in args.parts if p != "speed"]
        if not args.parts:
            return
    if "transfer" in args.parts:
        t0 = time.perf_counter()
        report_transfer({seed: transfer(seed, args.jobs, args.transfer_dims)
                         for seed in args.seeds})
        print(f"wall time {time.perf_counter() - t0:.0f} s on {args.jobs} jobs")
        args.parts = [p for p in args.parts if p != "transfer"]
        if not args.parts:
            return
    jobs = [(goal, k, seed) for goal, k in tasks(args.dims, args.goals, args.resistances)
            for seed in args.seeds]
    print(f"{len(jobs)} runs: dims {args.dims}, {args.goals} goals x resistances "
          f"{args.resistances} x seeds {args.seeds}; parts {args.parts}; 20 learners x "
          f"{args.cycles} cycles; per part: success and return over the last 50 cycles / "
          "return over cycles 1-100, learning steps/s", flush=True)
    t0 = time.perf_counter()
    rows = []
    for r in Parallel(n_jobs=args.jobs, return_as="generator_unordered")(
            delayed(one_task)(goal, k, seed, args.parts, args.cycles, fqi, irl)
            for goal, k, seed in jobs):
        print_row(r, args.parts)
        rows.append(r)
    report(rows, args.parts, args.dims)
    print(f"\nwall time {time.perf_counter() - t0:.0f} s on {args.jobs} jobs")


if __name__ == "__main__":
    main()
