import hashlib

import numpy as np
import pytest

from armrl.envs import make_env
from armrl.envs.arm import ArmEnv
from armrl.errors import ParameterError
from armrl.rl.basis import TabularBasis, TileBasis, make_basis
from armrl.rl.dpg import CopdacQ
from armrl.rl.learn import learn
from armrl.rl.params import DPGParams, LearnParams


def agent(n_learners=2, **kw):
    basis = TabularBasis((0.0,), (1.0,), (4,))
    settings = {"gamma": 0.9, "alpha_theta": 0.5, "alpha_w": 0.1, "alpha_v": 0.2, **kw}
    return CopdacQ(basis, n_learners, np.array([-1.0]), np.array([1.0]), **settings)


def test_one_copdac_q_update_by_hand():
    ag = agent()
    ag.theta[0, 1, 0], ag.w[0, 1, 0], ag.v[0, 1], ag.v[0, 2] = 0.2, 0.4, 1.0, 3.0
    cells, cells2 = np.array([1, 0]), np.array([2, 0])
    a = np.array([[0.7], [0.0]])  # exploratory action, mu(s) = 0.2 for learner 0
    r = np.array([-1.0, 0.0])
    delta = ag.update(cells, a, r, cells2, np.array([False, False]), np.array([True, False]))
    q = (0.7 - 0.2) * 0.4 + 1.0  # (a - mu) w + v
    expected_delta = -1.0 + 0.9 * 3.0 - q  # Q(s', mu(s')) = v(s')
    assert delta[0] == pytest.approx(expected_delta) and delta[1] == 0.0
    assert ag.theta[0, 1, 0] == pytest.approx(0.2 + 0.5 * 0.4)  # uses w before its update
    assert ag.w[0, 1, 0] == pytest.approx(0.4 + 0.1 * expected_delta * (0.7 - 0.2))
    assert ag.v[0, 1] == pytest.approx(1.0 + 0.2 * expected_delta)
    # the inactive learner is untouched
    assert not ag.theta[1].any() and not ag.w[1].any() and not ag.v[1].any()


def test_actor_warmup_holds_theta_while_the_critic_learns():
    ag = agent(2, actor_warmup=2)
    ag.theta[:, 1, 0], ag.w[:, 1, 0] = 0.2, 0.4
    cells, a, r = np.array([1, 1]), np.array([[0.7], [0.7]]), np.array([-1.0, -1.0])
    both, first = np.array([True, True]), np.array([True, False])
    no_end = np.array([False, False])
    for _ in range(2):  # learner 0 makes two updates, learner 1 none
        ag.update(cells, a, r, cells, no_end, first)
        w_before = ag.w[:, 1, 0].copy()
        assert (ag.theta[:, 1, 0] == 0.2).all() and ag.w[0, 1, 0] != 0.4  # critic moves
    ag.update(cells, a, r, cells, no_end, both)  # learner 0's third update: the actor steps
    assert ag.theta[0, 1, 0] == pytest.approx(0.2 + 0.5 * w_before[0])
    assert ag.theta[1, 1, 0] == 0.2 and list(ag.updates) == [3, 1]  # 1 is still warming up


def test_terminal_transitions_never_bootstrap():
    ag = agent(1)
    ag.v[0, 3] = 100.0
    cells, cells2 = np.array([0]), np.array([3])
    a, r = np.zeros((1, 1)), np.array([-1.0])
    assert ag.update(cells, a, r, cells2, np.array([True]), np.array([True]))[0] == -1.0
    ag2 = agent(1)
    ag2.v[0, 3] = 100.0
    assert ag2.update(cells, a, r, cells2, np.array([False]), np.array([True]))[0] == \
        pytest.approx(-1.0 + 0.9 * 100.0)


def test_theta_is_clamped_to_the_action_bounds():
    ag = agent(1, alpha_theta=10.0)
    ag.w[0, 0, 0] = 1.0
    ag.update(np.array([0]), np.zeros((1, 1)), np.zeros(1), np.array([0]), np.array([True]),
              np.array([True]))
    assert ag.theta[0, 0, 0] == 1.0


