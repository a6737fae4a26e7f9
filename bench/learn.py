"""Learner speed: 20 lockstep arm learners on a depth-20 CT-CSIRL reward, tiles and tabular.

Figures (same run, same machine, medians of alternating repeats): learning steps/s and
evaluation steps/s in total over the learners, on the CT-CSIRL reward tree, for the
tile-coded basis (the arm's default: bins (8, 8), 8 tilings) and the tabular basis (the
reference), for tiles on the true reward (reference: no reward model to query), and for
tiles on the numpy loops (reference: the episodes not compiled whole, armrl.rl.fused); the
cost of one reward query of 20 rows; and each compiled loop of the learner against the
numpy version it replaced (tests/rl/rl_reference.py) and the best numpy version found,
where that is another. Targets for tiles on the CT-CSIRL reward: >= 150,000 learning
steps/s and >= 1,500,000 evaluation steps/s.

Gymnasium's MuJoCo tasks (``--parts mujoco``, needs ``armrl[mujoco]``): steps/s of one
environment (Gymnasium's loop, the reference), of 20 copies in that loop and of 20 copies
stepped as one batch (armrl.envs.mujoco_batch), random actions, with resets; then 20
learners on the task's defaults, true reward: the environment's time per lockstep step
(its batch's steps and resets) against the learner's own (the rest of the learning
episodes).  Targets: the batch of 20 >= 3x one environment's steps/s; the
learner's own time <= the environment's.

    python bench/learn.py [--cycles 30] [--repeats 3] [--parts arm mujoco]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from armrl.envs import make_env
from armrl.envs.arm import ArmEnv
from armrl.haptics.demonstrations import PreprocessParams, preprocess
from armrl.irl import IRLParams, fit_irl
from armrl.rl.basis import TileBasis, linear_values
from armrl.rl.dpg import CopdacQ
from armrl.rl.learn import learn
from armrl.rl.params import LearnParams
from armrl.rl.rollout import sample_random
from armrl.stages.synth_logs import SynthLogsParams, synth_logs

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path[:0] = [str(TESTS / "trees"), str(TESTS / "rl")]
import rl_reference as ref  # noqa: E402  the numpy versions the compiled loops replaced
from tree_reference import numpy_predict, numpy_walk  # noqa: E402  what the compiled ones replaced

TILES = {"basis": "tiles", "bins": (8, 8), "tilings": 8}  # the arm's default (docs/learner.md)
TABULAR = {"basis": "tabular"}
LEARNERS, EVAL_EPISODES = 20, 10
TARGET_LEARN, TARGET_EVAL = 150_000, 1_500_000


class NumpyLoopArm(ArmEnv):
    """The arm without its compiled step: its learners run the numpy loops."""

    def step_kernel(self) -> None:
        return None


def ct_csirl_reward(tmp: str, k: float, goal: float):
    synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(goal,), resistances=(k,), trials=10))
    demos, _ = preprocess(f"{tmp}/raw", PreprocessParams())
    env = make_env("arm", resistance=k, goal=goal)
    random = sample_random(env, 3000, np.random.default_rng(1))
    fit = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20),
                  np.random.default_rng(2))
    return env, fit.reward


def _per_call(fn, k: int = 2000) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(k):
        fn()
    return (time.perf_counter() - t0) / k * 1e6


def rates(res, eval_episodes: int) -> tuple[float, float]:
    learn_steps = np.nansum(res.learn_steps)
    eval_steps = np.nansum(res.mean_steps) * eval_episodes + np.nansum(
        np.where(np.isfinite(res.zero_return), -res.zero_return, 0))  # zero-state episodes
    return learn_steps / res.learn_time_s, eval_steps / res.eval_time_s


def alternating(cases: dict[str, dict[str, Callable[[], object]]], repeats: int,
                calls: int = 300) -> dict[str, dict[str, float]]:
    """Median us per call of each variant of each case, the variants timed in turn."""
    times: dict[str, dict[str, list[float]]] = {c: {v: [] for v in fns}
                                                for c, fns in cases.items()}
    for _ in range(repeats):
        for case, fns in cases.items():
            for variant, fn in fns.items():
                fn()
                t0 = time.perf_counter()
                for _ in range(calls):
                    fn()
                times[case][variant].append((time.perf_counter() - t0) / calls * 1e6)
    return {c: {v: float(np.median(t)) for v, t in vs.items()} for c, vs in times.items()}


def kernel_cases(env, reward) -> dict[str, dict[str, Callable[[], object]]]:
    """Each compiled loop on the shapes of the run (20 learners, evaluation batches of 200
    states), against the numpy version it replaced and the best numpy version found."""
    from armrl.envs.core import advance

    rng = np.random.default_rng(0)
    basis = TileBasis(env.observation_space.low, env.observation_space.high, TILES["bins"],
                      TILES["tilings"])
    agents = [CopdacQ(basis, LEARNERS, env.action_space.low, env.action_space.high,
                      gamma=0.99, alpha_theta=0.003, alpha_w=0.1, alpha_v=0.5)
              for _ in range(2)]
    table = rng.uniform(-0.1, 0.1, (LEARNERS * basis.n_features, 1))
    cases = {}
    for n in (LEARNERS, LEARNERS * EVAL_EPISODES):
        s, a = env.observation_space.sample(rng, n), env.action_space.sample(rng, n)
        offset = np.repeat(np.arange(LEARNERS), n // LEARNERS) * basis.n_features

        def take_sum(s=s, offset=offset):  # binary features: no weights to multiply
            return table.take(offset[:, None] + ref.tile_active(basis, s)[0], axis=0).sum(1)

        cases[f"tile index, {n} states"] = {
            "numpy": lambda s=s: ref.tile_active(basis, s), "compiled": lambda s=s: basis.active(s)}
        cases[f"linear_values on tiles, {n} states"] = {
            "numpy": lambda s=s, o=offset: ref.sparse_values(table, o, *ref.tile_active(basis, s)),
            "best numpy": take_sum,
            "compiled": lambda s=s, o=offset: linear_values(basis, table, s, o)}
        cases[f"arm dynamics, {n} rows"] = {"numpy": lambda s=s, a=a: ref.arm_dynamics(env, s, a),
                                            "compiled": lambda s=s, a=a: env.dynamics(s, a)}
        cases[f"arm outcome, {n} rows"] = {"numpy": lambda s=s: ref.arm_outcome(env, s),
                                           "compiled": lambda s=s, a=a: env.outcome(s, a, s)}
    s, a = env.observation_space.sample(rng, LEARNERS), env.action_space.sample(rng, LEARNERS)
    cases[f"reward query, {LEARNERS} rows"] = {  # column_stack, check_X, walk, einsum
        "numpy": lambda s=s, a=a: numpy_predict(reward.tree, np.column_stack([s, a])),
        "compiled": lambda s=s, a=a: reward.reward(s, a)}
    elapsed, done = np.zeros(LEARNERS, dtype=np.int64), np.zeros(LEARNERS, dtype=bool)
    terminated = rng.random(LEARNERS) < 0.1
    cases[f"step bookkeeping, {LEARNERS} rows"] = {
        "numpy": lambda: ref.step_bookkeeping(elapsed, terminated, env.max_episode_steps, done),
        "compiled": lambda: advance(elapsed, terminated, env.max_episode_steps, done,
                                     np.empty(LEARNERS, dtype=bool))}
    s, s2 = (env.observation_space.sample(rng, LEARNERS) for _ in range(2))
    cells, cells2 = basis.active(s), basis.active(s2)
    step = (env.action_space.sample(rng, LEARNERS), -np.ones(LEARNERS), cells2,
            np.zeros(LEARNERS, bool), np.ones(LEARNERS, bool))
    cases[f"COPDAC-Q update, {LEARNERS} learners"] = {
        "numpy": lambda: ref.update_sparse(agents[0], cells, *step),
        "compiled": lambda: agents[1].update(cells, *step)}
    return cases


def steps_per_s(batch, rng: np.random.Generator, steps: int) -> float:
    """Steps/s of ``batch`` under uniform random actions, a copy reset when it ends."""
    batch.reset(seed=0)
    actions = batch.env.sample_actions(rng, batch.n * steps).reshape(steps, batch.n, -1)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = batch.step(a)
        if (terminated | truncated).any():
            batch.reset(mask=terminated | truncated)
    return steps * batch.n / (time.perf_counter() - t0)


class Clock:
    """Seconds spent in ``step`` and ``reset`` of each batch of :data:`LEARNERS` copies,
    and their steps; the learning batch is the one that stepped most (``learn`` also
    probes the task's box with random episodes, and evaluates in wider batches)."""

    def __init__(self) -> None:
        self.seconds: dict[int, float] = {}
        self.steps: dict[int, int] = {}

    def watch(self, batch):
        if batch.n == LEARNERS:
            key = len(self.steps)
            self.seconds[key], self.steps[key] = 0.0, 0
            for name in ("step", "reset"):
                setattr(batch, name, self._timed(getattr(batch, name), key, name == "step"))
        return batch

    def _timed(self, fn, key: int, counts: bool):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            self.seconds[key] += time.perf_counter() - t0
            self.steps[key] += counts
            return out
        return timed

    def learning(self) -> tuple[float, int]:
        """The learning batch's seconds and steps."""
        key = max(self.steps, key=self.steps.__getitem__)
        return self.seconds[key], self.steps[key]


def mujoco_part(tasks: list[str], cycles: int, repeats: int) -> None:
    """The MuJoCo section of the module docstring."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        print("MuJoCo tasks skipped: mujoco is not installed (pip install 'armrl[mujoco]')")
        return
    from armrl.envs.gym_adapter import GymnasiumEnv, LoopVectorEnv

    print(f"\nGymnasium's MuJoCo tasks: env steps/s, random actions, medians of {repeats} "
          f"alternating repeats")
    print(f"{'task':22s} {'one env':>9s} {'loop of 20':>11s} {'batch of 20':>12s} {'ratio':>6s}")
    ones = {}
    for task in tasks:
        env = make_env(f"gym:{task}")
        variants = {"one": lambda e=env: LoopVectorEnv(e, 1, np.random.default_rng(0)),
                    "loop": lambda e=env: LoopVectorEnv(e, LEARNERS, np.random.default_rng(0)),
                    "batch": lambda e=env: e.vector(LEARNERS, np.random.default_rng(0))}
        got = {k: [] for k in variants}
        for _ in range(repeats):
            for k, make in variants.items():
                got[k].append(steps_per_s(make(), np.random.default_rng(1),
                                          4000 if k == "one" else 300))
        one, loop, batch = (float(np.median(got[k])) for k in variants)
        ones[task] = one
        print(f"{task:22s} {one:9,.0f} {loop:11,.0f} {batch:12,.0f} {batch / one:5.2f}x  "
              f"(>= 3x {'met' if batch >= 3 * one else 'NOT met'})")

    print(f"\n{LEARNERS} learners x {cycles} cycles on the defaults, true reward: time per "
          f"lockstep step of the learning episodes, and their env steps/s against one env's")
    for task in tasks:
        clock = Clock()

        class Timed(GymnasiumEnv):
            def vector(self, n, rng=None, clock=clock):
                return clock.watch(super().vector(n, rng))

        env = Timed(task)
        learn(make_env(f"gym:{task}"), LearnParams(learners=LEARNERS, cycles=1, eval_episodes=1,
                                                   final_episodes=1),
              np.random.default_rng(0))  # compile / load the compiled loops first
        res = learn(env, LearnParams(learners=LEARNERS, cycles=cycles),
                    np.random.default_rng(0))
        seconds, steps = clock.learning()
        env_us, own_us = seconds / steps * 1e6, (res.learn_time_s - seconds) / steps * 1e6
        print(f"{task:22s} {steps:6d} lockstep steps: environment {env_us:7.1f} us, "
              f"learner {own_us:7.1f} us ({res.settings['basis']} basis); learner <= "
              f"environment {'met' if own_us <= env_us else 'NOT met'}; wall "
              f"{res.learn_time_s + res.eval_time_s:.1f} s (learning {res.learn_time_s:.1f} s)")
        rate = steps * LEARNERS / seconds
        print(f"{'':22s} learning batch {rate:,.0f} env steps/s = {rate / ones[task]:.2f}x one "
              f"env (>= 3x {'met' if rate >= 3 * ones[task] else 'NOT met'})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parts", nargs="+", choices=("arm", "mujoco"),
                        default=["arm", "mujoco"])
    parser.add_argument("--mujoco-tasks", nargs="+",
                        default=["InvertedPendulum-v5", "Reacher-v5", "HalfCheetah-v5"])
    args = parser.parse_args()
    if "arm" in args.parts:
        arm_part(args.cycles, args.repeats)
    if "mujoco" in args.parts:
        mujoco_part(args.mujoco_tasks, args.cycles, args.repeats)


def arm_part(cycles: int, repeats: int) -> None:
    """The arm's learners and compiled loops (the module docstring's first paragraph)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env, reward = ct_csirl_reward(tmp, 3.0, 0.1017)
    tree = reward.tree
    print(f"CT-CSIRL reward tree: depth {tree.max_depth}, {tree.n_leaves} leaves")
    s = env.observation_space.sample(np.random.default_rng(0), LEARNERS)
    a = env.action_space.sample(np.random.default_rng(0), LEARNERS)
    X = np.column_stack([s, a])
    t_query = _per_call(lambda: reward.reward(s, a))
    t_walk = _per_call(lambda: tree.route(X))
    t_numpy = _per_call(lambda: numpy_walk(tree, X))
    print(f"one reward query of 20 rows: {t_query:.1f} us; its tree walk {t_walk:.1f} us "
          f"(compiled) vs {t_numpy:.1f} us (numpy reference walk): x{t_numpy / t_walk:.1f}")

    print(f"\ncompiled loops against numpy (us per call, medians of {repeats} alternating"
          f" repeats; ratio against the best numpy)")
    for case, t in alternating(kernel_cases(env, reward), repeats).items():
        best = min(v for k, v in t.items() if k != "compiled")
        numpy = "  ".join(f"{k} {v:7.1f}" for k, v in t.items() if k != "compiled")
        print(f"  {case:36s} {numpy:34s} compiled {t['compiled']:6.1f}  "
              f"x{best / t['compiled']:4.1f}")

    # the reference: the numpy loops (an arm without its compiled step keeps the learners
    # and their evaluation out of armrl.rl.fused), what every step cost before
    numpy_arm = NumpyLoopArm(**env.params)
    runs = {("tiles", "CT-CSIRL"): (env, TILES, reward),
            ("tabular", "CT-CSIRL"): (env, TABULAR, reward),
            ("tiles", "true"): (env, TILES, None),
            ("tiles", "CT, numpy loop"): (numpy_arm, TILES, reward)}
    for task, basis, fn in runs.values():  # compile / load every compiled loop first
        learn(task, LearnParams(learners=LEARNERS, cycles=1, eval_episodes=1, final_episodes=1,
                                **basis), np.random.default_rng(0), reward=fn)
    got: dict[tuple[str, str], list[tuple[float, ...]]] = {k: [] for k in runs}
    for _ in range(repeats):
        for key, (task, basis, fn) in runs.items():
            params = LearnParams(learners=LEARNERS, cycles=cycles,
                                 eval_episodes=EVAL_EPISODES, **basis)
            t0 = time.perf_counter()
            res = learn(task, params, np.random.default_rng(0), reward=fn)
            wall = time.perf_counter() - t0
            got[key].append((*rates(res, EVAL_EPISODES), res.learn_time_s, res.eval_time_s,
                             wall))
    med = {k: np.median(np.array(v), axis=0) for k, v in got.items()}
    print(f"\n{LEARNERS} learners x {cycles} cycles x {EVAL_EPISODES} evaluation episodes, "
          f"arm k=3.0 g=0.1017; medians of {repeats} alternating runs")
    print(f"{'basis':8s} {'reward':15s} {'learn steps/s':>14s} {'learn':>7s} "
          f"{'eval steps/s':>14s} {'eval':>7s} {'wall':>7s}")
    for (basis, rew), (lrate, erate, lt, et, wall) in med.items():
        print(f"{basis:8s} {rew:15s} {lrate:14,.0f} {lt:6.2f}s {erate:14,.0f} {et:6.2f}s "
              f"{wall:6.1f}s")
    tiles, tabular = med[("tiles", "CT-CSIRL")], med[("tabular", "CT-CSIRL")]
    loop = med[("tiles", "CT, numpy loop")]
    print(f"tiles / tabular on the CT-CSIRL reward: learning x{tiles[0] / tabular[0]:.2f}, "
          f"evaluation x{tiles[1] / tabular[1]:.2f}")
    print(f"compiled episodes / numpy loop, tiles on the CT-CSIRL reward: learning "
          f"x{tiles[0] / loop[0]:.2f}, evaluation x{tiles[1] / loop[1]:.2f}, "
          f"wall x{loop[4] / tiles[4]:.2f}")
    print(f"tiles, CT-CSIRL reward: >= {TARGET_LEARN:,} learning steps/s "
          f"{'met' if tiles[0] >= TARGET_LEARN else 'NOT met'}; >= {TARGET_EVAL:,} evaluation "
          f"steps/s {'met' if tiles[1] >= TARGET_EVAL else 'NOT met'}")


if __name__ == "__main__":
    main()
