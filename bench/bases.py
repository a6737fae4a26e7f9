"""Learner bases per domain: the thesis's one-hot grid against tile coding.

Protocol per domain task, basis setting and seed: 20 COPDAC-Q learners on the
true reward (the domain's step sizes and sigma), ``--cycles`` learning episodes,
10 evaluation episodes per cycle.  Printed per setting: the mean return (and
success) over the last 20% of cycles and over the first 20%, as mean +- std
over seeds of the mean over learners and tasks.  Settings: ``tabular`` (the
domain's bins), ``tiles`` with T = 8 on the domain's bins, and ``tiles`` on
two thirds of them (wider tiles: more generalisation).

``default`` is the domain's registered default, whatever it is.  ``--setting``
(repeatable) adds a row of LearnParams settings, e.g. ``basis=tiles,bins=8x20``.

Used to choose each domain's default basis (``--seeds 0 1 2``) and to confirm
the choice on fresh seeds (``--seeds 3 4 5 6 7``).

    python bench/bases.py [--domains arm cartpole cartpole-discrete mountaincar pendulum]
                          [--seeds 0 1 2] [--only tabular tiles default]
                          [--setting KEY=VALUE,... ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armrl.envs import make_env
from armrl.rl.learn import learn
from armrl.rl.params import DPGParams, LearnParams

# domain -> (tasks as env params, cycles); the arm's two hardest goals at k = 3.0
DOMAINS = {
    "arm": ([{"resistance": 3.0, "goal": 0.0726}, {"resistance": 3.0, "goal": 0.1017},
             {"resistance": 0.0, "goal": 0.0528}], 300),
    "cartpole": ([{"pole_mass": 0.1}, {"pole_mass": 1.0}, {"pole_mass": 2.0}], 100),
    "cartpole-discrete": ([{"pole_mass": 0.1, "discrete": True},
                           {"pole_mass": 1.0, "discrete": True},
                           {"pole_mass": 2.0, "discrete": True}], 100),
    "mountaincar": ([{}], 100),
    "pendulum": ([{}], 100),
}


def settings(env, extra: list[str]) -> dict[str, dict]:
    bins = tuple(DPGParams(basis="tabular").resolve(env)["bins"])
    wide = tuple(max(2, round(b * 2 / 3)) for b in bins)
    rows = {"default": {},
            "tabular": {"basis": "tabular"},
            "tiles": {"basis": "tiles", "tilings": 8, "bins": bins},
            f"tiles {'x'.join(map(str, wide))}": {"basis": "tiles", "tilings": 8, "bins": wide}}
    return {**rows, **{text: parse_setting(text) for text in extra}}


def parse_setting(text: str) -> dict:
    """``"basis=tiles,bins=8x20,alpha_theta=0.1"`` -> LearnParams keyword arguments."""
    out = {}
    for item in filter(None, text.split(",")):
        key, _, value = item.partition("=")
        out[key] = (tuple(int(b) for b in value.split("x")) if key == "bins" else
                    value if key == "basis" else float(value) if "." in value or "e" in value
                    else int(value))
    return out


def run(domain: str, seeds: list[int], only: list[str] | None, extra: list[str]) -> None:
    tasks, cycles = DOMAINS[domain]
    name = "cartpole" if domain.startswith("cartpole") else domain
    envs = [make_env(name, **task) for task in tasks]
    k = max(1, cycles // 5)
    print(f"\n{domain}: {len(tasks)} task(s) {tasks}, 20 learners x {cycles} cycles, "
          f"seeds {seeds}; mean over learners and tasks, +- std over seeds")
    print(f"{'setting':18s} {'last ' + str(k):>16s} {'success':>8s} {'first ' + str(k):>16s} "
          f"{'s/run':>6s}")
    for label, kw in settings(envs[0], extra).items():
        if only and label not in only and label not in extra:
            continue
        last, first, succ, wall = [], [], [], []
        for seed in seeds:
            per_task = []
            for t, env in enumerate(envs):
                t0 = time.perf_counter()
                res = learn(env, LearnParams(learners=20, cycles=cycles, eval_episodes=10, **kw),
                            np.random.default_rng([seed, t]))
                wall.append(time.perf_counter() - t0)
                per_task.append((res.mean_return[-k:].mean(), res.success_rate[-k:].mean(),
                                 res.mean_return[:k].mean()))
            lt, st, ft = np.mean(per_task, axis=0)
            last.append(lt)
            succ.append(st)
            first.append(ft)
        print(f"{label:18s} {np.mean(last):8.1f} +- {np.std(last):5.1f} "
              f"{100 * np.mean(succ):7.1f}% {np.mean(first):8.1f} +- {np.std(first):5.1f} "
              f"{np.mean(wall):6.1f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domains", nargs="+", default=list(DOMAINS), choices=list(DOMAINS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--only", nargs="+", help="rows to run, by label")
    parser.add_argument("--setting", action="append", default=[],
                        help="an extra row of LearnParams settings (repeatable)")
    args = parser.parse_args()
    for domain in args.domains:
        run(domain, args.seeds, args.only, args.setting)


if __name__ == "__main__":
    main()
