import numpy as np
import pytest

from armrl.envs import make_env
from armrl.errors import ArtifactError, ParameterError
from armrl.rl.basis import TabularBasis
from armrl.rl.policies import LinearPolicy, load_policy, save_policy
from armrl.rl.rollout import rollout_policy, sample_random


def push_policy(env, force):
    basis = TabularBasis(env.observation_space.low, env.observation_space.high, (12, 12))
    return LinearPolicy(basis, np.full((basis.n_features, 1), force))


def test_random_samples_are_short_episodes_from_the_sampling_starts():
    env = make_env("cartpole", pole_mass=1.0)
    tr = sample_random(env, 1000, np.random.default_rng(0), episode_steps=10)
    assert len(tr) == 1000
    first = tr.step == 0
    assert env.sampling_space.contains(tr.s[first])
    assert np.abs(tr.s[first, 0]).max() > 0.1  # wider than the eval starts [-0.05, 0.05]
    assert tr.step.max() == 9
    ends = np.r_[tr.episode[1:] != tr.episode[:-1], True]
    assert np.all(tr.terminated[ends] | tr.truncated[ends])
    assert not np.any((tr.terminated | tr.truncated)[~ends])


def test_consecutive_rows_chain_within_episodes():
    env = make_env("arm", resistance=1.5, goal=0.0792)
    tr = sample_random(env, 500, np.random.default_rng(1))
    same = tr.episode[1:] == tr.episode[:-1]
    np.testing.assert_array_equal(tr.s[1:][same], tr.s2[:-1][same])
    np.testing.assert_array_equal(tr.step[1:][same], tr.step[:-1][same] + 1)


def test_transitions_follow_the_simulator():
    env = make_env("arm", resistance=3.0, goal=0.0792)
    tr = sample_random(env, 300, np.random.default_rng(2))
    s2 = env.dynamics(tr.s, tr.a)
    np.testing.assert_array_equal(s2, tr.s2)
    r, term = env.outcome(tr.s, tr.a, tr.s2)
    np.testing.assert_array_equal(r, tr.r)
    np.testing.assert_array_equal(term, tr.terminated)


def test_policy_rollouts_are_whole_episodes_cut_only_at_n():
    env = make_env("arm", resistance=0.0, goal=0.0528, start="zero")
    tr = rollout_policy(env, push_policy(env, 0.0), 1200, np.random.default_rng(0))
    assert len(tr) == 1200 and tr.n_episodes == 3  # 500 + 500 + 200 (cut)
    assert np.bincount(tr.episode).tolist() == [500, 500, 200]
    assert np.all(tr.s[tr.step == 0] == 0)
    assert tr.truncated[[499, 999, 1199]].all()


def test_same_seed_same_samples_other_seed_other_samples():
    env = make_env("arm")
    a = sample_random(env, 200, np.random.default_rng(5))
    b = sample_random(env, 200, np.random.default_rng(5))
    c = sample_random(env, 200, np.random.default_rng(6))
    np.testing.assert_array_equal(a.s, b.s)
    assert not np.array_equal(a.s, c.s)


def test_policy_save_load_round_trip(tmp_path):
    env = make_env("arm")
    policy = push_policy(env, 0.25)
    save_policy(tmp_path / "p.joblib", policy, {"made_by": "test"})
    back = load_policy(tmp_path / "p.joblib")
    s = env.observation_space.sample(np.random.default_rng(0), 10)
    np.testing.assert_array_equal(back.act(s), policy.act(s))