def test_domain_defaults_fill_what_is_not_given():
    env = make_env("cartpole", discrete=True)
    cfg = DPGParams(alpha_theta=0.5).resolve(env)
    assert cfg["alpha_theta"] == 0.5 and cfg["alpha_w"] == 0.03 and cfg["sigma"] == 1.0
    assert cfg["gamma"] == 0.9 and cfg["bins"] == (4, 20) and cfg["basis"] == "tabular"
    with pytest.raises(ParameterError, match="bins"):
        DPGParams(bins=(3,)).resolve(env)


@pytest.mark.slow
def test_cartpole_learners_improve_far_beyond_a_zero_policy():
    """A zero policy scores about 30-40 on cart-pole (docs/design.md §8.3); learners beat it."""
    env = make_env("cartpole", pole_mass=1.0)
    res = learn(env, LearnParams(learners=8, cycles=15, eval_episodes=4),
                np.random.default_rng(0))
    first, last = res.mean_return[0].mean(), res.mean_return[-3:].mean()
    # seeds 0-3 give 140-165 over cycles 13-15; a zero policy scores about 33
    assert first < 60 and last > 110, (first, last)


@pytest.mark.slow
def test_same_seed_same_learning_curve():
    env = make_env("arm", resistance=1.5, goal=0.0792)
    p = LearnParams(learners=3, cycles=3, eval_episodes=2)
    a = learn(env, p, np.random.default_rng(4))
    b = learn(env, p, np.random.default_rng(4))
    np.testing.assert_array_equal(a.mean_return, b.mean_return)
    np.testing.assert_array_equal(a.theta_final, b.theta_final)


def test_a_learned_reward_replaces_the_true_one_during_learning_only():
    env = make_env("arm", resistance=0.0, goal=0.0528)
    calls = []

    def reward(s, a):
        calls.append(len(s))
        return np.zeros(len(s))  # no signal at all: nothing to learn from

    res = learn(env, LearnParams(learners=2, cycles=2, eval_episodes=2),
                np.random.default_rng(0), reward=reward)
    assert calls and set(calls) == {2}  # queried once per step for all learners
    assert res.mean_return.max() <= 0  # evaluation is on the true reward (-1 per step)


def test_zero_start_tracks_first_success():
    env = make_env("arm", resistance=0.0, goal=0.0528)
    res = learn(env, LearnParams(learners=2, cycles=2, eval_episodes=1, start="zero"),
                np.random.default_rng(0))
    assert np.isfinite(res.zero_return).all()
    assert res.first_success_cycle.shape == (2,)


# --- COPDAC-Q on any basis ----------------------------------------------------------------

def test_tabular_learners_give_the_same_bytes_as_before_the_basis_seam():
    """The digest was made by the learner before bases other than the one-hot grid
    existed (same run, same seed): the seam changes nothing on the tabular basis."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    r = learn(env, LearnParams(learners=3, cycles=2, eval_episodes=2, final_episodes=3,
                               basis="tabular"),
              np.random.default_rng(5))
    digest = hashlib.sha256()
    for arr in (r.theta_final, r.critic_final["w"], r.critic_final["v"], r.mean_return,
                r.success_rate, r.zero_return, r.learn_steps):
        digest.update(np.ascontiguousarray(arr).tobytes())
    assert digest.hexdigest() == \
        "c473cbd08e56f8643525f918925c4cff083be8979e85d364c36ec521d4897235"


def test_the_sparse_update_on_one_weight_1_cell_is_the_tabular_update():
    """The general path (features, weights, np.add.at, steps / n_active) run on the
    one-hot grid gives the tabular path's bytes."""
    rng = np.random.default_rng(3)
    fast, sparse = agent(4), agent(4)
    sparse._one_hot = False
    for _ in range(50):
        s, s2 = rng.uniform(0, 1, (4, 1)), rng.uniform(0, 1, (4, 1))
        a, r = rng.normal(size=(4, 1)), rng.normal(size=4)
        end, on = rng.random(4) < 0.2, rng.random(4) < 0.8
        np.testing.assert_array_equal(fast.mu(fast.encode(s)), sparse.mu(sparse.encode(s)))
        d1 = fast.update(fast.encode(s), a, r, fast.encode(s2), end, on)
        d2 = sparse.update(sparse.encode(s), a, r, sparse.encode(s2), end, on)
        np.testing.assert_array_equal(d1, d2)
    for name in ("theta", "w", "v"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(sparse, name))


