"""Learners on Gymnasium's MuJoCo tasks, one basis against another (issue 24's measurement
of a basis that scales with the state's dimension; docs/learner.md).

Per task and basis: COPDAC-Q learners on the true reward (the environment's own), the
mean return of the last 20 cycles over learners, as mean +- sd over seeds, the wall
time and learning steps/s.  Needs ``pip install 'gymnasium[mujoco]'``.

    python bench/gym_mujoco.py [--tasks InvertedPendulum-v5] [--bases linear tabular]
                               [--seeds 0 1 2] [--learners 10] [--cycles 100]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams

WINDOW = 20


def one_run(task: str, basis: str, seed: int, learners: int, cycles: int) -> dict:
    env = make_env(f"gym:{task}")
    params = LearnParams(basis=basis, learners=learners, cycles=cycles, eval_episodes=2,
                         final_episodes=10)
    start = time.perf_counter()
    result = learn(env, params, np.random.default_rng(seed))
    seconds = time.perf_counter() - start
    last = float(np.nanmean(result.mean_return[-min(WINDOW, cycles):]))
    first = float(np.nanmean(result.mean_return[:min(WINDOW, cycles)]))
    return {"last": last, "first": first, "seconds": seconds,
            "steps_per_s": float(np.nansum(result.learn_steps) / max(result.learn_time_s,
                                                                       1e-9)),
            "features": result.basis.n_features}


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["InvertedPendulum-v5"])
    parser.add_argument("--bases", nargs="+", default=["linear", "tabular"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--learners", type=int, default=10)
    parser.add_argument("--cycles", type=int, default=100)
    args = parser.parse_args()
    print(f"{args.learners} learners x {args.cycles} cycles, true reward; mean return over "
          f"learners, first / last {WINDOW} cycles, mean +- sd over seeds {args.seeds}")
    for task in args.tasks:
        for basis in args.bases:
            runs = [one_run(task, basis, s, args.learners, args.cycles) for s in args.seeds]
            first = np.array([r["first"] for r in runs])
            last = np.array([r["last"] for r in runs])
            print(f"{task:22s} {basis:8s} features {runs[0]['features']:>8,}  first "
                  f"{first.mean():8.1f} +- {first.std():6.1f}  last {last.mean():8.1f} +- "
                  f"{last.std():6.1f}  {np.mean([r['seconds'] for r in runs]):6.1f} s/run, "
                  f"{np.mean([r['steps_per_s'] for r in runs]):7.0f} learning steps/s",
                  flush=True)


if __name__ == "__main__":
    main()
