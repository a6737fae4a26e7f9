import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from armrl.errors import ParameterError
from armrl.rl.basis import (
    BASES,
    GroupTileBasis,
    TabularBasis,
    TileBasis,
    basis_from_data,
    cell_means,
    linear_values,
    make_basis,
    ridge_fit,
)
from armrl.rl.policies import LinearPolicy, linearize_policy, load_policy, save_policy


def test_cells_by_hand():
    b = TabularBasis((0.0, -1.0), (1.0, 1.0), (2, 4))
    s = np.array([[0.0, -1.0], [0.49, -0.01], [0.5, 0.0], [1.0, 1.0], [9.0, -9.0]])
    # row-major: cell = i_x * 4 + i_v
    assert b.index(s).tolist() == [0, 1, 6, 7, 4]
    phi = b.features(s)
    assert phi.shape == (5, 8) and np.all(phi.sum(axis=1) == 1)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=2), st.integers(1, 20),
       st.integers(1, 20))
def test_index_is_always_a_valid_cell(point, bx, bv):
    b = TabularBasis((-1.0, -2.0), (1.0, 2.0), (bx, bv))
    idx = b.index(np.array([point]))
    assert 0 <= idx[0] < b.n_features


def test_nan_state_maps_to_a_cell_rather_than_crashing():
    b = TabularBasis((0.0,), (1.0,), (3,))
    assert b.index(np.array([[np.nan]])).tolist() == [0]


def test_bad_basis():
    with pytest.raises(ParameterError):
        TabularBasis((0.0,), (0.0,), (3,))
    with pytest.raises(ParameterError):
        TabularBasis((0.0, 0.0), (1.0,), (3,))


def test_cell_means_are_per_cell_means_with_a_chosen_empty_value():
    cells = np.array([0, 0, 2, 2, 2])
    one = cell_means(cells, np.array([1.0, 3.0, 1.0, 2.0, 6.0]), 4)
    np.testing.assert_allclose(one, [2.0, 0.0, 3.0, 0.0])
    two = cell_means(cells, np.column_stack([np.arange(5.0), -np.arange(5.0)]), 3,
                     empty=np.nan)
    assert two.shape == (3, 2)
    np.testing.assert_allclose(two[[0, 2]], [[0.5, -0.5], [3.0, -3.0]])
    assert np.isnan(two[1]).all()
    assert cell_means(np.zeros(0, dtype=np.int64), np.zeros((0, 1)), 2).shape == (2, 1)


def test_every_one_hot_least_squares_fit_is_the_one_cell_means(monkeypatch):
    """Alg. 6.5, the mean action per leaf and D-CSIRL's tabular reward share one mean."""
    import armrl.rl.fqi as fqi
    import armrl.rl.policies as policies
    import armrl.rl.reward as reward
    from armrl.rl.basis import cell_means

    calls = []

    def spy(*args, **kw):
        calls.append(args[2])
        return cell_means(*args, **kw)

    for module in (policies, fqi, reward):
        monkeypatch.setattr(module, "cell_means", spy)
    basis = TabularBasis((0.0,), (1.0,), (4,))
    s = np.array([[0.1], [0.2], [0.9]])
    np.testing.assert_allclose(policies.linearize_policy(basis, s, np.array([[1.0], [3.0],
                                                                            [5.0]]))[:, 0],
                               [2.0, 0.0, 0.0, 5.0])
    fit = reward.LinearReward.fit(s, np.array([[-1.0], [-1.0], [1.0]]),
                                  np.array([1.0, 2.0, 4.0]), "tabular", basis,
                                  np.array([-1.0, 1.0]))
    np.testing.assert_allclose(fit.weights[[0, 7]], [1.5, 4.0])

    class Leaves:  # a tree's apply and node count are all leaf_actions asks for
        node_count = 3

        def apply(self, X):
            return np.array([1, 1, 2])

    means = fqi.leaf_actions(Leaves(), s, np.array([[1.0], [2.0], [4.0]]))
    assert np.isnan(means[0, 0]) and means[1:, 0].tolist() == [1.5, 4.0]
    assert calls == [4, 8, 3]


# --- the basis seam: tile coding, the registry, Alg. 6.5 on any basis ---------------------

