"""Tables 5.1 and 5.2 (thesis §5.3): continuous FQI on the arm and on cart-pole.

Per row (the thesis's environment, s_r, s_e, N_init, N_FQI): one DPG expert
trained on the true reward (the Ch. 4 protocol: ``learn`` then its champion
policy), then ``--sets`` independent sample sets, each of s_r random
transitions (uniform random actions, uniform random starts, 10-step
episodes) and s_e expert transitions (whole episodes of the expert).  On
every set, on the same samples:

* ``armrl.rl.fqi`` with one tree (the thesis) -> pi_tree, pi_linear;
* ``armrl.rl.fqi`` with ``ensemble=50`` -> pi_tree, pi_linear;
* Ernst et al. (2005) FQI: scikit-learn's ``ExtraTreesRegressor`` (50 trees,
  ``min_samples_split=2``) on (s, a), the max over 11 evenly spaced actions,
  N_init + N_FQI + 1 iterations (as many backups as ours), greedy policy
  over the same 11 actions;
* pi_random: uniform random actions.

pi_linear is Alg. 6.5 onto the domain's default learner basis (tile coding,
docs/learner.md); the same pi_tree linearised onto the thesis's one-hot grid
(the thesis's pi_tabular) is printed beside it.  The experts learn on the
one-hot grid (the thesis's Ch. 4 expert), so the samples are those of the
thesis's protocol.  Every policy is scored on ``--episodes`` (100) evaluation episodes on the
true reward; a cell is the mean over the sets, with the standard deviation
and the range.  Rewards: the true reward (``--reward true``, the default) or,
for the arm rows, a CT-CSIRL reward learnt from 10 synthetic demonstrations
and 3000 random transitions per row (``--reward ct-csirl``; evaluation still
on the true reward).  Speed: the FQI times of Table 5.1 row 0, as a ratio to
Ernst's FQI on the same samples in the same run (medians over the sets).

scikit-learn is a reference here, not a dependency of armrl.

    python bench/table5.py [--sets 5] [--episodes 100] [--jobs 2] [--rows all]
                           [--reward true|ct-csirl] [--seed 0] [--no-ernst] [--hist]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time

import numpy as np
from joblib import Parallel, delayed
from sklearn.ensemble import ExtraTreesRegressor

from armrl.envs import make_env
from armrl.io.transitions import concat_transitions
from armrl.pipeline.workers import stop_workers_on_signals
from armrl.rl.basis import make_basis
from armrl.rl.fqi import fitted_q_iteration
from armrl.rl.learn import learn
from armrl.rl.params import FQIParams, LearnParams
from armrl.rl.policies import LinearPolicy, linearize_policy
from armrl.rl.rollout import checked_act, evaluate, rollout_policy, sample_random

# name: (domain, env params, s_r, s_e, N_init, N_FQI, thesis (pi_tree, pi_tabular, pi_random))
ROWS = {
    "arm0": ("arm", {"resistance": 0.5, "goal": 0.1081}, 10000, 5000, 100, 5,
             (-137.1, -495.0, -394.9)),
    "arm1": ("arm", {"resistance": 1.5, "goal": 0.1017}, 5000, 5000, 50, 20,
             (-430.9, -418.2, -486.0)),
    "arm2": ("arm", {"resistance": 3.0, "goal": 0.0726}, 5000, 5000, 50, 20,
             (-306.3, -267.8, -493.4)),
    "cp0.1": ("cartpole", {"pole_mass": 0.1}, 2000, 1000, 20, 5, (180.046, 200.0, 26.238)),
    "cp1.0": ("cartpole", {"pole_mass": 1.0}, 2000, 1000, 20, 5, (61.374, 183.754, 26.608)),
    "cp2.0": ("cartpole", {"pole_mass": 2.0}, 2000, 1000, 20, 5, (137.334, 187.736, 26.524)),
}
EXPERT_CYCLES = {"arm": 500, "cartpole": 100}
ENSEMBLE = 50


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


class ErnstPolicy:
    """Greedy policy of an Ernst FQI model over a fixed set of discrete actions."""

    def __init__(self, model: ExtraTreesRegressor, actions: np.ndarray) -> None:
        self.model, self.actions = model, actions

    def act(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        q = self.model.predict(_with_actions(s, self.actions)).reshape(len(s), -1)
        return self.actions[np.argmax(q, axis=1)][:, None]


def _with_actions(s: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Rows (s_i, a_j) for every state i and action j, state-major."""
    return np.column_stack([np.repeat(s, len(actions), axis=0), np.tile(actions, len(s))])