def tile_agent(**kw):
    basis = TileBasis((0.0,), (1.0,), (2,), tilings=2)  # 3 tiles per tiling: F = 6
    settings = {"gamma": 0.9, "alpha_theta": 0.5, "alpha_w": 0.1, "alpha_v": 0.2, **kw}
    return CopdacQ(basis, 2, np.array([-1.0]), np.array([1.0]), **settings)


def test_one_tile_coded_update_by_hand():
    """Two tilings: mu, Q and V are sums over the two active tiles, every step size is
    halved, and each learner's updates land on its own rows."""
    ag = tile_agent()
    s, s2 = np.array([[0.3], [0.3]]), np.array([[0.9], [0.3]])
    (idx, _), (idx2, _) = ag.encode(s), ag.encode(s2)
    assert idx[0].tolist() == [0, 4] and idx2[0].tolist() == [1, 5]
    ag.theta[0, [0, 4], 0], ag.w[0, [0, 4], 0] = (0.1, 0.2), (0.3, 0.1)
    ag.v[0, [0, 4]], ag.v[0, [1, 5]] = (0.5, 0.5), (1.0, 2.0)
    a, r = np.array([[0.7], [0.0]]), np.array([-1.0, 0.0])
    delta = ag.update(ag.encode(s), a, r, ag.encode(s2), np.array([False, False]),
                      np.array([True, False]))
    mu, w_phi = 0.3, 0.4
    expected = -1.0 + 0.9 * 3.0 - ((0.7 - mu) * w_phi + 1.0)
    assert delta[0] == pytest.approx(expected) and delta[1] == 0.0
    np.testing.assert_allclose(ag.theta[0, [0, 4], 0], np.array([0.1, 0.2]) + 0.25 * w_phi)
    np.testing.assert_allclose(ag.w[0, [0, 4], 0],
                               np.array([0.3, 0.1]) + 0.05 * expected * (0.7 - mu))
    np.testing.assert_allclose(ag.v[0, [0, 4]], 0.5 + 0.1 * expected)
    assert not ag.theta[1].any() and not ag.w[1].any() and not ag.v[1].any()
    np.testing.assert_allclose(ag.act(s)[0], ag.theta[0, [0, 4], 0].sum())


def test_the_natural_actor_step_by_hand():
    """``natural``: each active feature's theta moves by alpha_theta / n_active times its own
    w (Silver et al. 2014 §4.3), not by its weight times w^T phi(s); the critic's step is
    the same; on a one-hot cell both steps are the same."""
    plain, nat = tile_agent(), tile_agent(natural=True)
    s, s2 = np.array([[0.3], [0.3]]), np.array([[0.9], [0.3]])
    for ag in (plain, nat):
        ag.theta[0, [0, 4], 0], ag.w[0, [0, 4], 0] = (0.1, 0.2), (0.3, 0.1)
        ag.update(ag.encode(s), np.array([[0.7], [0.0]]), np.array([-1.0, 0.0]),
                  ag.encode(s2), np.array([False, False]), np.array([True, False]))
    np.testing.assert_allclose(nat.theta[0, [0, 4], 0], [0.1 + 0.25 * 0.3, 0.2 + 0.25 * 0.1])
    np.testing.assert_allclose(plain.theta[0, [0, 4], 0], [0.1 + 0.25 * 0.4, 0.2 + 0.25 * 0.4])
    np.testing.assert_array_equal(nat.w, plain.w)
    np.testing.assert_array_equal(nat.v, plain.v)
    rng = np.random.default_rng(3)
    one_hot, natural = agent(4), agent(4, natural=True)
    natural._one_hot = False  # the sparse kernel's natural step on weight-1 cells
    for _ in range(30):
        s, s2 = rng.uniform(0, 1, (4, 1)), rng.uniform(0, 1, (4, 1))
        a, r, end = rng.normal(size=(4, 1)), rng.normal(size=4), rng.random(4) < 0.2
        for ag in (one_hot, natural):
            ag.update(ag.encode(s), a, r, ag.encode(s2), end, np.ones(4, dtype=bool))
    np.testing.assert_array_equal(one_hot.theta, natural.theta)


