import numpy as np
import pytest

from armrl.envs.core import ArmrlEnv
from armrl.envs.spaces import Box
from armrl.io.transitions import Transitions
from armrl.rl.basis import TabularBasis
from armrl.rl.fqi import changed_share, fitted_q_iteration, leaf_actions
from armrl.rl.params import FQIParams
from armrl.rl.policies import (
    TreePolicy,
    greedy_action,
    linearize_policy,
    load_policy,
    save_policy,
)
from armrl.trees import TreeParams, argmax_action, fit_tree, q_max, reachable_leaves


class ChainEnv(ArmrlEnv):
    """States 0, 1, 2 on a line; a > 0 steps right, a <= 0 left; state 2 ends with reward 1."""

    name = "chain"
    state_names = ("pos",)
    action_names = ("move",)
    gamma = 0.9
    max_episode_steps = 20

    def __init__(self):
        super().__init__()
        self.observation_space = Box([0.0], [2.0])
        self.action_space = Box([-1.0], [1.0])
        self.start_space = self.sampling_space = Box([0.0], [0.0])

    @property
    def params(self):
        return {}

    def dynamics(self, s, a):
        return np.clip(s + np.where(a > 0, 1.0, -1.0), 0.0, 2.0)

    def outcome(self, s, a, s2):
        terminated = s2[:, 0] == 2.0
        return terminated * 1.0, terminated

    def is_success(self, terminated, truncated):
        return terminated

    def dpg_defaults(self):
        return {"bins": (3,), "basis_low": (-0.5,), "basis_high": (2.5,)}


def chain_samples(pairs, repeat=3):
    """Transitions of the chain for the given (state, action) pairs."""
    env = ChainEnv()
    s = np.array([[p] for p, _ in pairs] * repeat, dtype=float)
    a = np.array([[m] for _, m in pairs] * repeat, dtype=float)
    s2 = env.dynamics(s, a)
    r, term = env.outcome(s, a, s2)
    n = len(s)
    return env, Transitions(episode=np.arange(n), step=np.zeros(n), s=s, a=a, s2=s2, r=r,
                            terminated=term, truncated=np.zeros(n, bool),
                            state_names=env.state_names, action_names=env.action_names)


ALL = [(p, m) for p in (0.0, 1.0) for m in (-0.75, -0.25, 0.25, 0.75)]


@pytest.mark.slow
def test_fqi_converges_to_the_known_q_star_of_a_chain():
    env, samples = chain_samples(ALL)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=80, min_leaf=1),
                             np.random.default_rng(0))
    # Q*(1, right) = 1; Q*(0, right) = 0.9; Q*(s, left) = 0.9 * V*(max(s - 1, 0)) = 0.81
    q = out.model.predict(np.array([[1, 0.5], [0, 0.5], [1, -0.5], [0, -0.5]]))
    np.testing.assert_allclose(q, [1.0, 0.9, 0.81, 0.81], atol=1e-3)
    np.testing.assert_allclose(q_max(out.model, np.array([[0.0], [1.0]]), [[-1, 1]]),
                               [0.9, 1.0], atol=1e-3)
    assert np.all(out.pi_tree.act(np.array([[0.0], [1.0]])) > 0)  # always step right
    assert np.all(out.pi_linear.theta[:2] > 0)


def test_the_bottleneck_of_5_2_3_and_expert_samples_that_fix_it():
    without = [(p, m) for p, m in ALL if not (p == 1.0 and m > 0)]  # no 1 -> 2 transition
    env, samples = chain_samples(without)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=5, n_fqi=30, min_leaf=1),
                             np.random.default_rng(0))
    v = q_max(out.model, np.array([[0.0], [1.0]]), [[-1, 1]])
    assert np.all(v < 1e-9)  # the goal's value never reaches states 0 and 1
    _, expert = chain_samples([(0.0, 0.6), (1.0, 0.6)], repeat=2)  # an expert's path
    both = Transitions(**{k: np.concatenate([getattr(samples, k), getattr(expert, k)])
                          for k in ("episode", "step", "s", "a", "s2", "r", "terminated",
                                    "truncated")},
                       state_names=env.state_names, action_names=env.action_names)
    fixed = fitted_q_iteration(both, env, FQIParams(n_init=5, n_fqi=30, min_leaf=1),
                               np.random.default_rng(0))
    np.testing.assert_allclose(q_max(fixed.model, np.array([[0.0], [1.0]]), [[-1, 1]]),
                               [0.9, 1.0], atol=1e-3)