def test_a_policy_for_another_shape_is_refused():
    env = make_env("arm")
    basis = TabularBasis((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (2, 2, 2))
    with pytest.raises(ParameterError, match="does not fit"):
        rollout_policy(env, LinearPolicy(basis, np.zeros((8, 1))), 10, np.random.default_rng(0))
    basis = TabularBasis((0.0, 0.0), (1.0, 1.0), (2, 2))
    with pytest.raises(ParameterError, match="actions of shape"):
        rollout_policy(env, LinearPolicy(basis, np.zeros((4, 2))), 10, np.random.default_rng(0))


def test_an_artifact_that_is_not_a_policy_is_refused(tmp_path):
    from armrl.io.artifacts import save_artifact

    save_artifact(tmp_path / "t.joblib", {"type": "linear_tabular"}, "tree")
    with pytest.raises(ArtifactError, match="expected 'policy'"):
        load_policy(tmp_path / "t.joblib")
    save_artifact(tmp_path / "p.joblib", {"type": "mystery"}, "policy")
    with pytest.raises(ArtifactError, match="unknown policy type"):
        load_policy(tmp_path / "p.joblib")


@pytest.mark.parametrize(("name", "params"), [("arm", {"goal": 0.05}), ("cartpole", {})])
def test_shrinking_evaluation_equals_the_full_lockstep_one(name, params):
    env = make_env(name, **params)
    d = env.dpg_defaults()
    basis = TabularBasis(d["basis_low"], d["basis_high"], d["bins"])
    c = basis.centers()
    theta = (np.clip(20 * (0.05 - c[:, :1]) - 2 * c[:, 1:], -1, 1) if name == "arm"
             else np.random.default_rng(0).uniform(-1, 1, (basis.n_features, 1)))
    policy = LinearPolicy(basis, theta)
    from armrl.rl.rollout import evaluate

    full = evaluate(env, policy.act, 60, np.random.default_rng(3), keep=[])
    lean = evaluate(env, policy.act, 60, np.random.default_rng(3))
    rows = evaluate(env, None, 60, np.random.default_rng(3),
                    act_rows=lambda s, r: policy.act(s))
    for ev in (lean, rows):
        np.testing.assert_array_equal(ev.returns, full.returns)
        np.testing.assert_array_equal(ev.steps, full.steps)
        np.testing.assert_array_equal(ev.success, full.success)
    assert len(set(full.steps)) > 1  # episodes of different lengths: the batch did shrink


@pytest.mark.parametrize(("name", "params"), [("arm", {"goal": 0.05}), ("cartpole", {})])
def test_one_batch_from_several_starts_is_one_evaluation_per_start(name, params):
    from armrl.rl.rollout import evaluate, evaluate_starts

    env = make_env(name, **params)
    d = env.dpg_defaults()
    basis = TabularBasis(d["basis_low"], d["basis_high"], d["bins"])
    thetas = np.random.default_rng(0).uniform(-1, 1, (3, basis.n_features, 1))
    table = thetas.reshape(-1, 1)
    policy_of = np.array([0, 1, 2] * 10 + [2, 0, 1, 1])  # episode -> policy (30 + 4)

    def act_rows(s, rows, first=0):
        return table[basis.index(s) + policy_of[first + rows] * basis.n_features]

    rng = np.random.default_rng(4)
    both = evaluate_starts(env, act_rows, [(30, "eval"), (4, "zero")], rng)
    after = rng.random()
    rng = np.random.default_rng(4)
    one = [evaluate(env, None, 30, rng, act_rows=act_rows),
           evaluate(env, None, 4, rng, start="zero",
                    act_rows=lambda s, rows: act_rows(s, rows, 30))]
    assert rng.random() == after  # the same draws, in the same order
    for got, want in zip(both, one, strict=True):
        for field in ("returns", "steps", "success"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field))
    with pytest.raises(ParameterError, match="episodes"):
        evaluate_starts(env, act_rows, [(3, "eval"), (0, "zero")], rng)


def test_batch_groups_cut_groups_into_batches_in_order():
    from armrl.rl.rollout import batch_groups

    assert batch_groups([(5, "eval"), (3, "zero")], 4) == [
        (0, [(4, "eval")]), (4, [(1, "eval"), (3, "zero")])]
    assert batch_groups([(2, "eval"), (2, "zero")], 4) == [(0, [(2, "eval"), (2, "zero")])]
    assert batch_groups([(9, "eval")], 4) == [(0, [(4, "eval")]), (4, [(4, "eval")]),
                                              (8, [(1, "eval")])]


def test_a_bounded_batch_gives_the_outcomes_of_one_batch(monkeypatch):
    """An environment with max_batch (a wrapped simulator per copy) never steps more
    copies at once, and its outcomes are those of one whole batch."""
    from armrl.envs.core import ArmrlEnv
    from armrl.rl.rollout import evaluate, evaluate_starts

    env = make_env("cartpole")
    d = env.dpg_defaults()
    basis = TabularBasis(d["basis_low"], d["basis_high"], d["bins"])
    table = np.random.default_rng(1).uniform(-1, 1, (3 * basis.n_features, 1))
    policy_of = np.arange(40) % 3

    def act_rows(s, rows):
        return table[basis.index(s) + policy_of[rows] * basis.n_features]

    groups = [(30, "eval"), (10, "zero")]
    whole = evaluate_starts(env, act_rows, groups, np.random.default_rng(2))
    whole_one = evaluate(env, None, 40, np.random.default_rng(3), act_rows=act_rows)
    widths = []
    vector = ArmrlEnv.vector
    monkeypatch.setattr(ArmrlEnv, "vector",
                        lambda self, n, rng=None: widths.append(n) or vector(self, n, rng))
    env.max_batch = 7
    cut = evaluate_starts(env, act_rows, groups, np.random.default_rng(2))
    cut_one = evaluate(env, None, 40, np.random.default_rng(3), act_rows=act_rows)
    assert max(widths) == 7 and len(widths) == 6 + 6
    for got, want in [*zip(cut, whole, strict=True), (cut_one, whole_one)]:
        for field in ("returns", "steps", "success"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field))
    assert len(set(whole[0].steps)) > 1  # episodes of different lengths
