"""FQI's pi_tree on Gymnasium's MuJoCo tasks from uniform-random transitions (issue 24's
targets: Reacher-v5 >= -12, InvertedPendulum-v5 >= 500, from 20,000 transitions).

Per task, settings and seed k: ``--n`` random transitions from the sampling starts
(10-step episodes, seed k), continuous FQI with an ensemble of extra-trees, its pi_tree
on 100 evaluation episodes (seed 100 + k).  The ensemble's greedy action over several
action dimensions is a coordinate-wise maximum (docs/design.md §6.5).  Settings:

- ``defaults``: armrl's (N_init 100 state-only iterations, N_FQI 5, leaves of 1);
- ``ernst``: Ernst et al.'s loop (N_init 0, N_FQI 20 Q-MAX backups) with leaves of at
  least 5 (``--min-leaf``).

Printed per task and settings: mean +- sd over seeds of the return, and the seconds per
run; beside the zero action's and uniform random actions' returns on the same
episodes.  Needs ``pip install 'armrl[mujoco]'``.

    python bench/gym_fqi.py [--tasks Reacher-v5 InvertedPendulum-v5] [--seeds 0 1 2]
                            [--n 20000] [--ensemble 50] [--settings defaults ernst]
                            [--min-leaf 5] [--jobs 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from joblib import Parallel, delayed

from armrl.envs import make_env
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.fqi import FQIParams, fitted_q_iteration
from armrl.rl.rollout import evaluate, sample_random

EPISODES = 100


def settings(name: str, ensemble: int, min_leaf: int) -> FQIParams:
    if name == "defaults":
        return FQIParams(ensemble=ensemble, n_jobs=1)  # one core per run (runs in parallel)
    return FQIParams(ensemble=ensemble, n_init=0, n_fqi=20, min_leaf=min_leaf, n_jobs=1)


def one_run(task: str, name: str, seed: int, args: argparse.Namespace) -> tuple:
    env = make_env(f"gym:{task}")
    samples = sample_random(env, args.n, np.random.default_rng(seed))
    t0 = time.perf_counter()
    result = fitted_q_iteration(samples, env, settings(name, args.ensemble, args.min_leaf),
                                np.random.default_rng([seed, 1]))
    seconds = time.perf_counter() - t0
    ev = evaluate(env, result.pi_tree.act, EPISODES, np.random.default_rng(100 + seed))
    return task, name, seed, float(np.mean(ev.returns)), seconds


def references(task: str, seed: int) -> tuple[float, float]:
    env = make_env(f"gym:{task}")
    act, draw = env.action_space, np.random.default_rng(1)
    zero = evaluate(env, lambda s: np.zeros((len(s), len(act.low))), EPISODES,
                    np.random.default_rng(100 + seed))
    rand = evaluate(env, lambda s: draw.uniform(act.low, act.high, (len(s), len(act.low))),
                    EPISODES, np.random.default_rng(100 + seed))
    return float(np.mean(zero.returns)), float(np.mean(rand.returns))


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["Reacher-v5", "InvertedPendulum-v5"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--ensemble", type=int, default=50)
    parser.add_argument("--settings", nargs="+", default=["defaults", "ernst"],
                        choices=["defaults", "ernst"])
    parser.add_argument("--min-leaf", type=int, default=5)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    jobs = [(t, s, k) for t in args.tasks for s in args.settings for k in args.seeds]
    runs = Parallel(n_jobs=args.jobs)(delayed(one_run)(t, s, k, args) for t, s, k in jobs)
    print(f"{args.n} random transitions, ensemble {args.ensemble}, pi_tree on {EPISODES} "
          f"episodes, mean +- sd over seeds {args.seeds}")
    for task in args.tasks:
        refs = np.array([references(task, k) for k in args.seeds])
        print(f"{task}: zero action {refs[:, 0].mean():.1f}, uniform random "
              f"{refs[:, 1].mean():.1f}")
        for name in args.settings:
            mine = [r for r in runs if r[0] == task and r[1] == name]
            ret = np.array([r[3] for r in mine])
            print(f"  {name:9s} {ret.mean():8.1f} +- {ret.std():6.1f}  (per seed "
                  f"{', '.join(f'{v:.1f}' for v in ret)}; "
                  f"{np.mean([r[4] for r in mine]):.0f} s per run)", flush=True)


if __name__ == "__main__":
    main()