def test_terminal_transitions_do_not_bootstrap_and_truncation_does():
    env, samples = chain_samples([(1.0, 0.5), (0.0, -0.5)], repeat=4)
    # relabel: reward 0 everywhere; a bootstrap through the terminal state would leak value
    out = fitted_q_iteration(samples, env, FQIParams(n_init=3, n_fqi=3, min_leaf=1),
                             np.random.default_rng(0), reward=np.zeros(len(samples)))
    assert np.all(out.model.predict(np.column_stack([samples.s, samples.a])) == 0)
    # a truncated (not terminated) step at state 0 still bootstraps on its successor's value
    samples.truncated[:] = True
    r = np.where(samples.s[:, 0] == 0.0, 1.0, 0.0)  # reward 1 at state 0 (self loop)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=60, min_leaf=1),
                             np.random.default_rng(0), reward=r)
    assert out.model.predict(np.array([[0.0, -0.5]]))[0] == pytest.approx(10.0, abs=0.05)


def test_linearize_policy_is_the_least_squares_fit_on_one_hot_cells():
    basis = TabularBasis((0.0,), (1.0,), (2,))
    states = np.array([[0.1], [0.2], [0.8]])
    actions = np.array([[1.0], [0.0], [-0.5]])
    theta = linearize_policy(basis, states, actions)
    phi = basis.features(states)
    expected = np.linalg.lstsq(phi, actions, rcond=None)[0]
    np.testing.assert_allclose(theta, expected)


@pytest.mark.parametrize("ensemble", [1, pytest.param(4, marks=pytest.mark.slow)])
def test_same_samples_and_seed_give_the_same_policies_byte_for_byte(tmp_path, ensemble):
    env, samples = chain_samples(ALL)
    p = FQIParams(n_init=2, n_fqi=3, min_leaf=1, ensemble=ensemble)
    a = fitted_q_iteration(samples, env, p, np.random.default_rng(7))
    b = fitted_q_iteration(samples, env, p, np.random.default_rng(7))
    for name in ("pi_tree", "pi_linear"):
        save_policy(tmp_path / f"a_{name}.joblib", getattr(a, name))
        save_policy(tmp_path / f"b_{name}.joblib", getattr(b, name))
        assert (tmp_path / f"a_{name}.joblib").read_bytes() == \
            (tmp_path / f"b_{name}.joblib").read_bytes()
    back = load_policy(tmp_path / "a_pi_tree.joblib")
    s = np.array([[0.0], [1.0]])
    np.testing.assert_array_equal(back.act(s), a.pi_tree.act(s))


def test_early_stop_when_nothing_changes():
    env, samples = chain_samples(ALL)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=200, min_leaf=1,
                                                     tol_changed=0.0, tol_residual=1e-6),
                             np.random.default_rng(0))
    assert len(out.log["phase"]) < 200
    assert out.log["changed"][-1] == 0.0 and out.log["bellman_residual"][-1] <= 1e-6


def test_changed_counts_actions_that_moved_more_than_a_percent_of_the_range():
    bounds = np.array([[-1.0, 1.0], [0.0, 10.0]])
    old = np.zeros((4, 2))
    new = np.array([[0.01, 0.0], [0.03, 0.0], [0.0, 0.09], [0.0, 0.11]])
    assert changed_share(new, old, bounds) == 0.5  # rows 1 and 3: beyond 0.02 and 0.1


def test_the_data_rule_acts_with_the_mean_sample_action_of_the_best_leaf():
    # right-moves in the samples are only 0.1 and 0.2: the best box is (-0.075, 1]
    env, samples = chain_samples([(p, m) for p in (0.0, 1.0) for m in (-0.75, -0.25, 0.1, 0.2)])
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=20, min_leaf=1),
                             np.random.default_rng(0))
    bounds = np.array([[-1.0, 1.0]])
    s = np.array([[0.0], [1.0]])
    data = greedy_action(out.model, s, bounds, "data", np.random.default_rng(0),
                         leaf_actions(out.model, np.column_stack([samples.s, samples.a]),
                                      samples.a))
    mid = greedy_action(out.model, s, bounds, "midpoint", np.random.default_rng(0))
    np.testing.assert_allclose(mid, 0.4625)  # the box's midpoint: no sample acted so
    np.testing.assert_allclose(data, 0.15)  # the mean of the leaf's 0.1 and 0.2
    assert out.pi_tree.rule == "data"
    np.testing.assert_array_equal(out.pi_tree.act(s), data)
    # Alg. 6.5 on the data rule's actions: each cell's weight is their mean
    cells = out.pi_linear.basis.index(np.concatenate([samples.s, samples.s2]))
    acts = out.pi_tree.act(np.concatenate([samples.s, samples.s2]))
    for c in np.unique(cells):
        assert out.pi_linear.theta[c, 0] == pytest.approx(acts[cells == c, 0].mean())


def test_leaf_actions_are_per_leaf_means_and_nan_where_empty():
    env, samples = chain_samples(ALL, repeat=1)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=2, min_leaf=1),
                             np.random.default_rng(0))
    X = np.column_stack([samples.s, samples.a])
    means = leaf_actions(out.model, X, samples.a)
    leaf = out.model.apply(X)
    for node in np.unique(leaf):
        assert means[node, 0] == pytest.approx(samples.a[leaf == node, 0].mean())
    assert np.isnan(means[~np.isin(np.arange(out.model.node_count), leaf)]).all()


