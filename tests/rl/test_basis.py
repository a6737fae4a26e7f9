import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ParameterError
from armrl.rl.basis import TabularBasis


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
    from armrl.rl.basis import cell_means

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
