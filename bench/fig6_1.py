"""Fig. 6.1 (thesis §6.6.4): gradient biasing toward a fixed policy on the arm.

Target task: resistance 3.0, goal 0.0792.  Biasing policies: the kept policy
of 20 DPG learners x 300 cycles on resistance 3.0 with goal 0.0726 (near),
0.0528 (medium) or 0.1017 (far), for each of ``--source-sets`` independently
trained sets; and no biasing.  Learners: ``--learners`` per condition (in
batches of 40), 200 cycles x 10 evaluation episodes from random starts, on
the true reward, eq. 6.6 with the default biasing rate (docs/design.md §11.2).
Printed: each source policy's own return on the target used directly (policy
reuse), and per condition the mean return over cycles 1-100 and 181-200 with
the gain over no biasing and its 95% bootstrap interval (over learners).

Targets: near source, cycles 1-100 at least 25% better than no
biasing with the interval above zero, on every source set; far source, last 20
cycles within 10% of no biasing (pooled over sets).

``--variant`` (repeatable) runs the biased learners once per variant, each a
comma-separated list of LearnParams settings (``""``: the defaults; e.g.
``bias_critic=1,actor_warmup=3000``, both beyond the thesis); the unbiased
learners and the source policies are shared.  ``--seed`` shifts every seed (fresh
source sets and learners).

``--basis`` chooses every learner's basis (sources and targets): ``tabular``, the
thesis's one-hot grid, or ``default``, the arm's (docs/learner.md); run the bench once
per basis to print both.

    python bench/fig6_1.py [--learners 120] [--source-sets 2] [--cycles 200]
                           [--variant SETTINGS ...] [--seed 0] [--basis default|tabular]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import evaluate
from armrl.transfer import learn_with_transfer

SOURCES = {"near 0.0726": 0.0726, "medium 0.0528": 0.0528, "far 0.1017": 0.1017}


def learners(env, n: int, cycles: int, seed: int, bias=None, **settings) -> np.ndarray:
    """(cycles, n) mean evaluation returns of n learners, in batches of 40."""
    out = []
    for b, first in enumerate(range(0, n, 40)):
        p = LearnParams(learners=min(40, n - first), cycles=cycles, eval_episodes=10,
                        final_episodes=1, **settings)
        out.append(learn_with_transfer(env, p, np.random.default_rng([seed, b]),
                                       bias=bias).mean_return)
    return np.concatenate(out, axis=1)


def parse_variant(text: str) -> dict:
    """``"bias_critic=1,actor_warmup=3000"`` -> LearnParams settings."""
    out = {}
    for item in filter(None, text.split(",")):
        key, _, value = item.partition("=")
        kind = type(getattr(LearnParams, key))
        out[key] = bool(int(value)) if kind is bool else kind(value)
    return out


def bootstrap_gain(curves: np.ndarray, base: np.ndarray, rng, n_boot: int = 2000):
    """Relative gain of mean(curves) over mean(base) (returns are negative: gain > 0 means
    better), with a 95% bootstrap interval over learners."""
    def gain(a, b):
        return (a.mean() - b.mean()) / abs(b.mean())
    boots = [gain(rng.choice(curves, len(curves)), rng.choice(base, len(base)))
             for _ in range(n_boot)]
    return gain(curves, base), np.percentile(boots, [2.5, 97.5])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--learners", type=int, default=120)
    parser.add_argument("--source-sets", type=int, default=2)
    parser.add_argument("--cycles", type=int, default=200)
    parser.add_argument("--variant", action="append", default=None,
                        help="LearnParams settings of the biased learners (repeatable)")
    parser.add_argument("--seed", type=int, default=0, help="shifts every seed")
    parser.add_argument("--basis", choices=("default", "tabular"), default="default")
    args = parser.parse_args()
    basis = {} if args.basis == "default" else {"basis": args.basis}
    variants = {v or "defaults": {**basis, **parse_variant(v)} for v in (args.variant or [""])}
    t0 = time.perf_counter()
    target = make_env("arm", resistance=3.0, goal=0.0792)
    rng = np.random.default_rng(args.seed)
    base = learners(target, args.learners, args.cycles, seed=1 + 1000 * args.seed, **basis)
    early, late = slice(0, min(100, args.cycles)), slice(max(0, args.cycles - 20), None)
    print(f"Fig. 6.1: target k 3.0 goal 0.0792; {args.learners} learners per condition x "
          f"{args.cycles} cycles x 10 evaluation episodes; true reward; seed {args.seed}; "
          f"{args.basis} basis")
    print(f"{'condition':44s} {'reuse on target':>16s} {'cycles 1-100':>13s} "
          f"{'gain [95% CI]':>24s} {'last 20':>9s} {'gain':>7s}")
    print(f"{'no biasing':44s} {'':>16s} {base[early].mean():13.1f} {'':>24s} "
          f"{base[late].mean():9.1f}")
    verdict_near = {name: [] for name in variants}
    far_late = {name: [] for name in variants}
    for s in range(args.source_sets):
        for label, goal in SOURCES.items():
            src = make_env("arm", resistance=3.0, goal=goal)
            res = learn(src, LearnParams(learners=20, cycles=300, eval_episodes=5, **basis),
                        np.random.default_rng([100 + s + 1000 * args.seed, int(goal * 1e4)]))
            policy = res.best_policy()
            reuse = evaluate(target, policy.act, 200, np.random.default_rng(5)).summary()
            for name, settings in variants.items():
                curves = learners(target, args.learners, args.cycles,
                                  seed=10 + s + 1000 * args.seed, bias=policy, **settings)
                g, ci = bootstrap_gain(curves[early].mean(axis=0), base[early].mean(axis=0),
                                       rng)
                g_late = (curves[late].mean() - base[late].mean()) / abs(base[late].mean())
                print(f"{f'set {s} {label} [{name}]':44s} {reuse['mean_return']:9.1f} / "
                      f"{reuse['success_rate']:3.0%} {curves[early].mean():13.1f} "
                      f"{g:+8.1%} [{ci[0]:+6.1%}, {ci[1]:+6.1%}] {curves[late].mean():9.1f} "
                      f"{g_late:+7.1%}", flush=True)
                if label.startswith("near"):
                    verdict_near[name].append(bool(g >= 0.25 and ci[0] > 0))
                if label.startswith("far"):
                    far_late[name].append(curves[late].mean())
    for name in variants:
        far_gap = (np.mean(far_late[name]) - base[late].mean()) / abs(base[late].mean())
        near = verdict_near[name]
        print(f"[{name}] near source >= 25% better over cycles 1-100, interval above 0, "
              f"every set: {'met' if all(near) else 'NOT met'} ({near})")
        print(f"[{name}] far source last 20 cycles within 10% of no biasing (pooled): "
              f"{'met' if far_gap >= -0.10 else 'NOT met'} ({far_gap:+.1%})")
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