def ernst_fqi(samples, r: np.ndarray, gamma: float, iterations: int, low: float, high: float,
              seed: int, n_actions: int = 11, n_trees: int = 50, n_jobs: int = 1) -> ErnstPolicy:
    """Ernst et al. (2005) FQI with extremely randomised trees (``n_trees``, their 50) and
    ``n_actions`` discretised actions; scikit-learn's ``n_jobs`` for fit and predict."""
    actions = np.linspace(low, high, n_actions)
    X, X2 = np.column_stack([samples.s, samples.a]), _with_actions(samples.s2, actions)
    not_end = ~samples.terminated
    q2 = np.zeros(len(r))
    for k in range(iterations):
        y = r + gamma * np.where(not_end, q2, 0.0)
        model = ExtraTreesRegressor(n_estimators=n_trees, min_samples_split=2,
                                    random_state=seed + k, n_jobs=n_jobs).fit(X, y)
        q2 = model.predict(X2).reshape(len(r), n_actions).max(axis=1)
    return ErnstPolicy(model, actions)


class RandomPolicy:
    """Uniform random actions (pi_random)."""

    def __init__(self, env, rng: np.random.Generator) -> None:
        self.env, self.rng = env, rng

    def act(self, s: np.ndarray) -> np.ndarray:
        return self.env.sample_actions(self.rng, len(s))


def make_row_env(name: str):
    domain, params, *_ = ROWS[name]
    return make_env(domain, **params)


def train_expert(name: str, seed: int):
    """The Ch. 4 best policy: DPG on the true reward, its champion."""
    env = make_row_env(name)
    t0 = time.perf_counter()
    res = learn(env, LearnParams(learners=20, cycles=EXPERT_CYCLES[env.name], eval_episodes=10,
                                 basis="tabular"),
                np.random.default_rng([seed, 1, list(ROWS).index(name)]))
    log(f"{name}: expert {res.champion['mean_return']:.1f} "
        f"({time.perf_counter() - t0:.0f} s)")
    return res.best_policy(), res.champion["mean_return"]


def ct_csirl_reward(name: str, seed: int):
    """A CT-CSIRL reward (Ch. 4) from 10 synthetic demonstrations and 3000 random steps."""
    from armrl.haptics.demonstrations import PreprocessParams, preprocess
    from armrl.irl import IRLParams, fit_irl
    from armrl.stages.synth_logs import SynthLogsParams, synth_logs

    _, params, *_ = ROWS[name]
    env = make_row_env(name)
    rngs = [np.random.default_rng(s) for s in
            np.random.SeedSequence([seed, 2, list(ROWS).index(name)]).spawn(2)]
    with tempfile.TemporaryDirectory() as tmp:
        synth_logs(f"{tmp}/raw", SynthLogsParams(goals=(params["goal"],),
                                                 resistances=(params["resistance"],),
                                                 trials=10), seed)
        demos, _ = preprocess(f"{tmp}/raw", PreprocessParams())
    random = sample_random(env, 3000, rngs[0])
    return fit_irl(demos, random, env, IRLParams(algorithm="ct-csirl", max_depth=20),
                   rngs[1]).reward


def score(env, policy, episodes: int, seed: int) -> float:
    ev = evaluate(env, checked_act(env, policy), episodes, np.random.default_rng(seed))
    return float(ev.returns.mean())


