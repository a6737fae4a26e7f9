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
3-input linear-Gaussians; 2-input models blur it (the thesis's Table 6.4).  Printed
per score (``--scores``): the thesis's f_CDF (mean log f_CDF) and armrl's default
Gaussian (floored Gaussian log density; docs/design.md §10.7).

Then a library of seven transition trees (resistances 0.0, 0.5, ..., 3.0; 2000
random transitions each) matched with fresh batches of 2000, per score.  Targets
(default score): every batch's best score on its own model on every set, and the
batches at least 1.0 N s/m from every model rejected: resistances 4.0 and 5.0
against the seven, and 1.5 against the library without 1.0, 1.5 and 2.0.

    python bench/table6.py [--seeds 5] [--scores f_cdf gaussian]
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
from armrl.models.params import SCORES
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


def assessed(kind: str, envs: list, rewards: list | None, params: ModelParams, n_train: int,
             n_match: int, seed: int, more: list | None = None) -> np.ndarray:
    """(batches, models, 2) scores and margins: one model per env, one fresh batch per env
    and per env of ``more`` (batches only)."""
    models, batches = [], []
    for i, env in enumerate(envs + (more or [])):
        test = sample_random(env, n_match, np.random.default_rng([seed, i, 1]))
        if rewards is not None:
            test.r = rewards[i].reward(test.s, test.a)
        batches.append(test)
        if i >= len(envs):
            continue
        train = sample_random(env, n_train, np.random.default_rng([seed, i, 0]))
        if rewards is not None:
            train.r = rewards[i].reward(train.s, train.a)
        models.append(fit_model(train, kind, params, np.random.default_rng(seed)))
    return np.array([[m.assess(b) for m in models] for b in batches])


def matrix(*args) -> np.ndarray:
    """The scores of :func:`assessed` (batches, models)."""
    return assessed(*args)[..., 0]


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


def tables(score: str, seeds: int, rewards: list) -> dict[str, bool]:
    """Tables 6.1-6.4 with one score; whether each diagonal held on every set."""
    goals = [0.1017, 0.1081, 0.0726]
    reward_envs = [make_env("arm", resistance=3.0, goal=g) for g in goals]
    runs = {name: [] for name in THESIS}
    resistances = [0.0, 1.5, 3.0]
    dyn_envs = [make_env("arm", resistance=k, goal=0.0792) for k in resistances]
    for seed in range(seeds):
        runs["6.1"].append(matrix("reward", reward_envs, rewards, ModelParams(score=score),
                                  5000, 2000, seed))
        runs["6.2"].append(matrix("transition", dyn_envs, None, ModelParams(score=score),
                                  2000, 2000, seed))
        runs["6.3"].append(matrix("transition", dyn_envs, None,
                                  ModelParams(model="lg", inputs=3, score=score), 2000, 2000,
                                  seed))
        runs["6.4"].append(matrix("transition", dyn_envs, None,
                                  ModelParams(model="lg", inputs=2, score=score), 2000, 2000,
                                  seed))
    print(f"\n=== {score} score ===")
    labels = [f"k{k}" for k in resistances]
    return {"6.1": show("6.1", "reward trees, depth 3", [f"g{g}" for g in goals], runs["6.1"]),
            "6.2": show("6.2", "transition trees, depth 3", labels, runs["6.2"]),
            "6.3": show("6.3", "transition linear-Gaussians, 3 inputs", labels, runs["6.3"]),
            "6.4": show("6.4", "transition linear-Gaussians, 2 inputs", labels, runs["6.4"])}


SEVEN = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
FAR = [4.0, 5.0]  # at least 1.0 from every one of SEVEN
GAP = [0, 1, 5, 6]  # SEVEN without 1.0, 1.5 and 2.0: 1.5 is 1.0 from the nearest


def seven(score: str, seeds: int) -> tuple[bool, bool]:
    """The seven-resistance library: own model best on every set; far batches rejected."""
    envs = [make_env("arm", resistance=k, goal=0.0792) for k in SEVEN]
    more = [make_env("arm", resistance=k, goal=0.0792) for k in FAR]
    wins, margins, far, gap, near = np.zeros(len(SEVEN), int), [], [], [], []
    for seed in range(seeds):
        a = assessed("transition", envs, None, ModelParams(score=score), 2000, 2000, seed,
                     more)
        own = a[: len(SEVEN), :, 0]
        best = own.argmax(axis=1)
        wins += best == np.arange(len(SEVEN))
        margins.append([a[i, i, 1] for i in range(len(SEVEN))])  # own batch's margin
        near += [a[i, j, 1] for i in range(len(SEVEN)) for j in (i - 1, i + 1)
                 if 0 <= j < len(SEVEN)]  # a neighbour's (0.5 away) batch on a model
        far.append([a[len(SEVEN) + j, a[len(SEVEN) + j, :, 0].argmax(), 1]
                    for j in range(len(FAR))])
        j = GAP[int(a[3, GAP, 0].argmax())]
        gap.append(a[3, j, 1])
    margins, far, gap, near = (np.array(x) for x in (margins, far, gap, near))
    print(f"\nSeven transition trees (k {SEVEN}), {score} score, {seeds} sets")
    print("  batch:                  " + "".join(f"{k:>8}" for k in SEVEN))
    print("  own model best on       " + "".join(f"{w:>6}/{seeds}" for w in wins))
    print("  own model's margin      " + "".join(f"{m:8.2f}" for m in margins.mean(axis=0))
          + "   (mean over sets; below 0: rejected)")
    print(f"  a neighbour's batch (0.5 away) on a model: margin mean {near.mean():.2f}, max "
          f"{near.max():.2f}; rejected {(near < 0).sum()}/{near.size}")
    for j, k in enumerate(FAR):
        print(f"  k {k} batch, best model's margin: mean {far[:, j].mean():.2f}, "
              f"max {far[:, j].max():.2f}; rejected on {(far[:, j] < 0).sum()}/{seeds}")
    print(f"  k 1.5 batch on the library without 1.0-2.0: best model's margin mean "
          f"{gap.mean():.2f}, max {gap.max():.2f}; rejected on {(gap < 0).sum()}/{seeds}")
    own_ok = bool((wins == seeds).all())
    return own_ok, bool((far < 0).all() and (gap < 0).all())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--scores", nargs="+", choices=SCORES, default=list(SCORES))
    args = parser.parse_args()
    t0 = time.perf_counter()
    rewards = [irl_reward(3.0, g, 0) for g in (0.1017, 0.1081, 0.0726)]
    verdicts = []
    for score in args.scores:
        ok = tables(score, args.seeds, rewards)
        for name in ("6.1", "6.2", "6.3"):
            verdicts.append(f"{score}: Table {name} best of every row on the diagonal on "
                            f"every set: {'met' if ok[name] else 'NOT met'}")
        verdicts.append(f"{score}: Table 6.4 (2 inputs) diagonal on every set: {ok['6.4']} "
                        "(the thesis: blurred)")
        own, far = seven(score, args.seeds)
        verdicts.append(f"{score}: seven models, own best on every set: "
                        f"{'met' if own else 'NOT met'}; batches >= 1.0 away rejected: "
                        f"{'met' if far else 'NOT met'}")
    print("\n" + "\n".join(verdicts))
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