def test_tile_indices_by_hand_on_two_tilings():
    """2 x 2 bins of [0, 1]^2, so 3 x 3 tiles of width 0.5 per tiling (9 per tiling).
    Tiling 0 is the plain grid; tiling 1 is displaced by (1, 3) / 2 = (0.5, 0.5) mod 1
    tile widths toward low: its edges lie at -0.25, 0.25, 0.75, 1.25."""
    b = TileBasis((0.0, 0.0), (1.0, 1.0), (2, 2), tilings=2)
    assert b.n_features == 18 and b.n_active == 2
    s = np.array([[0.3, 0.8],     # tiling 0: tile (0, 1) = 1; tiling 1: (1, 2) = 5 -> 9 + 5
                  [1.0, 0.0],     # the high edge: tiling 0's last in-box tile (1, 0) = 3;
                                  # tiling 1: (2, 0) = 6 -> 15
                  [-5.0, 7.0],    # outside: clipped to the edge tiles (0, 1) and (0, 2)
                  [0.1, 0.2]])    # (0, 0) both: 0 and 9
    idx, weight = b.active(s)
    assert idx.dtype == np.int64 and weight.dtype == np.float64
    assert idx.tolist() == [[1, 14], [3, 15], [1, 11], [0, 9]]
    assert (weight == 1.0).all()
    phi = b.features(s)
    assert phi.shape == (4, 18) and (phi.sum(axis=1) == 2).all()
    assert phi[0, 1] == phi[0, 14] == 1.0


def test_tilings_are_displaced_asymmetrically():
    """Sutton & Barto 2018 §9.5.4: tiling t moves t * (1, 3) / T tile widths (mod 1)."""
    b = TileBasis((0.0, 0.0), (1.0, 1.0), (4, 4), tilings=4)
    np.testing.assert_array_equal(b._offset, [[0, 0], [0.25, 0.75], [0.5, 0.5],
                                              [0.75, 0.25]])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6) | st.just(np.nan), min_size=2, max_size=2),
       st.integers(1, 6), st.integers(1, 6), st.integers(1, 9))