def one_set(name: str, k: int, expert, reward, episodes: int, seed: int,
            ensemble: bool, ernst: bool = True, hist: bool = False) -> dict:
    """FQI (one tree, ensemble; with ``hist`` also one tree with histogram split search),
    Ernst's FQI and pi_random on sample set ``k`` of a row."""
    _, _, s_r, s_e, n_init, n_fqi, _ = ROWS[name]
    env = make_row_env(name)
    seeds = np.random.SeedSequence([seed, 3, list(ROWS).index(name), k]).generate_state(8)
    rng = np.random.default_rng(seeds[0])
    samples = concat_transitions([sample_random(env, s_r, rng),
                                  rollout_policy(env, expert, s_e, rng)], ["random", "expert"])
    r = (env.outcome(samples.s, samples.a, samples.s2)[0] if reward is None
         else reward.reward(samples.s, samples.a))
    out = {"row": name, "set": k, "terminal": int(samples.terminated.sum())}
    variants = [("single", 1, None)] + ([("hist", 1, "hist")] if hist else []) + (
        [("ensemble", ENSEMBLE, None)] if ensemble else [])
    for label, size, search in variants:
        t0 = time.perf_counter()
        res = fitted_q_iteration(samples, env, FQIParams(n_init=n_init, n_fqi=n_fqi,
                                                         ensemble=size, split_search=search,
                                                         n_jobs=1),
                                 np.random.default_rng(seeds[1]), reward=r)
        out[f"{label}_time"] = time.perf_counter() - t0
        out[f"{label}_iterations"] = len(res.log["phase"])
        out[f"{label}_tree"] = score(env, res.pi_tree, episodes, seeds[2])
        out[f"{label}_linear"] = score(env, res.pi_linear, episodes, seeds[2])
        out[f"{label}_tabular"] = score(env, thesis_linear(env, samples, res.pi_tree),
                                        episodes, seeds[2])
    if ernst:
        t0 = time.perf_counter()
        model = ernst_fqi(samples, r, env.gamma, n_init + n_fqi + 1, env.action_space.low[0],
                          env.action_space.high[0], int(seeds[3] % 2**31))
        out["ernst_time"] = time.perf_counter() - t0
        out["ernst_iterations"] = n_init + n_fqi + 1
        out["ernst"] = score(env, model, episodes, seeds[2])
    out["random"] = score(env, RandomPolicy(env, np.random.default_rng(seeds[4])), episodes,
                          seeds[2])
    log(f"{name} set {k}: " + ", ".join(f"{key} {v:.1f}" for key, v in out.items()
                                         if isinstance(v, float)))
    return out


def thesis_linear(env, samples, pi_tree) -> LinearPolicy:
    """pi_tree linearised (Alg. 6.5) onto the thesis's one-hot grid: its pi_tabular."""
    states = np.concatenate([samples.s, samples.s2])
    basis = make_basis(FQIParams(basis="tabular").linear_settings(env, states, "samples"))
    return LinearPolicy(basis, linearize_policy(basis, states, pi_tree.act(states)))


def cell(values) -> str:
    v = np.asarray(values, dtype=float)
    return f"{v.mean():7.1f} ±{v.std():5.1f} [{v.min():6.1f}, {v.max():6.1f}]"


