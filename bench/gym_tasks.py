"""External benchmarks (issue 14 item 4): Gymnasium's tasks and Minari's format.

Run by hand, not in CI:

    python bench/gym_tasks.py [--tasks pendulum gym:Pendulum-v1 gym:MountainCarContinuous-v0]
                              [--sets 3] [--first-set 0] [--n 20000] [--ensemble 50]
                              [--ernst-iterations 50] [--ernst-trees 50] [--no-fqi]
                              [--learn-cycles 100] [--irl] [--io-steps 1000000]

Per task and sample set k (``--n`` uniform-random transitions from the task's sampling
starts, episodes of 10 steps, seed k): FQI with one tree and with ``--ensemble``
averaged extra-trees (pi_tree, armrl's defaults otherwise), and Ernst et al. (2005)'s
FQI (scikit-learn ExtraTreesRegressor, ``--ernst-trees`` trees, 11 actions; bench/table5.py)
on the same samples and true reward; each policy's mean return over 100 evaluation
episodes.  The two forests have the same size by default (50, Ernst's): on Pendulum the
tree count, not the backups or the action search, is what separated them when the
ensemble had 10 trees (bench/fqi_pendulum.py, docs/fqi.md).
Printed beside them: a random policy, the scripted expert (Pendulum: energy pumping,
then a PD hold near upright, on (theta, thetadot)), the DPG learner on the true reward
(20 learners, the domain's defaults, its champion), and with ``--irl`` the whole Alg. 3.1
path: the expert's demonstrations -> CT-CSIRL -> DPG on the learned reward, once with
the thesis's Q of the score (its probability, eq. 4.6) and once with the leaf's
floored Gaussian log density (``IRLParams.score_q``, docs/irl.md), each with the
reward models ``--irl-reward-models`` names (the reward tree, the thesis's, by default;
``score``: the score's agreement, ``IRLParams.reward_model``).  Every number is a
mean +- std over the sets.

``--io-steps``: ``armrl export`` and ``armrl import`` (in process) of that many pendulum
steps in 200-step episodes, beside a bare pyarrow read of the same episode files.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from armrl.envs import make_env
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.learn import learn
from armrl.rl.params import FQIParams, LearnParams
from armrl.rl.rollout import rollout_policy, sample_random
from table5 import RandomPolicy, ernst_fqi, score

EPISODES = 100


class SwingUp:
    """A scripted Pendulum expert: pump energy toward the upright's, then hold with PD.

    Energy per unit mass of Gymnasium's rod (inertia l^2 / 3, the centre at l / 2):
    E = thetadot^2 / 6 + g / 2 (cos theta - 1), zero upright at rest."""

    def __init__(self, env, k_energy: float = 2.0, kp: float = 10.0, kd: float = 2.0,
                 near: float = 0.6) -> None:
        self.env, self.k, self.kp, self.kd, self.near = env, k_energy, kp, kd, near
        self.g = float(env.params.get("g", 10.0))

    def angles(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float)
        if s.shape[1] == 3:  # gym:Pendulum-v1 observes (cos, sin, thetadot)
            return np.arctan2(s[:, 1], s[:, 0]), s[:, 2]
        return s[:, 0], s[:, 1]

    def act(self, s: np.ndarray) -> np.ndarray:
        theta, w = self.angles(s)
        energy = w ** 2 / 6 + self.g / 2 * (np.cos(theta) - 1)
        pump = self.k * -energy * np.where(w >= 0, 1.0, -1.0)
        hold = -(self.kp * theta + self.kd * w)
        return np.clip(np.where(np.abs(theta) < self.near, hold, pump), -2, 2)[:, None]


class Accelerate:
    """A scripted MountainCarContinuous expert: push in the direction of motion."""

    def act(self, s: np.ndarray) -> np.ndarray:
        return np.where(np.asarray(s)[:, 1] >= 0, 1.0, -1.0)[:, None]


def expert_of(env):
    return Accelerate() if "MountainCar" in env.name else SwingUp(env)


def fqi_policies(env, samples, r, ensemble: int, ernst_iterations: int, ernst_trees: int,
                 seed: int) -> dict:
    out = {}
    for label, params in (("FQI one tree", FQIParams(n_jobs=1)),  # one core each
                          (f"FQI ensemble {ensemble}", FQIParams(ensemble=ensemble, n_jobs=1))):
        t0 = time.perf_counter()
        res = fitted_q_iteration(samples, env, params, np.random.default_rng(seed), reward=r)
        out[label] = (res.pi_tree, time.perf_counter() - t0)
    if ernst_iterations:
        t0 = time.perf_counter()
        pol = ernst_fqi(samples, r, env.gamma, ernst_iterations, float(env.action_space.low[0]),
                        float(env.action_space.high[0]), seed, n_trees=ernst_trees)
        out[f"Ernst FQI, {ernst_trees} trees, 11 actions"] = (pol, time.perf_counter() - t0)
    return out


def learner(env, cycles: int, seed: int, reward=None) -> float:
    res = learn(env, LearnParams(learners=20, cycles=cycles, eval_episodes=10),
                np.random.default_rng([seed, 3]), reward=reward)
    return score(env, res.best_policy(), EPISODES, seed + 7)


def irl_path(env, cycles: int, seed: int, score_q: str | None = None,
             reward_model: str | None = None) -> float:
    """Alg. 3.1: the expert's demonstrations -> CT-CSIRL -> DPG on the learned reward."""
    from armrl.irl import IRLParams, fit_irl

    rng = np.random.default_rng([seed, 4])
    demos = rollout_policy(env, expert_of(env), 3000, rng)
    random = sample_random(env, 3000, rng)
    reward = fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20,
                                                   score_q=score_q, reward_model=reward_model),
                     rng).reward
    return learner(env, cycles, seed, reward=reward.reward)


