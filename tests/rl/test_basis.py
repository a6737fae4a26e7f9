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
