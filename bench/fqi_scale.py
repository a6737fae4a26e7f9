"""One-tree FQI on the arm from 5,000 to 1,000,000 transitions: time, memory and growth.

Run by hand, not in CI (about 10-25 minutes at the default sizes, one core):

    python bench/fqi_scale.py [--sizes 5000 20000 80000 320000 1000000]
                              [--split-search exact hist] [--n-init 100] [--n-fqi 5]

Per size n: n uniform-random transitions of the arm (resistance 3, goal 0.0792) from the
sampling starts in 10-step episodes (seed 0), then ``fitted_q_iteration`` with one tree
(armrl's defaults otherwise) in a fresh subprocess, which reports its FQI time and its
peak resident memory.  Printed per size: the time, the time per transition, the growth
against the smallest size in the same run beside n log n's (a ratio above 1 grows
faster than n log n), and the peak memory (target: 1,000,000 transitions under 10
minutes within 4 GB).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys

CHILD = """
import json, resource, sys, time
import numpy as np
from armrl.envs import make_env
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.params import FQIParams
from armrl.rl.rollout import sample_random
n, search, n_init, n_fqi = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
env = make_env("arm", resistance=3.0, goal=0.0792)
samples = sample_random(env, n, np.random.default_rng(0))
params = FQIParams(n_init=n_init, n_fqi=n_fqi, split_search=search, n_jobs=1)
t = time.perf_counter()
res = fitted_q_iteration(samples, env, params, np.random.default_rng(0))
took = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 / 1024
print(json.dumps({"s": took, "gb": peak, "nodes": int(res.log["nodes"][-1])}))
"""


def run(n: int, search: str, n_init: int, n_fqi: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), search, str(n_init),
                          str(n_fqi)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+",
                        default=[5000, 20000, 80000, 320000, 1000000])
    parser.add_argument("--split-search", nargs="+", default=["exact", "hist"],
                        choices=["exact", "hist"])
    parser.add_argument("--n-init", type=int, default=100)
    parser.add_argument("--n-fqi", type=int, default=5)
    args = parser.parse_args()
    run(2000, args.split_search[0], 1, 1)  # compile the kernels once, outside the timings
    print(f"one-tree FQI on the arm, N_init {args.n_init}, N_FQI {args.n_fqi}; "
          "growth: time / time at the smallest size, beside n log n's")
    print(f"{'search':>6s} {'n':>9s} {'time s':>8s} {'us/transition':>14s} {'growth':>8s} "
          f"{'n log n':>8s} {'ratio':>6s} {'peak GB':>8s} {'nodes':>8s}")
    for search in args.split_search:
        base = None
        for n in args.sizes:
            r = run(n, search, args.n_init, args.n_fqi)
            if base is None:
                base = (n, r["s"])
            growth = r["s"] / base[1]
            nlogn = n * math.log(n) / (base[0] * math.log(base[0]))
            print(f"{search:>6s} {n:9,d} {r['s']:8.1f} {1e6 * r['s'] / n:14.2f} {growth:8.1f} "
                  f"{nlogn:8.1f} {growth / nlogn:6.2f} {r['gb']:8.2f} {r['nodes']:8,d}",
                  flush=True)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024 / 1024
    print(f"largest child peak: {peak:.2f} GB")


if __name__ == "__main__":
    main()