def run_task(name: str, args) -> None:
    env = make_env(name)
    rows: dict[str, list[float]] = {}
    times: dict[str, list[float]] = {}
    for k in range(args.first_set, args.first_set + args.sets):
        samples = sample_random(env, args.n, np.random.default_rng(k))
        r = env.outcome(samples.s, samples.a, samples.s2)[0]
        fqi = fqi_policies(env, samples, r, args.ensemble, args.ernst_iterations,
                           args.ernst_trees, k) if args.fqi else {}
        for label, (policy, wall) in fqi.items():
            rows.setdefault(label, []).append(score(env, policy, EPISODES, 100 + k))
            times.setdefault(label, []).append(wall)
        rows.setdefault("random", []).append(
            score(env, RandomPolicy(env, np.random.default_rng(k)), EPISODES, 100 + k))
        rows.setdefault("scripted expert", []).append(
            score(env, expert_of(env), EPISODES, 100 + k))
        if args.learn_cycles:
            rows.setdefault(f"DPG, true reward ({args.learn_cycles} cycles)", []).append(
                learner(env, args.learn_cycles, k))
        if args.irl:  # both Qs of the score (docs/irl.md, "The score's Q")
            for model, score_q in itertools.product(args.irl_reward_models,
                                                    ("probability", "density")):
                rows.setdefault(f"expert -> CT-CSIRL ({score_q} Q, {model}) -> DPG",
                                []).append(irl_path(env, args.learn_cycles or 100, k,
                                                    score_q, model))
        print(f"  {name} set {k}: " + ", ".join(f"{label} {v[-1]:.1f}"
                                                for label, v in rows.items()),
              file=sys.stderr, flush=True)
    print(f"\n{name}: {args.sets} sets of {args.n} random transitions; mean return over "
          f"{EPISODES} episodes, mean +- std over sets")
    for label, values in rows.items():
        wall = f"  {np.mean(times[label]):6.1f} s" if label in times else ""
        print(f"  {label:34s} {np.mean(values):9.1f} +- {np.std(values):6.1f}{wall}")


def io_times(steps: int) -> None:
    """Export and import of ``steps`` pendulum steps, beside a bare pyarrow read."""
    import pyarrow as pa

    from armrl.io.minari_format import find_dataset, read_minari, write_minari
    from armrl.io.transitions import read_transitions, write_transitions
    from armrl.stages.dataset_export import ExportParams, spaces_of

    env = make_env("pendulum")
    tr = sample_random(env, steps, np.random.default_rng(0), episode_steps=200)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.parquet"
        write_transitions(path, tr)
        t0 = time.perf_counter()
        tr = read_transitions(path)
        write_minari(tr, "armrl/io-v0", Path(tmp), ExportParams().format, spaces_of(tr)[:2],
                     None, str(path))
        t_export = time.perf_counter() - t0
        t0 = time.perf_counter()
        back = read_minari(find_dataset(Path(tmp) / "armrl" / "io-v0"), "io")
        write_transitions(Path(tmp) / "back.parquet", back)
        t_import = time.perf_counter() - t0
        same = (Path(tmp) / "back.parquet").read_bytes() == path.read_bytes()
        t0 = time.perf_counter()
        files = sorted((Path(tmp) / "armrl" / "io-v0" / "data").glob("*/*.arrow"))
        rows = sum(pa.ipc.open_file(pa.memory_map(str(f))).read_all().num_rows for f in files)
        t_bare = time.perf_counter() - t0
    print(f"\nMinari I/O, {steps} steps in {tr.n_episodes} episodes (Arrow): export "
          f"{t_export:.1f} s (Parquet read included), import {t_import:.1f} s (Parquet write "
          f"included); a bare pyarrow read of the {len(files)} episode files ({rows} rows) "
          f"{t_bare:.1f} s; round trip byte-identical: {same}")


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="*", default=["pendulum", "gym:Pendulum-v1",
                                                       "gym:MountainCarContinuous-v0"])
    parser.add_argument("--sets", type=int, default=3)
    parser.add_argument("--first-set", type=int, default=0,
                        help="seed of the first sample set (a long run split into shorter ones)")
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--ensemble", type=int, default=50)
    parser.add_argument("--ernst-iterations", type=int, default=50)
    parser.add_argument("--ernst-trees", type=int, default=50)
    parser.add_argument("--no-fqi", dest="fqi", action="store_false",
                        help="skip the FQI rows (the learner and IRL rows only)")
    parser.add_argument("--learn-cycles", type=int, default=100)
    parser.add_argument("--irl", action="store_true")
    parser.add_argument("--irl-reward-models", nargs="+", default=["tree"],
                        choices=["tree", "score"],
                        help="CT-CSIRL's reward (IRLParams.reward_model): its reward tree "
                             "(the thesis's) and / or the score's agreement")
    parser.add_argument("--io-steps", type=int, default=0)
    args = parser.parse_args()
    if args.io_steps:
        io_times(args.io_steps)
    for name in args.tasks:
        run_task(name, args)


if __name__ == "__main__":
    main()
