"""Slot-timing angular velocity sensors: crossings, quantised readings, decay, reversal."""

import numpy as np
import pytest

from armrl.haptics.sensors import (
    SlotEncoder,
    read_velocity,
    sense_joint_velocities,
    slot_crossings,
)

SLOT = 0.01


def test_slot_crossings_of_a_ramp_are_evenly_spaced():
    t = np.linspace(0, 1, 11)
    times, dirs = slot_crossings(t, 0.105 * t, SLOT)  # 0 -> 0.105 rad: boundaries 0.01 .. 0.10
    assert len(times) == 10
    np.testing.assert_allclose(times, np.arange(1, 11) * SLOT / 0.105)
    np.testing.assert_array_equal(dirs, 1.0)


def test_slot_crossings_of_a_reversal_count_both_ways():
    t = np.array([0.0, 1.0, 2.0])
    times, dirs = slot_crossings(t, np.array([0.005, 0.035, 0.005]), SLOT)
    np.testing.assert_array_equal(dirs, [1, 1, 1, -1, -1, -1])
    np.testing.assert_allclose(times[:3], [1 / 6, 1 / 2, 5 / 6])


def test_reading_of_a_constant_velocity_is_that_velocity():
    omega = 0.7
    encoder = SlotEncoder(slot_angle=1e-3, clock_hz=80e6, timeout=0.02)
    t = np.linspace(0, 1, 10_001)
    times, dirs = slot_crossings(t, omega * t, encoder.slot_angle)
    reads = np.arange(0.01, 1.0, 1e-3)
    # quantised to whole 80 MHz ticks: relative error below one tick per interval
    np.testing.assert_allclose(read_velocity(times, dirs, reads, encoder), omega, rtol=1e-5)


def test_reading_is_zero_before_two_crossings_and_after_the_timeout():
    encoder = SlotEncoder(slot_angle=SLOT, timeout=0.02)
    times, dirs = np.array([0.1, 0.2, 0.3]), np.ones(3)
    out = read_velocity(times, dirs, np.array([0.05, 0.15, 0.31, 0.35]), encoder)
    assert out[0] == 0.0 and out[1] == 0.0  # fewer than two crossings so far
    assert out[2] == pytest.approx(SLOT / 0.1)  # last interval 0.1 s
    assert out[3] == 0.0  # 50 ms since the last crossing > timeout


def test_reading_decays_once_the_joint_stops():
    encoder = SlotEncoder(slot_angle=SLOT, timeout=1.0)
    times, dirs = np.array([0.0, 0.01]), np.ones(2)
    out = read_velocity(times, dirs, np.array([0.015, 0.05]), encoder)
    assert out[0] == pytest.approx(SLOT / 0.01)
    assert out[1] == pytest.approx(SLOT / 0.04)  # travel time so far is longer than the interval


def test_reading_right_after_a_reversal_is_zero():
    encoder = SlotEncoder(slot_angle=SLOT, timeout=1.0)
    times, dirs = np.array([0.0, 0.1, 0.1001]), np.array([1.0, 1.0, -1.0])
    assert read_velocity(times, dirs, np.array([0.1002]), encoder)[0] == 0.0


def test_sensing_a_joint_at_rest_reads_zero():
    t = np.linspace(0, 1, 1001)
    q = np.tile([0.1, -0.2, 0.3], (len(t), 1))
    np.testing.assert_array_equal(sense_joint_velocities(t, q, t[::10], SlotEncoder()), 0.0)
