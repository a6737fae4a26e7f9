"""Why armrl's FQI trails Ernst's on Pendulum (issue 14): one factor at a time.

Run by hand, not in CI (one core; each variant about 1-5 minutes at --n 20000):

    python bench/fqi_pendulum.py [--env pendulum] [--n 20000] [--sets 1] [--jobs 1]
                                 [--variants ...]

On each sample set (``--n`` uniform-random transitions from the sampling starts, 10-step
episodes, seed k, as bench/gym_tasks.py), every variant is scored on 100 evaluation
episodes of the true reward (seed 100 + k).  Variants (``--variants``, names below):

* ``armrl:<n_init>/<n_fqi>/<ensemble>/<min_leaf>``: :func:`armrl.rl.fqi.fitted_q_iteration`
  with these settings (pi_tree: the exact Q-MAX over the forest's action cells);
* ``armrl11:<iterations>/<ensemble>``: armrl's extra-trees forest, but Ernst's backup
  (``iterations`` maxes over 11 evenly spaced actions, no state-only phase) and Ernst's
  greedy policy over the same 11 actions: the exact max versus 11 actions on the same
  trees;
* ``ernst:<iterations>/<trees>``: bench/table5.py's Ernst et al. (2005) FQI (scikit-learn
  ExtraTreesRegressor, 11 actions).

The mean Q of the last model at the samples' (s, a) is printed beside each score: on the
same samples and reward, a larger mean Q with a worse policy is over-estimation.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from armrl.envs import make_env
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.params import FQIParams
from armrl.rl.rollout import sample_random
from armrl.trees import fit_forest
from armrl.trees.params import ForestParams, TreeParams
from table5 import RandomPolicy, _with_actions, ernst_fqi, score

EPISODES = 100


class ForestPolicy11:
    """Greedy over 11 actions of an armrl forest on (s, a)."""

    def __init__(self, forest, actions: np.ndarray) -> None:
        self.forest, self.actions = forest, actions

    def act(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        q = self.forest.predict(_with_actions(s, self.actions)).reshape(len(s), -1)
        return self.actions[np.argmax(q, axis=1)][:, None]


def armrl_11(env, samples, r, iterations: int, ensemble: int, seed: int):
    """Ernst's FQI (11 actions) on armrl's extra-trees forest."""
    actions = np.linspace(env.action_space.low[0], env.action_space.high[0], 11)
    X, X2 = np.column_stack([samples.s, samples.a]), _with_actions(samples.s2, actions)
    names = list(env.state_names) + list(env.action_names)
    roles = ["state"] * len(env.state_names) + ["action"]
    tree = TreeParams(criterion="sse", splitter="random", split="binary", max_depth=30)
    q2, rng = np.zeros(len(r)), np.random.default_rng(seed)
    for _ in range(iterations):
        y = r + env.gamma * np.where(~samples.terminated, q2, 0.0)
        forest = fit_forest(X, y, ForestParams(n_estimators=ensemble, tree=tree), roles=roles,
                            feature_names=names, seed=int(rng.integers(2**31)), n_jobs=1)
        q2 = forest.predict(X2).reshape(len(r), -1).max(axis=1)
    return ForestPolicy11(forest, actions), float(np.mean(forest.predict(X)))


def run_variant(spec: str, env, samples, r, seed: int, jobs: int = 1):
    """(policy, mean Q of the last model at the samples' (s, a)) of one variant."""
    kind, _, args = spec.partition(":")
    values = [int(v) for v in args.split("/")]
    if kind == "armrl":
        n_init, n_fqi, ensemble, leaf = values
        res = fitted_q_iteration(samples, env, FQIParams(n_init=n_init, n_fqi=n_fqi,
                                                         ensemble=ensemble, min_leaf=leaf,
                                                         n_jobs=jobs),
                                 np.random.default_rng(seed), reward=r)
        return res.pi_tree, res.log["mean_q"][-1]
    if kind == "armrl11":
        return armrl_11(env, samples, r, *values, seed)
    if kind == "ernst":
        iterations, trees = values
        pol = ernst_fqi(samples, r, env.gamma, iterations, float(env.action_space.low[0]),
                        float(env.action_space.high[0]), seed, n_trees=trees, n_jobs=jobs)
        q = pol.model.predict(np.column_stack([samples.s, samples.a]))
        return pol, float(np.mean(q))
    raise SystemExit(f"unknown variant {spec!r}")


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="pendulum")
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--sets", type=int, default=1)
    parser.add_argument("--first-set", type=int, default=0,
                        help="the first sample set's seed (to split a run into shorter ones)")
    parser.add_argument("--variants", nargs="+",
                        default=["armrl:100/5/10/1", "armrl:0/50/10/1", "armrl11:50/10",
                                 "ernst:50/50"])
    parser.add_argument("--jobs", type=int, default=1,
                        help="threads of armrl's ensemble and of scikit-learn's forests "
                             "(armrl11 stays on one)")
    args = parser.parse_args()
    env = make_env(args.env)
    rows: dict[str, list[tuple[float, float, float]]] = {}
    for k in range(args.first_set, args.first_set + args.sets):
        samples = sample_random(env, args.n, np.random.default_rng(k))
        r = env.outcome(samples.s, samples.a, samples.s2)[0]
        rows.setdefault("random", []).append(
            (score(env, RandomPolicy(env, np.random.default_rng(k)), EPISODES, 100 + k),
             np.nan, 0.0))
        for spec in args.variants:
            t0 = time.perf_counter()
            policy, mean_q = run_variant(spec, env, samples, r, k, args.jobs)
            ret = score(env, policy, EPISODES, 100 + k)
            rows.setdefault(spec, []).append((ret, mean_q, time.perf_counter() - t0))
            print(f"  set {k} {spec:22s} {ret:8.1f}  mean Q {mean_q:8.1f}  "
                  f"{time.perf_counter() - t0:6.1f} s", file=sys.stderr, flush=True)
    print(f"\n{args.env}: {args.sets} sets of {args.n} random transitions; mean return over "
          f"{EPISODES} episodes (mean +- std over sets), mean Q, time ({args.jobs} jobs)")
    for spec, vals in rows.items():
        v = np.asarray(vals)
        print(f"  {spec:22s} {v[:, 0].mean():8.1f} +- {v[:, 0].std():6.1f}  mean Q "
              f"{np.nanmean(v[:, 1]) if np.isfinite(v[:, 1]).any() else np.nan:8.1f}  "
              f"{v[:, 2].mean():6.1f} s")


if __name__ == "__main__":
    main()
