"""CT-CSIRL on many demonstrations: fit time and memory against the number of rows.

Run by hand, not in CI (about 4 minutes at the default sizes, one core):

    python bench/irl_scale.py [--trials 50 100 225] [--random 20000]

Per size: ``synth-logs`` of 2 subjects x ``trials`` reaches (arm, resistance 3, goal
0.0792, seed 0) preprocessed into demonstrations, ``--random`` uniform-random
transitions of the task (seed 0), then ``fit_irl`` (CT-CSIRL, armrl's defaults) in a
fresh process that reports its fit time and peak memory.  Printed per size: the rows,
the time, the time per demonstration row and the growth against the smallest size
beside n log n's (target: 100,000 demonstration rows under 2 minutes).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys

CHILD = """
import json, resource, sys, tempfile, time
import numpy as np
from armrl.envs import make_env
from armrl.haptics.demonstrations import preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import SynthLogsParams, synth_logs
trials, n_random = int(sys.argv[1]), int(sys.argv[2])
env = make_env("arm", resistance=3.0, goal=0.0792)
with tempfile.TemporaryDirectory() as tmp:
    synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(0.0792,), resistances=(3.0,),
                                             trials=trials, subjects=2), 0)
    demos, _ = preprocess(f"{tmp}/raw")
random = sample_random(env, n_random, np.random.default_rng(0))
t = time.perf_counter()
fit_irl(demos, random, env, IRLParams(), np.random.default_rng(0))
took = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 / 1024
print(json.dumps({"rows": len(demos), "s": took, "gb": peak}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, nargs="+", default=[50, 100, 225],
                        help="reaches per subject (2 subjects)")
    parser.add_argument("--random", type=int, default=20000)
    args = parser.parse_args()
    print(f"CT-CSIRL on the arm (k 3, goal 0.0792), {args.random:,} random transitions")
    print(f"{'rows':>9s} {'fit s':>7s} {'us/row':>7s} {'growth':>7s} {'n log n':>8s} "
          f"{'peak GB':>8s}")
    base = None
    for trials in args.trials:
        out = subprocess.run([sys.executable, "-c", CHILD, str(trials), str(args.random)],
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        base = base or (r["rows"], r["s"])
        nlogn = r["rows"] * math.log(r["rows"]) / (base[0] * math.log(base[0]))
        print(f"{r['rows']:9,d} {r['s']:7.1f} {1e6 * r['s'] / r['rows']:7.0f} "
              f"{r['s'] / base[1]:7.2f} {nlogn:8.2f} {r['gb']:8.2f}", flush=True)


if __name__ == "__main__":
    main()
