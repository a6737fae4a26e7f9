"""The screened log_cdf split search (``TreeParams.screen``) against the search over every
candidate (``screen=0``, the thesis's), on the data the linear-Gaussian trees meet.

Per data set and screen K: the fit time (median of ``--repeats``) and its ratio to
``screen=0`` in the same run, the mean log-likelihood per row on the training rows and on
20% held-out rows (a seeded random split), and whether the tree is the one of every
candidate (same features and thresholds node for node).  Data sets:

- ``demos``: synthetic demonstrations (``synth-logs``, 10 trials at k 3.0 N s/m,
  ``preprocess``) of the thesis's five arm goals and two reach goals in space (6-D s ->
  3-D a), each on ``--demo-seeds`` seeds, s -> a: CT-CSIRL's score tree (depth 20, leaves
  of at least 50).  Printed per K over those sets: the held-out and training gaps to
  ``screen=0`` (mean, sd, min, max) and how many trees are the same; one greedy split
  chosen otherwise changes the whole subtree, so single sets scatter both ways;
- ``arm transitions``: 3,000 random arm transitions, (s, a) -> s': the models stage's
  lg-tree (depth 3, leaves of 20);
- ``bench n``: bench/trees.py's data (sin(3 x0) + x1 x2 + noise), depth 20, leaves of 5:
  issue 26's linear-Gaussian tree (target at n 50,000: at most 5 s); 80% of the rows
  are the training rows (40,035 of 50,000).

    python bench/screen.py [--screens 8 16 32 64] [--sizes 15000 50000] [--demo-seeds 4]
                           [--repeats 1]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from armrl.envs import make_env
from armrl.haptics.demonstrations import preprocess
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import GOALS, REACH_GOALS, SynthLogsParams, synth_logs
from armrl.trees import TreeParams, fit_tree

sys.path.insert(0, str(Path(__file__).resolve().parent))
from trees import make_data  # bench/trees.py's data


def demos(goal: tuple[float, ...], seed: int):
    params = SynthLogsParams(goals=(goal[0],), goal_y=tuple(goal[1:2]), goal_z=tuple(goal[2:3]),
                             resistances=(3.0,), trials=10)
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", params, seed)
        tr, _ = preprocess(f"{tmp}/raw")
    return tr.s, tr.a


def data_sets(sizes: list[int]):
    tr = sample_random(make_env("arm", resistance=3.0, goal=0.0792), 3000,
                       np.random.default_rng(0))
    yield "arm transitions", np.column_stack([tr.s, tr.a]), tr.s2, {"max_depth": 3,
                                                                     "min_samples_leaf": 20}
    for n in sizes:
        X, y = make_data(n)
        yield f"bench {n}", X, y, {"max_depth": 20, "min_samples_leaf": 5}


def fit(X, Y, settings: dict, screen: int, repeats: int):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        tree = fit_tree(X, Y, TreeParams(criterion="log_cdf", screen=screen, **settings))
        times.append(time.perf_counter() - t)
    return float(np.median(times)), tree


def same_tree(a, b) -> bool:
    return (np.array_equal(a.feature, b.feature)
            and np.array_equal(a.threshold, b.threshold, equal_nan=True))


def held_split(X, Y):
    held = np.random.default_rng(1).random(len(X)) < 0.2
    return (X[~held], Y[~held]), (X[held], Y[held])


def demo_gaps(screens: list[int], seeds: int) -> None:
    """The held-out and training gaps of each screen over the demonstration sets."""
    settings = {"max_depth": 20, "min_samples_leaf": 50}
    gaps = {k: [] for k in screens}
    for seed in range(seeds):
        for goal in [(g,) for g in GOALS] + list(REACH_GOALS[:2]):
            train, held = held_split(*demos(goal, seed))
            _, ref = fit(*train, settings, 0, 1)
            ref_ll = ref.log_prob(*held).mean(), ref.log_prob(*train).mean()
            for k in screens:
                tree = fit(*train, settings, k, 1)[1]
                ll = tree.log_prob(*held).mean(), tree.log_prob(*train).mean()
                gaps[k].append([100 * (a - b) / abs(b) for a, b in zip(ll, ref_ll, strict=True)]
                               + [same_tree(tree, ref)])
    print(f"demos: {seeds} seeds x {len(GOALS)} arm + 2 reach goals, gaps to screen 0")
    for k in screens:
        g = np.array(gaps[k])
        print(f"  screen {k:>3}: held {g[:, 0].mean():+.2f}% +- {g[:, 0].std():.2f} "
              f"(min {g[:, 0].min():+.2f}, max {g[:, 0].max():+.2f}), train "
              f"{g[:, 1].mean():+.2f}% +- {g[:, 1].std():.2f}, same tree "
              f"{int(g[:, 2].sum())}/{len(g)}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--screens", type=int, nargs="+", default=[8, 16, 32, 64])
    parser.add_argument("--sizes", type=int, nargs="+", default=[15000, 50000])
    parser.add_argument("--demo-seeds", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    if args.demo_seeds:
        demo_gaps(args.screens, args.demo_seeds)
    print(f"{'data':<18} {'rows':>6} {'screen':>6} {'fit s':>7} {'x every':>7} "
          f"{'train ll':>9} {'held ll':>9} {'held gap':>8}  same tree")
    for name, X, Y, settings in data_sets(args.sizes):
        train, held = held_split(X, Y)
        ref_t, ref = fit(*train, settings, 0, args.repeats)
        ref_held = ref.log_prob(*held).mean()
        for screen in [0, *args.screens]:
            t, tree = (ref_t, ref) if screen == 0 else fit(*train, settings, screen,
                                                             args.repeats)
            ll_held = tree.log_prob(*held).mean()
            gap = 100 * (ll_held - ref_held) / abs(ref_held)
            print(f"{name:<18} {len(train[0]):>6} {screen:>6} {t:>7.2f} {t / ref_t:>7.3f} "
                  f"{tree.log_prob(*train).mean():>9.4f} {ll_held:>9.4f} {gap:>+7.2f}%  "
                  f"{'yes' if same_tree(tree, ref) else 'no'}", flush=True)


if __name__ == "__main__":
    main()