def print_tables(rows: dict[str, list[dict]], experts: dict, ensemble: bool,
                 reward: str) -> dict:
    """Print both tables; return the targets' verdicts."""
    verdicts = {}
    head = f"{'':24s}{'mean ±sd [min, max] over sets':>34s}"
    for title, domain in (("Table 5.1: arm", "arm"), ("Table 5.2: cart-pole", "cartpole")):
        names = [n for n in rows if ROWS[n][0] == domain]
        if not names:
            continue
        n_sets = len(rows[names[0]])
        print(f"\n{title}  ({n_sets} sample sets x {EPISODES} evaluation episodes, "
              f"reward for FQI: {reward if domain == 'arm' else 'true'}; evaluation: true "
              "reward)")
        for name in names:
            _, params, s_r, s_e, n_init, n_fqi, thesis = ROWS[name]
            sets = rows[name]
            print(f"\nrow {name}: {params}  s_r {s_r}  s_e {s_e}  N_init {n_init}  "
                  f"N_FQI {n_fqi}  (expert {experts[name]:.1f}; terminal transitions "
                  f"{np.mean([s['terminal'] for s in sets]):.0f} per set)")
            print(head)
            lines = [("thesis pi_tree / pi_tabular / pi_random",
                      f"{thesis[0]:.1f} / {thesis[1]:.1f} / {thesis[2]:.1f}"),
                     ("pi_random", cell([s["random"] for s in sets])),
                     ("one tree   pi_tree", cell([s["single_tree"] for s in sets])),
                     ("one tree   pi_linear", cell([s["single_linear"] for s in sets])),
                     ("one tree   pi_tabular (thesis basis)",
                      cell([s["single_tabular"] for s in sets]))]
            if "hist_tree" in sets[0]:
                lines += [(f"one tree, hist  pi_{w}", cell([s[f"hist_{w}"] for s in sets]))
                          for w in ("tree", "linear", "tabular")]
            ens_sets = [s for s in sets if "ensemble_tree" in s]
            if ensemble:
                lines += [(f"ensemble {ENSEMBLE} pi_{w} ({len(ens_sets)} sets)",
                           cell([s[f"ensemble_{w}"] for s in ens_sets]) if ens_sets else "not run")
                          for w in ("tree", "linear", "tabular")]
            if "ernst" in sets[0]:
                lines.append(("Ernst ExtraTrees(50), 11 actions",
                              cell([s["ernst"] for s in sets])))
            if ensemble and ens_sets and len(ens_sets) < len(sets) and "ernst" in sets[0]:
                lines.append((f"Ernst on the ensemble's {len(ens_sets)} sets",
                              cell([s["ernst"] for s in ens_sets])))
            for label, text in lines:
                print(f"  {label:38s} {text}")
            rnd = np.mean([s["random"] for s in sets])
            lin = np.mean([s["single_linear"] for s in sets])
            tab = np.mean([s["single_tabular"] for s in sets])
            verdicts[f"{name}: one-tree pi_linear - pi_random >= 150"] = (lin - rnd, lin - rnd
                                                                          >= 150)
            if domain == "cartpole":
                verdicts[f"{name}: one-tree pi_linear >= thesis-basis pi_tabular"] = (
                    lin - tab, lin >= tab)
            if ens_sets and domain == "arm":
                tree = np.mean([s["ensemble_tree"] for s in ens_sets])
                ens = np.mean([s["ensemble_linear"] for s in ens_sets])
                # what Alg. 6.5 loses (a pi_linear better than its pi_tree loses nothing):
                # the shortfall relative to pi_tree's return, negative where it gains
                loss = (tree - ens) / abs(tree)
                verdicts[f"{name}: ensemble pi_linear loses <= 25% of its pi_tree"] = (
                    loss, loss <= 0.25)
            if ens_sets and "ernst" in sets[0]:
                ern = np.mean([s["ernst"] for s in ens_sets])
                for which in ("tree", "linear"):
                    ens = np.mean([s[f"ensemble_{which}"] for s in ens_sets])
                    gap = abs(ens - ern) / abs(ern)
                    verdicts[f"{name}: ensemble pi_{which} within 5% of Ernst "
                             f"({len(ens_sets)} sets)"] = (gap, gap <= 0.05)
    return verdicts


def print_speed(sets: list[dict], ensemble: bool) -> dict:
    """Speed rows: Table 5.1 row 0, medians over the sample sets (ratios to Ernst's time
    on the same sets)."""
    verdicts = {}
    ernst = float(np.median([s["ernst_time"] for s in sets]))
    it = sets[0]["ernst_iterations"]
    print(f"\nSpeed, Table 5.1 row 0 (15000 transitions; medians over {len(sets)} sets, "
          "same samples, same run)")
    print(f"  {'':28s} {'total':>8s} {'per iteration':>14s} {'/ Ernst':>8s}")
    print(f"  {'Ernst ExtraTrees(50)':28s} {ernst:7.1f}s {ernst / it * 1e3:11.0f} ms {1:8.3f}")
    labels = [("single", "one tree")] + ([("ensemble", f"ensemble {ENSEMBLE}")]
                                         if ensemble else [])
    for key, label in labels:
        have = [s for s in sets if f"{key}_time" in s]
        if not have:
            continue
        t = float(np.median([s[f"{key}_time"] for s in have]))
        ref = float(np.median([s["ernst_time"] for s in have]))
        n = have[0][f"{key}_iterations"]
        label = f"{label} ({len(have)} sets)"
        print(f"  {label:28s} {t:7.1f}s {t / n * 1e3:11.0f} ms {t / ref:8.3f}")
        if key == "single":
            verdicts["row 0 one tree < 10 s"] = (t, t < 10)
        else:
            verdicts["row 0 ensemble <= Ernst / 5"] = (t / ref, t <= ref / 5)
    return verdicts