def test_tile_coded_theta_is_clamped_so_that_mu_stays_in_the_bounds():
    ag = tile_agent(alpha_theta=100.0)
    ag.w[0, :, 0] = 1.0
    s = np.array([[0.3], [0.3]])
    ag.update(ag.encode(s), np.zeros((2, 1)), np.zeros(2), ag.encode(s),
              np.array([True, True]), np.array([True, False]))
    assert ag.theta[0, [0, 4], 0].tolist() == [0.5, 0.5] and ag.act(s)[0, 0] == 1.0


def test_the_basis_is_a_setting():
    env = make_env("arm", resistance=3.0, goal=0.0726)
    cfg = DPGParams(basis="tiles", tilings=4, bins=(6, 5)).resolve(env)
    assert cfg["basis"] == "tiles" and cfg["tilings"] == 4
    assert make_basis(cfg) == TileBasis(cfg["basis_low"], cfg["basis_high"], (6, 5), 4)
    assert make_basis(DPGParams().resolve(env)) == \
        TileBasis(cfg["basis_low"], cfg["basis_high"], (8, 8), 8)  # the arm's default
    assert make_basis(DPGParams(basis="tabular").resolve(env)) == \
        TabularBasis(cfg["basis_low"], cfg["basis_high"], (12, 12))  # the thesis's grid
    with pytest.raises(ParameterError, match="bins"):
        DPGParams(basis="tiles", bins=(3,)).resolve(env)
    from armrl.params import build_params

    with pytest.raises(ParameterError, match="tilings"):
        build_params(LearnParams, {"basis": "tiles", "tilings": 0}, "learn")
    with pytest.raises(ParameterError, match="basis"):
        build_params(LearnParams, {"basis": "rbf"}, "learn")


class WideTilesArm(ArmEnv):
    """An arm whose defaults name tiles, with their own bins and actor step size."""

    def dpg_defaults(self):
        return {**super().dpg_defaults(), "basis": "tiles",
                "bases": {"tiles": {"bins": (6, 6), "alpha_theta": 0.01}}}


def test_a_domains_default_basis_brings_its_own_settings_and_tabular_stays_the_thesis_grid():
    env = WideTilesArm(resistance=3.0, goal=0.0726)
    cfg = DPGParams().resolve(env)
    assert (cfg["basis"], cfg["bins"], cfg["tilings"], cfg["alpha_theta"]) == \
        ("tiles", (6, 6), 8, 0.01)
    assert cfg["alpha_w"] == 0.1  # not overridden per basis: the domain's
    thesis = DPGParams(basis="tabular").resolve(env)
    assert (thesis["bins"], thesis["alpha_theta"]) == ((12, 12), 0.003)
    assert "tilings" not in thesis and "bases" not in thesis
    mine = DPGParams(bins=(5, 4), tilings=2, alpha_theta=0.5).resolve(env)
    assert (mine["basis"], mine["bins"], mine["tilings"], mine["alpha_theta"]) == \
        ("tiles", (5, 4), 2, 0.5)  # what the user gives wins over both layers


@pytest.mark.slow
def test_a_tile_coded_learner_improves_on_the_arm():
    """Resistance 3.0, goal 0.0726 (docs/design.md §8.5): after ~100 cycles the tile-coded
    learners score clearly better than over their first 10 (seed 0: about -430 -> -110)."""
    env = make_env("arm", resistance=3.0, goal=0.0726)
    res = learn(env, LearnParams(learners=10, cycles=100, eval_episodes=5, final_episodes=5,
                                 basis="tiles", bins=(8, 8), tilings=8),
                np.random.default_rng(0))
    assert res.theta_final.shape == (10, 8 * 9 * 9, 1)
    first, last = res.mean_return[:10].mean(), res.mean_return[-10:].mean()
    assert last > first + 100, (first, last)
    assert res.success_rate[-10:].mean() > res.success_rate[:10].mean()


def test_tilings_on_a_basis_without_tilings_is_refused_not_ignored():
    env = make_env("arm", resistance=3.0, goal=0.0726)
    with pytest.raises(ParameterError,
                       match=r"tilings: only the tiles and group_tiles bases have tilings "
                             r"\(basis .tabular.\)"):
        DPGParams(basis="tabular", tilings=4).resolve(env)
    assert "tilings" not in DPGParams(basis="tabular").resolve(env)
