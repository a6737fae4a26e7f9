"""Environment stepping speed: single and batch arm (and cart-pole), against Gymnasium.

Reference measured in the same run: Gymnasium's CartPoleEnv (unwrapped), one
``step`` call per environment step, the usual way classic-control
environments are stepped.  Targets: a batch of 1000 arms >= 20
million steps/s in total.

    python bench/envs.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from armrl.envs import make_env


def _median_rate(fn, steps: int, repeats: int) -> tuple[float, float]:
    """(median steps per second, median seconds per call) of ``fn`` doing ``steps`` steps."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    return steps / med, med


def single(env_name: str, params: dict, steps: int):
    env = make_env(env_name, **params)
    env.reset(seed=0)
    action = np.array([0.1])

    def go():
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
    return go


def batch(env_name: str, params: dict, n: int, steps: int):
    vec = make_env(env_name, **params).vector(n)
    vec.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (n, 1))

    def go():
        for _ in range(steps):
            vec.step(actions)
    return go


def gymnasium_cartpole(steps: int):
    import gymnasium

    env = gymnasium.make("CartPole-v1").unwrapped
    env.reset(seed=0)

    def go():
        for _ in range(steps):
            _, _, term, _, _ = env.step(1)
            if term:
                env.reset()
    return go


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    ref_rate, ref_t = _median_rate(gymnasium_cartpole(20_000), 20_000, args.repeats)
    rows = [("Gymnasium CartPoleEnv.step (reference)", ref_rate, ref_t)]
    arm = {"resistance": 3.0, "goal": 0.0792}
    for label, fn, steps in [
        ("armrl arm, single env", single("arm", arm, 20_000), 20_000),
        ("armrl cartpole, single env", single("cartpole", {}, 20_000), 20_000),
        ("armrl arm, batch of 1000", batch("arm", arm, 1000, 2000), 2000 * 1000),
        ("armrl cartpole, batch of 1000", batch("cartpole", {}, 1000, 2000), 2000 * 1000),
        ("armrl arm, batch of 20 (DPG learners)", batch("arm", arm, 20, 20_000), 20 * 20_000),
    ]:
        rate, t = _median_rate(fn, steps, args.repeats)
        rows.append((label, rate, t))
    print(f"median of {args.repeats} repeats; ratio = steps/s relative to the reference")
    print(f"{'case':42s} {'steps/s':>14s} {'ratio':>8s} {'time/call':>11s}")
    for label, rate, t in rows:
        print(f"{label:42s} {rate:14,.0f} {rate / ref_rate:8.2f} {t:10.3f}s")
    batch_rate = rows[3][1]
    verdict = "met" if batch_rate >= 20e6 else "NOT met"
    print(f"target batch of 1000 arms >= 20,000,000 steps/s: {verdict} ({batch_rate:,.0f})")


if __name__ == "__main__":
    main()