def test_a_leaf_without_samples_falls_back_to_the_midpoint():
    env, samples = chain_samples(ALL)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=2, min_leaf=1),
                             np.random.default_rng(0))
    empty = np.full((out.model.node_count, 1), np.nan)
    s = np.array([[0.0], [1.0]])
    bounds = np.array([[-1.0, 1.0]])
    np.testing.assert_array_equal(
        greedy_action(out.model, s, bounds, "data", np.random.default_rng(0), empty),
        greedy_action(out.model, s, bounds, "midpoint", np.random.default_rng(0)))


def test_defaults_chosen_on_table5_evidence():
    p = FQIParams()
    assert (p.split, p.rule, p.leaf_size, p.max_depth) == ("binary", "data", 5, 30)
    assert FQIParams(ensemble=50).leaf_size == 1  # fully grown extra-trees
    assert FQIParams(ensemble=50, min_leaf=3).leaf_size == 3


def test_an_ensemble_grows_its_trees_to_the_default_leaf_size():
    env, samples = chain_samples(ALL)
    for ensemble, leaf in ((3, 1), (1, 5)):
        out = fitted_q_iteration(samples, env, FQIParams(n_init=1, n_fqi=1, ensemble=ensemble),
                                 np.random.default_rng(0))
        trees = out.model.trees if ensemble > 1 else [out.model]
        assert {t.params["min_samples_leaf"] for t in trees} == {leaf}


def test_a_ternary_tree_turns_a_repeated_expert_action_into_a_point_box():
    """Why binary is the default: an expert's tabular policy repeats exact action values;
    a ternary '=' split isolates one of them, a point box Q-MAX can offer everywhere."""
    rng = np.random.default_rng(0)
    s = rng.uniform(0, 1, (400, 1))
    a = np.where(np.arange(400) < 200, 0.3, rng.uniform(-1, 1, 400))[:, None]
    y = np.where(a[:, 0] == 0.3, 1.0, 0.0) + 0.01 * rng.standard_normal(400)
    widths = {}
    for split in ("ternary", "binary"):
        tree = fit_tree(np.column_stack([s, a]), y,
                        TreeParams(criterion="sse", split=split, min_samples_leaf=5),
                        roles=["state", "action"], rng=np.random.default_rng(0))
        pieces = reachable_leaves(tree, s[:5], [[-1, 1]])
        best = np.argmax(tree.node_values["value"][pieces.node, 0])
        widths[split] = pieces.hi[best, 0] - pieces.lo[best, 0]
        assert argmax_action(tree, s[:1], [[-1, 1]])[0, 0] == pytest.approx(0.3, abs=0.1)
    assert widths["ternary"] == 0.0 and widths["binary"] > 0.0


def test_pi_tree_round_trips_with_its_leaf_actions_and_old_artifacts_still_load(tmp_path):
    env, samples = chain_samples(ALL)
    out = fitted_q_iteration(samples, env, FQIParams(n_init=1, n_fqi=2, min_leaf=1),
                             np.random.default_rng(0))
    save_policy(tmp_path / "p.joblib", out.pi_tree)
    back = load_policy(tmp_path / "p.joblib")
    s = np.array([[0.0], [1.0]])
    np.testing.assert_array_equal(back.act(s), out.pi_tree.act(s))
    data = out.pi_tree.to_data()
    del data["leaf_action"]  # written before the data rule: acts with the midpoint
    old = TreePolicy.from_data(data)
    np.testing.assert_array_equal(old.act(s), argmax_action(out.model, s, [[-1, 1]]))


def test_pi_linear_is_alg_6_5_on_the_chosen_basis():
    """pi_linear: least squares from phi(s, s') to pi_tree's actions on the basis the
    parameters name (default: the domain's learner basis), recorded in the settings."""
    from armrl.rl.basis import TileBasis, ridge_fit

    env, samples = chain_samples(ALL)
    p = FQIParams(n_init=0, n_fqi=2, min_leaf=1, basis="tiles", bins=(2,), tilings=2)
    out = fitted_q_iteration(samples, env, p, np.random.default_rng(0))
    basis = out.pi_linear.basis
    assert basis == TileBasis((-0.5,), (2.5,), (2,), 2)  # the domain's box
    states = np.concatenate([samples.s, samples.s2])
    np.testing.assert_allclose(out.pi_linear.theta,
                               ridge_fit(basis, states, out.pi_tree.act(states)))
    assert (out.settings["basis"], out.settings["bins"], out.settings["tilings"]) == \
        ("tiles", [2], 2)
    default = fitted_q_iteration(samples, env, FQIParams(n_init=0, n_fqi=2, min_leaf=1),
                                 np.random.default_rng(0))
    assert isinstance(default.pi_linear.basis, TabularBasis)  # the chain names no basis
    assert default.settings["basis"] == "tabular" and "tilings" not in default.settings
