"""Smooth motor / wall noise: unit standard deviation, smooth, reproducible."""

import numpy as np
import pytest

from armrl.haptics.noise import smooth_noise


def test_smooth_noise_has_unit_standard_deviation():
    y = smooth_noise(400_000, 1e-3, (0.03, 0.04), np.random.default_rng(0))
    assert y.std() == pytest.approx(1.0, rel=0.05)
    assert abs(y.mean()) < 0.05


def test_smooth_noise_is_smooth_at_the_filter_time_scale():
    y = smooth_noise(20_000, 1e-4, (0.03, 0.04), np.random.default_rng(1))
    # successive samples 0.1 ms apart barely differ (white noise would differ by ~1.4)
    assert np.abs(np.diff(y)).max() < 0.05


def test_smooth_noise_same_seed_same_values():
    a = smooth_noise(1000, 1e-3, (0.1,), np.random.default_rng(5))
    b = smooth_noise(1000, 1e-3, (0.1,), np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
