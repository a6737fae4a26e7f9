"""Fig. 4.1 (thesis §4.5.3): T-CSIRL vs D-CSIRL rewards on discrete cart-pole.

Protocol per pole mass and seed: a DPG expert trained on the true reward
(20 learners x 100 cycles, best policy kept), 3000 expert transitions
(whole episodes from the evaluation starts) and 3000 random transitions
(10-step episodes from the sampling starts); T-CSIRL (depth 20), D-CSIRL on
raw features (the thesis's baseline) and D-CSIRL on the tabular basis
(docs/design.md §7); then 20 learners x 20 cycles x 10 evaluation episodes on each
reward and on the true reward, on each learner basis of ``--bases`` (paired: the
same generators): ``default`` (the domain's, docs/learner.md) and ``tabular`` (the
thesis's 4 x 20 one-hot grid; the expert always learns on it, so the
demonstrations are the thesis's).  Printed: mean return over the last 5 cycles
(mean over learners), as mean +- std over seeds; then per seed the expert's
return, its demonstrations' mean |state| and T-CSIRL's result (the spread
over seeds follows the expert: a kept expert that survives by large swings,
mean |thetadot| 0.19-0.47 instead of 0.11-0.16, is hard to imitate in 20
cycles, even on an exact imitation reward of its own policy).

Targets: T-CSIRL >= 175 for every mass; D-CSIRL (raw) at least 30 lower (on
the first basis); on the default basis no mass and reward worse than on the
tabular one by more than the seed spread (the larger of the two sds).  A
prototype measured T-CSIRL 177-199, D-CSIRL raw 15-25, D-CSIRL tabular 165-185.

    python bench/fig4_1.py [--seeds 5] [--first-seed 0] [--masses 0.1 1.0 2.0]
                           [--bases default tabular] [--absorbing zero|worst|best]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.irl import IRLParams, fit_irl
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import rollout_policy, sample_random

VARIANTS = {"T-CSIRL": {"algorithm": "t-csirl"},
            "D-CSIRL raw": {"algorithm": "d-csirl", "features": "raw"},
            "D-CSIRL tabular": {"algorithm": "d-csirl", "features": "tabular"}}


def one_seed(mass: float, seed: int, bases: list[str], absorbing: str | None = None
             ) -> dict[str, float | np.ndarray]:
    env = make_env("cartpole", pole_mass=mass, discrete=True)
    seeds = np.random.SeedSequence([seed, int(mass * 1000)]).spawn(8)
    rngs = [np.random.default_rng(s) for s in seeds]
    expert_run = learn(env, LearnParams(learners=20, cycles=100, eval_episodes=10,
                                        basis="tabular"), rngs[0])
    policy = expert_run.best_policy()
    expert = rollout_policy(env, policy, 3000, rngs[1])
    random = sample_random(env, 3000, rngs[2])
    out = {"expert": expert_run.champion["mean_return"],
           "expert |s|": np.abs(expert.s).mean(axis=0)}
    rewards = {name: fit_irl(expert, random, env,
                             IRLParams(max_depth=20, absorbing=absorbing, **kw),
                             rngs[3 + i]).reward
               for i, (name, kw) in enumerate(VARIANTS.items())}
    rewards["true reward"] = None
    for basis in bases:
        shape = LearnParams(learners=20, cycles=20, eval_episodes=10,
                            **({} if basis == "default" else {"basis": basis}))
        for name, fn in rewards.items():  # every learner from the same generator state
            res = learn(env, shape, np.random.default_rng(seeds[6 if fn else 7]), reward=fn)
            out[f"{name} [{basis}]"] = float(res.mean_return[-5:].mean())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0,
                        help="seeds first-seed .. first-seed + seeds - 1 (fresh seeds: 5)")
    parser.add_argument("--masses", type=float, nargs="+", default=[0.1, 1.0, 2.0])
    parser.add_argument("--bases", nargs="+", default=["default", "tabular"],
                        choices=["default", "tabular", "tiles"])
    parser.add_argument("--absorbing", choices=["zero", "worst", "best"], default=None,
                        help="IRLParams.absorbing (unset: the default, from the data; zero: "
                             "the thesis's)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    names = [*VARIANTS, "true reward"]
    cols = ["expert", *(f"{n} [{b}]" for b in args.bases for n in names)]
    print(f"Fig. 4.1: mean return over the last 5 of 20 cycles (20 learners), mean +- std over "
          f"{args.seeds} seeds (expert: its kept policy re-evaluated on 100 episodes)")
    print(f"{'pole mass':>9s} " + " ".join(f"{c:>25s}" for c in cols))
    verdicts, details = [], []
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    first = args.bases[0]
    for mass in args.masses:
        runs = [one_seed(mass, seed, args.bases, args.absorbing) for seed in seeds]
        details += [(mass, seed, r) for seed, r in zip(seeds, runs, strict=True)]
        stats = {c: (np.mean([r[c] for r in runs]), np.std([r[c] for r in runs])) for c in cols}
        print(f"{mass:9.1f} " + " ".join(f"{m:18.1f} +- {s:4.1f}" for m, s in stats.values()))
        t, d = stats[f"T-CSIRL [{first}]"][0], stats[f"D-CSIRL raw [{first}]"][0]
        verdicts.append((mass, t >= 175, t - d >= 30, t, d))
        if {"default", "tabular"} <= set(args.bases):
            for n in names:
                (m1, s1), (m0, s0) = stats[f"{n} [default]"], stats[f"{n} [tabular]"]
                print(f"  {n}: default - tabular {m1 - m0:+.1f} (spread {max(s0, s1):.1f}): "
                      f"{'met' if m1 >= m0 - max(s0, s1) else 'NOT met'}")
    state_names = make_env("cartpole").state_names
    print(f"per seed: expert return, its demonstrations' mean |{'|, |'.join(state_names)}|, "
          f"T-CSIRL [{first}]")
    for mass, seed, r in details:
        spread = ", ".join(f"{v:.3f}" for v in r["expert |s|"])
        print(f"  mass {mass:.1f} seed {seed}: expert {r['expert']:6.1f}  |s| {spread}  "
              f"T-CSIRL {r[f'T-CSIRL [{first}]']:6.1f}")
    for mass, ok_t, ok_gap, t, d in verdicts:
        print(f"mass {mass} ({first} basis): T-CSIRL >= 175: {'met' if ok_t else 'NOT met'} "
              f"({t:.1f}); D-CSIRL raw at least 30 lower: {'met' if ok_gap else 'NOT met'} "
              f"(gap {t - d:.1f})")
    print(f"total time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