EPISODES = 100


def main() -> None:
    stop_workers_on_signals()  # a killed run leaves no worker processes
    global EPISODES
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--rows", default="all",
                        help="'all', or domains (arm, cartpole) and row names, comma-separated")
    parser.add_argument("--reward", choices=("true", "ct-csirl"), default="true")
    parser.add_argument("--no-ensemble", action="store_true")
    parser.add_argument("--ensemble-sets", type=int, default=2,
                        help="sample sets that also run the ensemble (about 6 min each on "
                        "arm row 0, 1.5 min on cart-pole)")
    parser.add_argument("--ensemble-rows", default="arm0,cp0.1,cp1.0,cp2.0",
                        help="rows that run the ensemble")
    parser.add_argument("--no-ernst", action="store_true",
                        help="skip Ernst's FQI (10-20 min per arm set) and the speed rows")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hist", action="store_true",
                        help="also one tree with histogram split search, on the same sets")
    args = parser.parse_args()
    EPISODES = args.episodes
    names = list(ROWS) if args.rows == "all" else [
        n for n in ROWS if n in args.rows.split(",") or ROWS[n][0] in args.rows.split(",")]
    unknown = set(args.rows.split(",")) - set(ROWS) - {r[0] for r in ROWS.values()} - {"all"}
    if unknown or not names:
        parser.error(f"--rows: unknown {sorted(unknown)}; give 'all', domains (arm, "
                     f"cartpole) or rows ({', '.join(ROWS)}), comma-separated")
    ensemble = not args.no_ensemble
    t0 = time.perf_counter()
    trained = Parallel(n_jobs=args.jobs)(delayed(train_expert)(n, args.seed) for n in names)
    experts = {n: e for n, e in zip(names, trained, strict=True)}
    rewards = {n: None for n in names}
    if args.reward == "ct-csirl":
        arm = [n for n in names if ROWS[n][0] == "arm"]
        for n, rw in zip(arm, Parallel(n_jobs=args.jobs)(delayed(ct_csirl_reward)(n, args.seed)
                                                         for n in arm), strict=True):
            rewards[n] = rw
    jobs = [(n, k) for n in names for k in range(args.sets)]
    jobs.sort(key=lambda j: -ROWS[j[0]][2] - ROWS[j[0]][3])  # the largest first
    results = Parallel(n_jobs=args.jobs)(
        delayed(one_set)(n, k, experts[n][0], rewards[n], args.episodes, args.seed,
                         ensemble and n in args.ensemble_rows.split(",")
                         and k < args.ensemble_sets, not args.no_ernst, args.hist)
        for n, k in jobs)
    rows = {n: sorted([r for r in results if r["row"] == n], key=lambda r: r["set"])
            for n in names}
    verdicts = print_tables(rows, {n: e[1] for n, e in experts.items()}, ensemble, args.reward)
    if "arm0" in rows and not args.no_ernst:
        verdicts.update(print_speed(rows["arm0"], ensemble))
    print("\nTargets")
    for label, (value, ok) in verdicts.items():
        print(f"  {label:52s} {value:9.3f}  {'met' if ok else 'NOT met'}")
    if args.hist:
        print_hist_speed(rows)
    print(f"\nwhole bench: {time.perf_counter() - t0:.0f} s with {args.jobs} jobs")


def print_hist_speed(rows: dict[str, list[dict]]) -> None:
    """Per row, the one-tree FQI time with histogram split search against the exact
    search's on the same sets (medians; the two ran one after the other in one worker)."""
    print("\nOne-tree FQI time, hist / exact split search (medians over the sets)")
    for name, sets in rows.items():
        hist = float(np.median([s["hist_time"] for s in sets]))
        exact = float(np.median([s["single_time"] for s in sets]))
        print(f"  {name:8s} exact {exact:7.2f} s  hist {hist:7.2f} s  ratio {hist / exact:6.3f}")


if __name__ == "__main__":
    main()
