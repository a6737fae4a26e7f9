"""Learner speed: 20 lockstep arm learners on a depth-20 CT-CSIRL reward.

Figures (same run, same machine): learning steps/s and evaluation steps/s in
total over the learners, for learners on the true reward (reference: no
reward model to query) and on the CT-CSIRL reward tree; plus the cost of one
reward query of 20 rows.  Targets: >= 200,000 learning steps/s and
>= 2,000,000 evaluation steps/s on the CT-CSIRL reward.

    python bench/learn.py [--cycles 30]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from armrl.envs import make_env
from armrl.haptics.demonstrations import PreprocessParams, preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.rl.learn import LearnParams, learn
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import SynthLogsParams, synth_logs

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "trees"))
from tree_reference import numpy_walk  # the numpy walk the compiled one replaced


def ct_csirl_reward(tmp: str, k: float, goal: float):
    synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(goal,), resistances=(k,), trials=10))
    demos, _ = preprocess(f"{tmp}/raw", PreprocessParams())
    env = make_env("arm", resistance=k, goal=goal)
    random = sample_random(env, 3000, np.random.default_rng(1))
    fit = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20),
                  np.random.default_rng(2))
    return env, fit.reward


def _per_call(fn, k: int = 2000) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(k):
        fn()
    return (time.perf_counter() - t0) / k * 1e6


def rates(res, eval_episodes: int) -> tuple[float, float]:
    learn_steps = np.nansum(res.learn_steps)
    eval_steps = np.nansum(res.mean_steps) * eval_episodes + np.nansum(
        np.where(np.isfinite(res.zero_return), -res.zero_return, 0))  # zero-state episodes
    return learn_steps / res.learn_time_s, eval_steps / res.eval_time_s


def main() -> None:
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=30)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env, reward = ct_csirl_reward(tmp, 3.0, 0.1017)
    tree = reward.tree
    print(f"CT-CSIRL reward tree: depth {tree.max_depth}, {tree.n_leaves} leaves")
    s = env.observation_space.sample(np.random.default_rng(0), 20)
    a = env.action_space.sample(np.random.default_rng(0), 20)
    X = np.column_stack([s, a])
    t_query = _per_call(lambda: reward.reward(s, a))
    t_walk = _per_call(lambda: tree.route(X))
    t_numpy = _per_call(lambda: numpy_walk(tree, X))
    print(f"one reward query of 20 rows: {t_query:.1f} us; its tree walk {t_walk:.1f} us "
          f"(compiled) vs {t_numpy:.1f} us (numpy reference walk): x{t_numpy / t_walk:.1f}")
    params = LearnParams(learners=20, cycles=args.cycles, eval_episodes=10)
    rows = []
    for label, fn in (("true reward (reference)", None), ("CT-CSIRL reward", reward.reward)):
        t0 = time.perf_counter()
        res = learn(env, params, np.random.default_rng(0), reward=fn)
        wall = time.perf_counter() - t0
        rows.append((label, *rates(res, 10), wall))
    print(f"20 learners x {args.cycles} cycles x 10 evaluation episodes, arm k=3.0 g=0.1017")
    print(f"{'reward':26s} {'learn steps/s':>14s} {'ratio':>6s} {'eval steps/s':>14s} "
          f"{'ratio':>6s} {'wall':>7s}")
    for label, lrate, erate, wall in rows:
        print(f"{label:26s} {lrate:14,.0f} {lrate / rows[0][1]:6.2f} {erate:14,.0f} "
              f"{erate / rows[0][2]:6.2f} {wall:6.1f}s")
    _, lrate, erate, _ = rows[1]
    print(f"target >= 200,000 learning steps/s: {'met' if lrate >= 2e5 else 'NOT met'}; "
          f">= 2,000,000 evaluation steps/s: {'met' if erate >= 2e6 else 'NOT met'}")


if __name__ == "__main__":
    main()
