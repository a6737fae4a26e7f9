"""Fitted Q-Iteration with continuous actions on regression trees (thesis Ch. 5, docs/design.md §9).

    Alg. 5.3  for k in 1..N_init:   Q_k(s) <- tree on (s) of  r + gamma * Q_{k-1}(s')
    Alg. 5.4  T_0 on (s, a) of r + gamma * Q_init(s');
              for k in 1..N_FQI:    T_k on (s, a) of r + gamma * Q-MAX(T_{k-1}, s')
    pi_tree(s) = argmax_a T_last(s, a)   (exact over the tree's action intervals, §5.2.1)
    pi_linear = LINEARIZE-POLICY(phi, states, pi_tree(states))   (Alg. 6.5; the thesis's
                pi_tabular when phi is its one-hot grid)

The thesis's step 5 lost its gamma; it is restored.  A terminal transition
has no bootstrap term; truncation is not termination.  ``N_FQI`` counts the
Q-MAX backups: ``N_FQI = 0`` fits one state-action tree on the sampling
policy's Q.  With ``ensemble = N > 1`` every Q is the mean of N extra-trees
(binary random splits), whose Q-MAX stays exact for one action dimension
(merged action breakpoints).  Iterations stop early once the fraction of
states whose greedy action changed and the Bellman residual are both below
their tolerances.  Defaults that differ from the thesis (binary splits, the
``"data"`` action rule) are explained in :class:`FQIParams` and docs/fqi.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armrl.envs.core import ArmrlEnv
from armrl.errors import ParameterError
from armrl.io.transitions import Transitions
from armrl.params import check_memory
from armrl.rl.basis import Basis, cell_means, make_basis, settings_of
from armrl.rl.params import FQIParams
from armrl.rl.policies import LinearPolicy, TreePolicy, greedy_action, linearize_policy
from armrl.trees import (
    Forest,
    Tree,
    TreeParams,
    fit_forest,
    fit_tree,
    max_and_argmax,
)
from armrl.trees.hist import feature_codes
from armrl.trees.params import ForestParams
from armrl.trees.threads import available_cores

CHANGED = 0.01
"""A greedy action "changed" when it moved by more than this share of the action range (a
refitted forest's best cell moves a little at every iteration)."""


def leaf_actions(tree: Tree, X: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """Mean training action of every leaf of ``tree`` (NaN where no row of ``X`` lands)."""
    return cell_means(tree.apply(X), actions, tree.node_count, empty=np.nan)


@dataclass
class FQIResult:
    """The last Q-model, both policies, the per-iteration log and the wall time (kept
    apart from the log, which is an output: docs/design.md, "Rerun identity")."""

    model: Tree | Forest
    pi_tree: TreePolicy
    pi_linear: LinearPolicy
    log: dict[str, list] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    time_s: float = 0.0


def fitted_q_iteration(samples: Transitions, env: ArmrlEnv, params: FQIParams,
                       rng: np.random.Generator, reward: np.ndarray | None = None,
                       progress=None, where: str = "the samples") -> FQIResult:
    """Continuous FQI (Alg. 5.3 then 5.4) on ``samples`` (named ``where`` in messages);
    rewards ``reward`` if given (a relabelling), else the samples' own (which must then
    be known)."""
    r = samples.r if reward is None else np.asarray(reward, dtype=float)
    jobs = params.n_jobs or available_cores()
    s, a, s2 = samples.s, samples.a, samples.s2
    states = np.concatenate([s, s2])  # Alg. 6.5: pre- and post-transition states
    cfg = params.linear_settings(env, states, where)  # before the fits: a bad box costs none
    basis = make_basis(cfg)
    # ... nor a basis pi_linear cannot fill (Alg. 6.5's weights and their solve, per action)
    check_memory(8.0 * 4 * basis.n_features * len(env.action_names),
                 f"pi_linear on {basis.n_features:,} basis features (--basis, --bins, "
                 "--tilings)")
    gamma = env.gamma if params.gamma is None else params.gamma
    not_end = ~samples.terminated  # truncation is not termination: it bootstraps
    bounds = np.column_stack([env.action_space.low, env.action_space.high])
    fit = _fitter(env, params, rng, jobs)
    start = time.perf_counter()
    log = {k: [] for k in ("phase", "iteration", "nodes", "depth", "bellman_residual",
                           "mean_q", "changed")}
    total = params.n_init + params.n_fqi + 1
    q_next = np.zeros(len(s))
    seen = np.r_[False, (s[1:] == s2[:-1]).all(axis=1)]  # s is the row before's s'
    for k in range(params.n_init):  # Alg. 5.3: the sampling policy's Q, states only
        y = r + gamma * np.where(not_end, q_next, 0.0)
        model = fit(s, y, with_actions=False)
        q_next = _predict(model, s2, jobs)
        fitted = np.empty(len(s))  # the fit at s, predicted only where not already at s'
        fitted[seen] = q_next[:-1][seen[1:]]
        fitted[~seen] = _predict(model, s[~seen], jobs)
        _record(log, "init", k, model, y, fitted, np.nan)
        if progress:
            progress(k + 1, total)
    sa = np.column_stack([s, a])
    greedy = None
    for k in range(params.n_fqi + 1):  # Alg. 5.4 (gamma restored, no terminal bootstrap)
        y = r + gamma * np.where(not_end, q_next, 0.0)
        model = fit(sa, y, with_actions=True)
        q_next, new_greedy = max_and_argmax(model, s2, bounds,  # one walk for both
                                            n_jobs=jobs)
        changed = np.nan if greedy is None else changed_share(new_greedy, greedy, bounds)
        greedy = new_greedy
        residual_target = r + gamma * np.where(not_end, q_next, 0.0)
        _record(log, "fqi", k, model, residual_target, _predict(model, sa, jobs),
                changed)
        if progress:
            progress(params.n_init + k + 1, total)
        if k > 0 and changed <= params.tol_changed and \
                log["bellman_residual"][-1] <= params.tol_residual:
            break
    seed = int(rng.integers(2**31))
    leaf_action = leaf_actions(model, sa, a) if isinstance(model, Tree) else None
    pi_tree = TreePolicy(model, bounds, params.rule, seed, leaf_action)
    theta = linearize_policy(basis, states, greedy_action(
        model, states, bounds, params.rule, np.random.default_rng(seed), leaf_action))
    box = {k: cfg[k] for k in ("basis_low", "basis_high", "box_from") if "box_from" in cfg}
    return FQIResult(model, pi_tree, LinearPolicy(basis, theta), log,
                     {"gamma": gamma, **basis_settings(basis), **box,
                      "iterations": len(log["phase"])},
                     time_s=time.perf_counter() - start)


def _predict(model, X: np.ndarray, n_jobs: int) -> np.ndarray:
    """The Q-model's predictions, a forest's rows shared by ``n_jobs`` threads."""
    return model.predict(X, n_jobs) if isinstance(model, Forest) else model.predict(X)


def basis_settings(basis: Basis) -> dict[str, Any]:
    """What a run summary records of pi_linear's basis: its kind, bins (and tilings)."""
    data = basis.to_data()
    return {"basis": data["kind"], **{k: data[k] for k in ("bins",) if k in data},
            **{name: data[name] for name in settings_of(data["kind"])}}


def changed_share(new: np.ndarray, old: np.ndarray, bounds: np.ndarray) -> float:
    """Share of rows whose action moved by more than ``CHANGED`` of the action range."""
    moved = np.abs(new - old) > CHANGED * (bounds[:, 1] - bounds[:, 0])
    return float(np.mean(np.any(moved, axis=1)))


def _fitter(env: ArmrlEnv, params: FQIParams, rng: np.random.Generator, jobs: int):
    """fit(X, y, with_actions) -> a constant-leaf Q-model (tree or forest); the trees'
    parameters are checked here, before any fit."""
    names_s, names_a = list(env.state_names), list(env.action_names)
    search = params.split_search or "exact"
    if search == "hist" and params.ensemble > 1:
        raise ParameterError(f"--split-search {search}: the ensemble's trees draw one random "
                             "threshold per feature (no split search); give --ensemble 1")
    if search == "hist" and params.split != "binary":
        raise ParameterError("--split-search hist: needs --split binary (its cuts are binary "
                             "cuts between bins)")
    if params.ensemble > 1 and params.rule == "uniform" and len(names_a) > 1:
        raise ParameterError(f"--rule uniform: an ensemble over {len(names_a)} action "
                             "dimensions chooses each dimension's midpoint (docs/design.md "
                             "§6.5); give --rule midpoint or data")
    if params.ensemble == 1:
        tree = TreeParams(criterion="sse", split=params.split, max_depth=params.max_depth,
                          min_samples_leaf=params.leaf_size, split_search=search)
    else:
        tree = TreeParams(criterion="sse", splitter="random", split="binary",
                          max_depth=params.max_depth, min_samples_leaf=params.leaf_size)

    binned: dict[bool, tuple] = {}  # the (X, codes) of each phase: its X is one array

    def fit(X: np.ndarray, y: np.ndarray, with_actions: bool):
        names = names_s + (names_a if with_actions else [])
        roles = ["state"] * len(names_s) + (["action"] * len(names_a) if with_actions else [])
        if params.ensemble == 1:
            codes = None
            if search == "hist":  # the features binned once per phase (docs/design.md §6.2)
                if binned.get(with_actions, (None,))[0] is not X:
                    binned[with_actions] = (X, feature_codes(X, tree.max_candidates))
                codes = binned[with_actions][1]
            return fit_tree(X, y, tree, roles=roles, feature_names=names, rng=rng, codes=codes)
        return fit_forest(X, y, ForestParams(n_estimators=params.ensemble, tree=tree),
                          roles=roles, feature_names=names, seed=int(rng.integers(2**31)),
                          n_jobs=jobs)
    return fit


def _record(log: dict, phase: str, k: int, model, target: np.ndarray, fitted: np.ndarray,
            changed: float) -> None:
    trees = model.trees if isinstance(model, Forest) else [model]
    log["phase"].append(phase)
    log["iteration"].append(k)
    log["nodes"].append(int(np.mean([t.node_count for t in trees])))
    log["depth"].append(int(max(t.max_depth for t in trees)))
    log["bellman_residual"].append(float(np.sqrt(np.mean((fitted - target) ** 2))))
    log["mean_q"].append(float(np.mean(fitted)))
    log["changed"].append(changed)
