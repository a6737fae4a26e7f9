import numpy as np
import pytest

from armrl.envs import Box
from armrl.errors import ParameterError


@pytest.mark.parametrize(("low", "high"), [
    ([0.0, 1.0], [1.0, 0.5]),  # low > high in one dimension
    ([0.0], [1.0, 2.0]),  # shapes differ
    ([np.nan], [1.0]),  # a bound that is not a number
])
def test_bad_bounds_are_a_parameter_error_naming_them(low, high):
    with pytest.raises(ParameterError, match=r"Box: low \[.*\] and high \[.*\]"):
        Box(low, high)


def test_a_box_samples_contains_and_clips():
    box = Box([-1.0, 0.0], [1.0, 0.0])
    s = box.sample(np.random.default_rng(0), 50)
    assert s.shape == (50, 2) and box.contains(s) and np.all(s[:, 1] == 0.0)
    np.testing.assert_array_equal(box.clip(np.array([5.0, -3.0])), [1.0, 0.0])
    assert not box.contains([2.0, 0.0]) and not box.contains([0.0, 0.0, 0.0])