def test_every_state_activates_one_tile_per_tiling(point, bx, bv, tilings):
    b = TileBasis((-1.0, -2.0), (1.0, 2.0), (bx, bv), tilings)
    idx, weight = b.active(np.array([point, [0.0, 0.0]]))
    assert idx.shape == weight.shape == (2, tilings)
    per_tiling = b.n_features // tilings
    assert ((idx >= 0) & (idx < b.n_features)).all()
    assert (idx // per_tiling == np.arange(tilings)).all()  # tiling t's own block


def test_bad_tile_settings_are_one_line_parameter_errors():
    for kw, field in (({"tilings": 0}, "tilings"), ({"bins": (3,)}, "bins"),
                      ({"bins": (0, 3)}, "bins"), ({"high": (1.0, -1.0)}, "low")):
        args = {"low": (0.0, 0.0), "high": (1.0, 1.0), "bins": (3, 3), "tilings": 2, **kw}
        with pytest.raises(ParameterError, match=field) as err:
            TileBasis(**args)
        assert "\n" not in str(err.value)


def test_a_ridge_penalty_that_is_not_positive_is_a_one_line_parameter_error():
    basis = TileBasis((0.0,), (1.0,), (2,), 2)
    s = np.array([[0.2], [0.7]])
    for ridge in (-1e-6, 0.0, float("nan")):
        with pytest.raises(ParameterError, match="ridge") as err:
            ridge_fit(basis, s, np.ones(2), ridge=ridge)
        assert "\n" not in str(err.value)
    assert ridge_fit(basis, s, np.ones(2), ridge=1e-3).shape == (basis.n_features,)


def test_bases_round_trip_through_their_data_and_compare_by_value():
    tab = TabularBasis((0.0, -1.0), (1.0, 1.0), (3, 4))
    tiles = TileBasis((0.0, -1.0), (1.0, 1.0), (3, 4), 4)
    linear = BASES["linear"]((0.0, -1.0), (1.0, 1.0))
    groups = BASES["group_tiles"]((0.0, -1.0, 0.0), (1.0, 1.0, 2.0), (3, 4, 2), 4,
                                  ((0, 2), (1,)))
    assert set(BASES) == {"tabular", "tiles", "linear", "group_tiles"}
    for basis in (tab, tiles, linear, groups):
        back = basis_from_data(basis.to_data())
        assert back == basis and type(back) is type(basis)
    assert tiles != TileBasis((0.0, -1.0), (1.0, 1.0), (3, 4), 8) and tab != tiles
    old = {k: v for k, v in tab.to_data().items() if k != "kind"}  # saved before kinds
    assert basis_from_data(old) == tab


def test_alg_6_5_on_the_tabular_basis_is_still_the_per_cell_mean():
    basis = TabularBasis((0.0, 0.0), (1.0, 1.0), (3, 3))
    rng = np.random.default_rng(0)
    s, a = rng.uniform(0, 1, (200, 2)), rng.normal(size=(200, 2))
    np.testing.assert_array_equal(linearize_policy(basis, s, a),
                                  cell_means(basis.index(s), a, basis.n_features))


def test_alg_6_5_on_tiles_recovers_a_linear_function_within_a_tile_width():
    basis = TileBasis((0.0, -1.0), (1.0, 1.0), (8, 8), 8)
    slope = np.array([0.3, -0.5])
    centers = basis.centers()
    assert centers.shape == (64 * 64, 2)
    theta = linearize_policy(basis, centers, (centers @ slope)[:, None])
    s = np.random.default_rng(1).uniform((0.0, -1.0), (1.0, 1.0), (2000, 2))
    error = np.abs(LinearPolicy(basis, theta).act(s)[:, 0] - s @ slope)
    width = np.abs(slope) * np.array([1.0, 2.0]) / 8  # one tile's change of the function
    assert error.max() < width.sum(), error.max()


@pytest.mark.parametrize("basis", [TabularBasis((0.0, -1.0), (1.0, 1.0), (3, 4)),
                                   TileBasis((0.0, -1.0), (1.0, 1.0), (3, 4), 4)])
def test_linear_policies_on_either_basis_save_and_load(tmp_path, basis):
    rng = np.random.default_rng(2)
    theta = rng.normal(size=(basis.n_features, 1))
    critic = {"w": rng.normal(size=(basis.n_features, 1)), "v": rng.normal(size=basis.n_features)}
    policy = LinearPolicy(basis, theta, critic)
    save_policy(tmp_path / "p.joblib", policy)
    back = load_policy(tmp_path / "p.joblib")
    assert isinstance(back, LinearPolicy) and back.basis == basis
    assert back.to_data()["type"] == f"linear_{basis.kind}"
    s = rng.uniform((0.0, -1.0), (1.0, 1.0), (50, 2))
    np.testing.assert_array_equal(back.act(s), policy.act(s))
    np.testing.assert_array_equal(back.critic["v"], critic["v"])
    idx, weight = basis.active(s)  # mu(s) = sum_i weight_i theta[idx_i]
    np.testing.assert_allclose(policy.act(s)[:, 0], (weight * theta[idx, 0]).sum(axis=1))


def test_an_old_tabular_policy_without_a_basis_kind_loads(tmp_path):
    from armrl.io.artifacts import save_artifact

    basis = TabularBasis((0.0,), (1.0,), (2,))
    data = {"type": "linear_tabular", "basis": {"low": [0.0], "high": [1.0], "bins": [2]},
            "theta": np.array([[0.5], [-0.5]])}
    save_artifact(tmp_path / "old.joblib", data, kind="policy")
    back = load_policy(tmp_path / "old.joblib")
    assert back.basis == basis and back.act(np.array([[0.9]])).tolist() == [[-0.5]]


def test_each_basis_kind_declares_its_settings_once_and_every_one_has_an_option():
    """settings_of reads a kind's own settings from its class; each is a field of the
    learner's and FQI's parameters (their command-line option), and make_basis builds
    every kind from the resolved settings alone."""
    import dataclasses

    from armrl.envs import make_env
    from armrl.rl.basis import BASES, SETTINGS, make_basis, settings_of
    from armrl.rl.params import DPGParams, FQIParams

    assert settings_of("tiles") == {"tilings": 8} and settings_of("tabular") == {}
    for params in (DPGParams, FQIParams):
        assert set(SETTINGS) <= {f.name for f in dataclasses.fields(params)}
    env = make_env("arm")
    for kind in BASES:
        cfg = DPGParams(basis=kind).resolve(env)
        basis = make_basis(cfg)
        assert basis.kind == kind and set(settings_of(kind)) <= set(cfg)
        assert all(getattr(basis, name) == cfg[name] for name in settings_of(kind))


@settings(max_examples=50, deadline=None)
@given(hnp.arrays(np.float64, (7, 3), elements=st.floats(-10, 10)))
def test_the_linear_basis_is_a_constant_and_the_clipped_normalised_state(s):
    from armrl.rl.basis import LinearBasis, basis_from_data

    basis = LinearBasis((-1.0, 0.0, 2.0), (1.0, 4.0, 3.0))
    idx, weight = basis.active(s)
    assert basis.n_features == basis.n_active == 4
    assert (idx == np.arange(4)).all() and (weight[:, 0] == 1).all()
    assert (np.abs(weight) <= 1).all()
    inside = (s >= basis.low) & (s <= basis.high)
    z = (s - np.array([0.0, 2.0, 2.5])) / np.array([1.0, 2.0, 0.5])
    np.testing.assert_allclose(weight[:, 1:][inside], z[inside])
    np.testing.assert_array_equal(basis.features(s), weight)
    assert basis_from_data(basis.to_data()) == basis


def test_a_linear_policy_linearised_onto_the_linear_basis_is_recovered():
    from armrl.rl.basis import LinearBasis
    from armrl.rl.policies import linearize_policy

    basis = LinearBasis((0.0, -2.0), (1.0, 2.0))
    states = basis.centers()
    actions = 0.3 + 0.2 * basis.features(states)[:, 1:2] - 0.1 * basis.features(states)[:, 2:]
    theta = linearize_policy(basis, states, actions)
    np.testing.assert_allclose(theta[:, 0], [0.3, 0.2, -0.1], atol=1e-4)


# -- tile coding over groups of dimensions -------------------------------------------------

def test_group_tiles_by_hand():
    """Group (x, z) has 3 x 3 tiles (2 bins + 1, one tiling), group (y,) 3 more after them:
    (0.3, 0.6) is tile (0, 1) = 1, y = 0.8 is tile 1 of its group: 9 + 1."""
    basis = GroupTileBasis((0, 0, 0), (1, 1, 1), (2, 2, 2), tilings=1, groups=((0, 2), (1,)))
    idx, weight = basis.active(np.array([[0.3, 0.8, 0.6]]))
    assert idx.tolist() == [[1, 10]] and weight.tolist() == [[1.0, 1.0]]
    assert basis.n_features == 12 and basis.n_active == 2 and basis.clamp_divisor == 1


@pytest.mark.parametrize("groups", [((0, 1, 2),), ((0, 2), (1,)), ()])
def test_each_group_is_the_tile_coding_of_its_dimensions(groups):
    low, high, bins = (0.0, -1.0, -2.0), (1.0, 1.0, 2.0), (3, 4, 5)
    basis = GroupTileBasis(low, high, bins, 4, groups)
    s = np.random.default_rng(0).uniform(-2.5, 2.5, (50, 3))  # outside the box too
    idx, _ = basis.active(s)
    first = 0
    for j, g in enumerate(basis.groups or [(i,) for i in range(3)]):
        part = TileBasis(tuple(low[i] for i in g), tuple(high[i] for i in g),
                         tuple(bins[i] for i in g), 4)
        np.testing.assert_array_equal(idx[:, 4 * j:4 * j + 4], part.active(s[:, list(g)])[0]
                                      + first)
        first += part.n_features
    assert first == basis.n_features
    if len(basis.groups) == 1:  # one group of every dimension: the tile basis itself
        assert basis.n_features == TileBasis(low, high, bins, 4).n_features


def test_group_tiles_values_are_the_sum_over_their_active_rows():
    basis = GroupTileBasis((0.0,) * 4, (1.0,) * 4, (4,) * 4, 3, ((0, 2), (1, 3)))
    rng = np.random.default_rng(1)
    table = rng.standard_normal((2 * basis.n_features, 3))
    s = rng.uniform(0, 1, (20, 4))
    offset = rng.integers(0, 2, 20) * basis.n_features
    idx, _ = basis.active(s)
    want = table[offset[:, None] + idx].sum(axis=1)
    np.testing.assert_allclose(linear_values(basis, table, s, offset), want, rtol=1e-12)
    assert basis.features(s).sum(axis=1).tolist() == [6.0] * 20


@pytest.mark.parametrize("groups", [((0,), (0, 1)), ((0,),), ((0, 1), (2,))])
def test_groups_that_are_not_a_partition_are_refused(groups):
    with pytest.raises(ParameterError, match="exactly one group") as err:
        GroupTileBasis((0.0, 0.0), (1.0, 1.0), (2, 2), 2, groups)
    assert "\n" not in str(err.value)


def test_the_reach_task_learns_on_its_axes_groups():
    from armrl.envs import make_env
    from armrl.rl.params import DPGParams

    env = make_env("reach", goal=(0.06, 0.03, -0.02))
    cfg = DPGParams().resolve(env)
    basis = make_basis(cfg)
    assert cfg["basis"] == "group_tiles" and cfg["shaping"] == "potential"
    assert basis.groups == ((0, 3), (1, 4), (2, 5)) and basis.n_features == 3 * 8 * 81
    arm = DPGParams().resolve(make_env("arm"))
    assert "shaping" not in arm and "basis_groups" not in arm  # the arm's settings as before


def test_an_action_reads_only_its_groups_tiles_and_learns_nothing_elsewhere():
    basis = GroupTileBasis((0.0,) * 4, (1.0,) * 4, (2,) * 4, 2, ((0, 2), (1, 3)), (0, 1))
    mask = basis.action_mask(2)
    half = basis.n_features // 2  # two groups of 2 x 3 x 3 tiles each
    assert mask[:half, 0].all() and not mask[half:, 0].any()
    assert mask[half:, 1].all() and not mask[:half, 1].any()
    assert basis_from_data(basis.to_data()) == basis
    assert GroupTileBasis((0.0,) * 2, (1.0,) * 2, (2, 2), 2).action_mask(2) is None
    with pytest.raises(ParameterError, match="one per action"):
        basis.action_mask(3)
    with pytest.raises(ParameterError, match="action_groups"):
        GroupTileBasis((0.0,) * 2, (1.0,) * 2, (2, 2), 2, ((0,), (1,)), (0, 2))


def test_reach_learners_keep_theta_zero_outside_each_axis_group():
    from armrl.envs import make_env
    from armrl.rl.learn import learn
    from armrl.rl.params import LearnParams

    env = make_env("reach", goal=(0.06, 0.03, -0.02))
    res = learn(env, LearnParams(learners=3, cycles=3, eval_episodes=1, final_episodes=1),
                np.random.default_rng(0))
    mask = res.basis.action_mask(3)
    assert res.basis.action_groups == (0, 1, 2)
    assert np.all(res.theta_final[:, ~mask] == 0.0) and np.any(res.theta_final[:, mask] != 0)


def test_linearizing_onto_action_groups_fits_each_action_on_its_own_tiles():
    """Alg. 6.5 on the group tiles: action k's weights are the ridge fit of its group's
    tiles alone, 0 on the others' (as the learner keeps them)."""
    basis = GroupTileBasis((0.0,) * 4, (1.0,) * 4, (3,) * 4, 2, ((0, 2), (1, 3)), (0, 1))
    rng = np.random.default_rng(3)
    s = rng.uniform(0, 1, (400, 4))
    a = np.column_stack([np.sin(3 * s[:, 0]) + s[:, 2], s[:, 1] * s[:, 3]])
    theta = linearize_policy(basis, s, a)
    mask = basis.action_mask(2)
    assert np.all(theta[~mask] == 0.0)
    half = basis.n_features // 2
    for k, (g, rows) in enumerate((((0, 2), slice(0, half)), ((1, 3), slice(half, None)))):
        part = TileBasis((0.0, 0.0), (1.0, 1.0), (3, 3), 2)
        np.testing.assert_array_equal(theta[rows, k], ridge_fit(part, s[:, list(g)], a[:, k]))
    plain = GroupTileBasis((0.0,) * 4, (1.0,) * 4, (3,) * 4, 2, ((0, 2), (1, 3)))
    np.testing.assert_array_equal(linearize_policy(plain, s, a), ridge_fit(plain, s, a))
