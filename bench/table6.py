"""Tables 6.1-6.4 (thesis §6.6.4): matching matrices of reward and transition models.

Table 6.1: reward trees (depth 3) of three arm tasks (goals 0.1017 / 0.1081 /
0.0726, resistance 3.0) trained on 5000 random transitions relabelled by the
task's CT-CSIRL reward (from synthetic demonstrations), matched with 2000
fresh ones.  Tables 6.2-6.4: transition models of resistances 0.0 / 1.5 / 3.0
trained on 2000 random transitions and matched with 2000: depth-3 trees,
3-input linear-Gaussians, 2-input linear-Gaussians (best subset).  Entries:
baseline-adjusted mean log-likelihood per sample, mean over sample sets
(seeds); the count says on how many sets the row's best was on the diagonal.

Targets: every row's best on the diagonal for depth-3 trees and
3-input linear-Gaussians; 2-input models blur it (the thesis's Table 6.4).

    python bench/table6.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from armrl.envs import make_env
from armrl.haptics.demonstrations import PreprocessParams, preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.models import ModelParams, fit_model
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import SynthLogsParams, synth_logs

THESIS = {
    "6.1": [[0.1257, 0.0163, 0.1225], [-0.2483, 0.1482, -0.1651], [0.0236, 0.0406, 0.2123]],
    "6.2": [[0.10, -40.53, -41.64], [-41.06, 0.13, -41.76], [-42.01, -42.35, 0.03]],
    "6.3": [[-0.24, -40.63, -41.65], [-39.49, 0.00, -41.76], [-40.48, -42.46, 0.01]],
    "6.4": [[0.04, -0.47, -0.76], [0.33, 0.09, -0.08], [0.48, 0.13, 0.21]],
}


def irl_reward(k: float, goal: float, seed: int):
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(goal,), resistances=(k,)), seed)
        demos, _ = preprocess(f"{tmp}/raw", PreprocessParams())
    env = make_env("arm", resistance=k, goal=goal)
    random = sample_random(env, 3000, np.random.default_rng(seed))
    return fit_irl(demos, random, env, IRLParams(), np.random.default_rng(seed)).reward


def matrix(kind: str, envs: list, rewards: list | None, params: ModelParams, n_train: int,
           n_match: int, seed: int) -> np.ndarray:
    models, batches = [], []
    for i, env in enumerate(envs):
        train = sample_random(env, n_train, np.random.default_rng([seed, i, 0]))
        test = sample_random(env, n_match, np.random.default_rng([seed, i, 1]))
        if rewards is not None:
            train.r = rewards[i].reward(train.s, train.a)
            test.r = rewards[i].reward(test.s, test.a)
        models.append(fit_model(train, kind, params, np.random.default_rng(seed)))
        batches.append(test)
    return np.array([[m.score(b) for m in models] for b in batches])


def show(name: str, title: str, labels: list[str], runs: list[np.ndarray]) -> bool:
    mean = np.mean(runs, axis=0)
    wins = np.sum([np.argmax(r, axis=1) == np.arange(len(r)) for r in runs], axis=0)
    print(f"\nTable {name}: {title}  (mean over {len(runs)} sets; thesis in brackets)")
    print(" " * 14 + "".join(f"{lab + ' model':>22s}" for lab in labels) + "   diagonal best")
    for i, lab in enumerate(labels):
        cells = "".join(f"{mean[i, j]:11.3f} [{THESIS[name][i][j]:7.2f}]"
                        for j in range(len(labels)))
        print(f"{lab + ' samples':14s}{cells}   {wins[i]}/{len(runs)}")
    diag = np.diag(mean)
    off = mean[~np.eye(len(labels), dtype=bool)].reshape(len(labels), -1)
    margin = (diag - off.max(axis=1)).min()
    print(f"smallest margin of the diagonal over the best off-diagonal entry: {margin:.3f}")
    return bool(np.all(wins == len(runs)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    t0 = time.perf_counter()
    goals = [0.1017, 0.1081, 0.0726]
    reward_envs = [make_env("arm", resistance=3.0, goal=g) for g in goals]
    rewards = [irl_reward(3.0, g, 0) for g in goals]
    runs = {name: [] for name in THESIS}
    resistances = [0.0, 1.5, 3.0]
    dyn_envs = [make_env("arm", resistance=k, goal=0.0792) for k in resistances]
    for seed in range(args.seeds):
        runs["6.1"].append(matrix("reward", reward_envs, rewards, ModelParams(), 5000, 2000,
                                  seed))
        runs["6.2"].append(matrix("transition", dyn_envs, None, ModelParams(), 2000, 2000,
                                  seed))
        runs["6.3"].append(matrix("transition", dyn_envs, None,
                                  ModelParams(model="lg", inputs=3), 2000, 2000, seed))
        runs["6.4"].append(matrix("transition", dyn_envs, None,
                                  ModelParams(model="lg", inputs=2), 2000, 2000, seed))
    ok = {}
    ok["6.1"] = show("6.1", "reward trees, depth 3", [f"g{g}" for g in goals], runs["6.1"])
    labels = [f"k{k}" for k in resistances]
    ok["6.2"] = show("6.2", "transition trees, depth 3", labels, runs["6.2"])
    ok["6.3"] = show("6.3", "transition linear-Gaussians, 3 inputs", labels, runs["6.3"])
    ok["6.4"] = show("6.4", "transition linear-Gaussians, 2 inputs", labels, runs["6.4"])
    for name in ("6.1", "6.2", "6.3"):
        print(f"target: Table {name} best of every row on the diagonal on every set: "
              f"{'met' if ok[name] else 'NOT met'}")
    print(f"Table 6.4 (2 inputs) diagonal on every set: {ok['6.4']} (the thesis: blurred)")
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
