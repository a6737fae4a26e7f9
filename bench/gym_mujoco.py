"""Learners on Gymnasium's MuJoCo tasks, one basis against another (issue 24's measurement
of a basis that scales with the state's dimension; docs/learner.md).

Per task and basis: COPDAC-Q learners on the true reward (the environment's own): the
mean return of the first and last 20 cycles over learners, and the kept best policy
(``policy_best``) re-evaluated on 100 fresh episodes, each as mean +- sd over seeds; the
wall time and learning steps/s.  Needs ``pip install 'armrl[mujoco]'``.

    python bench/gym_mujoco.py [--tasks InvertedPendulum-v5] [--bases linear tabular]
                               [--seeds 0 1 2] [--learners 10] [--cycles 100]
                               [--alpha-theta A] [--alpha-w A] [--sigma S] [--no-clamp]
                               [--actor gradient|natural] [--actor-decay CYCLES]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import evaluate

WINDOW = 20


def one_run(task: str, basis: str, seed: int, args: argparse.Namespace) -> dict:
    env = make_env(f"gym:{task}")
    params = LearnParams(basis=basis, learners=args.learners, cycles=args.cycles,
                         eval_episodes=2, final_episodes=10, alpha_theta=args.alpha_theta,
                         alpha_w=args.alpha_w, sigma=args.sigma, clamp_theta=not args.no_clamp,
                         actor=args.actor, actor_decay=args.actor_decay)
    start = time.perf_counter()
    result = learn(env, params, np.random.default_rng(seed))
    seconds = time.perf_counter() - start
    kept = evaluate(env, result.best_policy().act, 100, np.random.default_rng(7))
    cycles = args.cycles
    last = float(np.nanmean(result.mean_return[-min(WINDOW, cycles):]))
    first = float(np.nanmean(result.mean_return[:min(WINDOW, cycles)]))
    return {"last": last, "first": first, "kept": float(np.mean(kept.returns)),
            "seconds": seconds,
            "steps_per_s": float(np.nansum(result.learn_steps) / max(result.learn_time_s,
                                                                       1e-9)),
            "features": result.basis.n_features}


def references(task: str) -> tuple[float, float]:
    """Mean return on 100 episodes of the zero action and of uniform random actions."""
    env = make_env(f"gym:{task}")
    act, draw = env.action_space, np.random.default_rng(1)
    zero = evaluate(env, lambda s: np.zeros((len(s), len(act.low))), 100,
                    np.random.default_rng(7))
    rand = evaluate(env, lambda s: draw.uniform(act.low, act.high, (len(s), len(act.low))),
                    100, np.random.default_rng(7))
    return float(np.mean(zero.returns)), float(np.mean(rand.returns))


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["InvertedPendulum-v5"])
    parser.add_argument("--bases", nargs="+", default=["linear", "tabular"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--learners", type=int, default=10)
    parser.add_argument("--cycles", type=int, default=100)
    parser.add_argument("--alpha-theta", type=float, default=None)
    parser.add_argument("--alpha-w", type=float, default=None)
    parser.add_argument("--sigma", type=float, default=None)
    parser.add_argument("--no-clamp", action="store_true", help="theta unclamped")
    parser.add_argument("--actor", choices=["gradient", "natural"], default=None,
                        help="the actor's step (None: the domain's)")
    parser.add_argument("--actor-decay", type=float, default=None,
                        help="alpha_theta / (1 + cycle / this) (None: the domain's)")
    args = parser.parse_args()
    print(f"{args.learners} learners x {args.cycles} cycles, true reward, alpha_theta "
          f"{args.alpha_theta}, alpha_w {args.alpha_w}, sigma {args.sigma}, actor {args.actor}, "
          f"actor_decay {args.actor_decay} "
          f"(None: the "
          f"domain's), --clamp-theta {not args.no_clamp} (the linear basis is never clamped); "
          f"mean return over learners, first / last "
          f"{WINDOW} cycles, and policy_best on 100 episodes; mean +- sd over seeds "
          f"{args.seeds}")
    for task in args.tasks:
        zero, rand = references(task)
        print(f"{task:22s} references on 100 episodes: zero action {zero:.1f}, uniform "
              f"random {rand:.1f}")
        for basis in args.bases:
            runs = [one_run(task, basis, s, args) for s in args.seeds]
            cols = {k: np.array([r[k] for r in runs]) for k in ("first", "last", "kept")}
            shown = "  ".join(f"{k} {v.mean():8.1f} +- {v.std():6.1f}" for k, v in cols.items())
            print(f"{task:22s} {basis:8s} features {runs[0]['features']:>8,}  {shown}  "
                  f"{np.mean([r['seconds'] for r in runs]):6.1f} s/run, "
                  f"{np.mean([r['steps_per_s'] for r in runs]):7.0f} learning steps/s",
                  flush=True)


if __name__ == "__main__":
    main()
