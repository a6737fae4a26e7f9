"""Minimum-jerk profiles, Fitts' law and the force-limited duration."""

import numpy as np
import pytest

from armrl.haptics.minjerk import (
    PEAK_ACCEL_SHAPE,
    PEAK_SPEED_SHAPE,
    effort_duration,
    fitts_duration,
    minimum_jerk_shape,
)


def test_minimum_jerk_shape_known_values():
    s, ds, dds = minimum_jerk_shape(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(ds, [0.0, 1.875, 0.0])
    np.testing.assert_allclose(dds, [0.0, 0.0, 0.0], atol=1e-12)


def test_minimum_jerk_derivatives_are_consistent_and_peaks_are_the_constants():
    u = np.linspace(0, 1, 100_001)
    s, ds, dds = minimum_jerk_shape(u)
    np.testing.assert_allclose(np.gradient(s, u), ds, atol=1e-6)
    np.testing.assert_allclose(np.gradient(ds, u), dds, atol=1e-3)
    assert ds.max() == pytest.approx(PEAK_SPEED_SHAPE, rel=1e-9)
    assert np.abs(dds).max() == pytest.approx(PEAK_ACCEL_SHAPE, rel=1e-8)


def test_minimum_jerk_is_at_rest_outside_its_interval():
    s, ds, dds = minimum_jerk_shape(np.array([-1.0, 2.0]))
    np.testing.assert_allclose(s, [0.0, 1.0])
    np.testing.assert_allclose(ds, 0.0)
    np.testing.assert_allclose(dds, 0.0)


def test_fitts_duration_shannon_form():
    assert fitts_duration(0.0108, 0.0108, 0.2, 0.1) == pytest.approx(0.3)  # log2(2) = 1 bit
    assert fitts_duration(-0.0324, 0.0108, 0.2, 0.1) == pytest.approx(0.4)  # 2 bits, sign ignored


@pytest.mark.parametrize("k", [0.0, 0.5, 3.0])
def test_effort_duration_keeps_the_planned_force_at_the_limit(k):
    d, m, limit = 0.1081, 0.0843, 0.6
    t = float(effort_duration(d, k, m, limit))
    # the bound used is exactly met ...
    bound = m * PEAK_ACCEL_SHAPE * d / t**2 + k * PEAK_SPEED_SHAPE * d / t
    assert bound == pytest.approx(limit, rel=1e-12)
    # ... and the true peak force of that reach is within it
    u = np.linspace(0, 1, 10_001)
    _, ds, dds = minimum_jerk_shape(u)
    force = m * d / t**2 * dds + k * d / t * ds
    assert np.abs(force).max() <= limit + 1e-12


def test_effort_duration_is_zero_for_no_movement():
    assert effort_duration(0.0, 3.0, 0.0843, 0.6) == 0.0
