import pytest
from hypothesis import given
from hypothesis import strategies as st

from armrl.trees.threads import over_rows, row_blocks


def test_row_blocks_on_a_case_worked_by_hand():
    # 1000 rows in units of 256: 4 units, 2 jobs -> units 0-1 and 2-3
    assert row_blocks(1000, 2, 256) == [(0, 512), (512, 1000)]
    assert row_blocks(1000, 3, 256) == [(0, 256), (256, 512), (512, 1000)]
    assert row_blocks(100, 4, 256) == [(0, 100)]  # one unit: one block
    assert row_blocks(0, 2, 256) == []


@given(n=st.integers(0, 5000), n_jobs=st.integers(1, 8), unit=st.integers(1, 600))
def test_row_blocks_cover_the_rows_once_in_order_cut_at_units(n, n_jobs, unit):
    blocks = row_blocks(n, n_jobs, unit)
    assert [r for a, b in blocks for r in range(a, b)] == list(range(n))
    assert len(blocks) <= n_jobs
    assert all(a % unit == 0 for a, _ in blocks)


@pytest.mark.parametrize("n_jobs", [1, 2, 3])
def test_over_rows_fills_every_block(n_jobs):
    out = [None] * 1000

    def fill(a, b):
        out[a:b] = range(a, b)

    over_rows(fill, 1000, n_jobs, 100)
    assert out == list(range(1000))


@pytest.mark.parametrize("backend", ["loky", "threading"])
def test_threads_share_the_callers_arrays_under_any_active_joblib_backend(backend):
    """A pipeline runs its stages under joblib's Dask (or loky) backend, which nested
    Parallel calls inherit: the blocks must still run here, writing into the caller's
    arrays (they ran in other processes, and the forest's predictions came back as the
    uninitialised buffer)."""
    import joblib
    import numpy as np

    from armrl.trees import ForestParams, TreeParams, fit_forest, q_max

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(2000, 3))
    forest = fit_forest(X, X[:, 0] * X[:, 2], ForestParams(3, TreeParams(splitter="random")),
                        roles=("state", "state", "action"), seed=0)
    one, q1 = forest.predict(X, 1), q_max(forest, X[:, :2], [(-1.0, 1.0)])
    with joblib.parallel_config(backend=backend):
        np.testing.assert_array_equal(forest.predict(X, 2), one)
        np.testing.assert_array_equal(q_max(forest, X[:, :2], [(-1.0, 1.0)], n_jobs=2), q1)
