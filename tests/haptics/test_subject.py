"""The simulated person: physically consistent, reproducible, and behaving like Meyer's subjects."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from armrl.errors import ParameterError
from armrl.haptics.kinematics import forward_kinematics
from armrl.haptics.subject import (
    GOAL_HALF_WIDTH,
    PEN_MASS,
    Person,
    SubjectModel,
    draw_person,
    simulate_trial,
)

MODEL = SubjectModel()
PERSON = Person(reaction_median=0.25, fitts_a=MODEL.fitts_a, fitts_b=MODEL.fitts_b)


def trial(goal=0.0792, k=1.5, seed=0, model=MODEL, person=PERSON):
    return simulate_trial(goal, k, person, np.random.default_rng(seed), model)


@pytest.fixture(scope="module")
def far_fast():
    return trial(goal=0.1081, k=0.0, seed=3)


def test_same_seed_same_trial():
    a, b = trial(seed=7), trial(seed=7)
    np.testing.assert_array_equal(a.dq, b.dq)
    np.testing.assert_array_equal(a.truth["f"], b.truth["f"])
    assert not np.array_equal(a.dq, trial(seed=8).dq)


def test_log_is_regular_1khz_with_a_button_step(far_fast):
    assert far_fast.t[0] == 0.0
    np.testing.assert_allclose(np.diff(far_fast.t), 1e-3)
    b = far_fast.button
    assert b[0] == 0 and b[-1] == 1
    assert np.all(np.diff(b) >= 0)  # pressed once, held
    press = np.flatnonzero(b)[0]
    assert far_fast.t[press] == pytest.approx(far_fast.events["button_time"], abs=1e-3)


def test_truth_is_physically_consistent(far_fast):
    tr = far_fast.truth
    # position is the integral of velocity (fine grid subsampled; trapezoid on 1 kHz ~ 1e-6 m)
    x = cumulative_trapezoid(tr["xdot"], tr["t"], initial=0.0)
    assert np.abs(x - tr["x"]).max() < 1e-5
    # acceleration: the fine-grid derivative (the 1 kHz difference is within 1 % of it)
    scale = np.abs(tr["xddot"]).max()
    np.testing.assert_allclose(np.gradient(tr["xdot"], tr["t"]), tr["xddot"], atol=0.01 * scale)
    # applied force compensates the resistance: f = m*xddot + k*xdot (here k = 0)
    np.testing.assert_allclose(tr["f"], PEN_MASS * tr["xddot"])
    # the joint angles are the inverse kinematics of the pen position
    q = np.column_stack([tr["q1"], tr["q2"], tr["q3"]])
    p = np.column_stack([tr["x"], tr["y"], tr["z"]])
    np.testing.assert_allclose(forward_kinematics(q), p, atol=1e-12)


def test_applied_force_includes_the_resistance():
    tr = trial(k=3.0).truth
    np.testing.assert_allclose(tr["f"], PEN_MASS * tr["xddot"] + 3.0 * tr["xdot"])


def test_pen_starts_at_home_at_rest_and_waits_for_the_reaction_delay(far_fast):
    onset = far_fast.events["onset"]
    before = far_fast.t < onset
    assert 0.1 < onset < 0.5
    assert np.all(far_fast.truth["x"][before] == 0.0)
    assert np.all(far_fast.dq[before] == 0.0)


def test_y_and_z_stay_near_zero_inside_the_walls(far_fast):
    for axis in ("y", "z"):
        assert np.abs(far_fast.truth[axis]).max() < 0.003
        assert far_fast.truth[axis][0] == 0.0


@pytest.mark.parametrize(("goal", "k"), [(0.1081, 0.0), (0.1081, 3.0), (0.0528, 3.0)])
def test_forces_and_speeds_stay_inside_the_simulator_bounds(goal, k):
    # the arm simulator clips f to [-1, 1] N and xdot to [-0.5, 0.5] m/s (docs/design.md §2.2)
    for seed in range(5):
        tr = trial(goal=goal, k=k, seed=seed).truth
        assert np.abs(tr["f"]).max() < 1.0
        assert np.abs(tr["xdot"]).max() < 0.5
        assert -0.02 < tr["x"].min() and tr["x"].max() < 0.15


@pytest.mark.parametrize("k", [0.0, 3.0])
def test_a_hasty_person_is_held_to_the_force_and_speed_limits(k):
    hasty = Person(reaction_median=0.2, fitts_a=0.02, fitts_b=0.02)
    quiet = replace(MODEL, motor_noise=0.0)  # without noise the limits hold exactly
    for seed in range(3):
        tr = trial(goal=0.1081, k=k, seed=seed, model=quiet, person=hasty).truth
        force = np.abs(tr["f"]).max() / MODEL.peak_force
        speed = np.abs(tr["xdot"]).max() / MODEL.peak_speed
        assert force <= 1.001 and speed <= 1.001
        # the case tests something: a limit nearly binds (free arm: speed; resisted: force)
        assert (speed if k == 0 else force) > 0.9


def test_sensor_readings_integrate_to_the_joint_angles(far_fast):
    q = cumulative_trapezoid(far_fast.dq, far_fast.t, axis=0, initial=0.0)
    assert np.abs(q - far_fast.q).max() < 2e-3  # rad; a few slots of 1.6e-4 rad


def test_button_is_pressed_when_stopped_in_or_near_the_target():
    for seed in range(5):
        tr = trial(seed=seed)
        press = np.flatnonzero(tr.button)[0]
        assert abs(tr.truth["xdot"][press]) < 0.01
        assert abs(tr.truth["x"][press] - 0.0792) < 3 * GOAL_HALF_WIDTH


def test_a_miss_triggers_a_corrective_submovement_that_lands_in_the_target():
    # without scatter or noise, a reach aimed at the centre lands there: no correction;
    # one that falls 30 % short misses (by 24 mm), then 30 % of 24 mm short (7 mm) misses
    # again, and the second correction (2 mm short) lands in the target
    exact = replace(MODEL, scatter_base=0.0, scatter_slope=0.0, motor_noise=0.0, undershoot=0.0)
    short = replace(exact, undershoot=0.3)
    assert trial(model=exact).events["corrections"] == 0
    tr = trial(model=short)
    assert tr.events["corrections"] == 2
    press = np.flatnonzero(tr.button)[0]
    assert abs(tr.truth["x"][press] - 0.0792) == pytest.approx(0.3**3 * 0.0792, rel=1e-3)


def test_endpoint_scatter_grows_with_distance():
    no_fix = replace(MODEL, max_corrections=0)
    spread = {}
    for goal in (0.0528, 0.1081):
        ends = []
        for seed in range(30):
            tr = trial(goal=goal, k=0.0, seed=seed, model=no_fix)
            ends.append(tr.truth["x"][np.flatnonzero(tr.button)[0]] - goal)
        spread[goal] = np.std(ends)
    assert spread[0.1081] > 1.3 * spread[0.0528]


def test_motor_noise_is_signal_dependent_zero_at_rest():
    # with the multiplicative noise alone the pen is exactly still before the onset and at the end
    tr = trial(model=replace(MODEL, wall_noise=0.0))
    press = np.flatnonzero(tr.button)[0]
    assert np.all(tr.truth["f"][tr.t < tr.events["onset"]] == 0.0)
    assert tr.truth["xdot"][press] == pytest.approx(0.0, abs=1e-12)


def test_people_differ_around_the_population():
    people = [draw_person(MODEL, np.random.default_rng(s)) for s in range(50)]
    a = np.array([p.fitts_a for p in people])
    assert a.std() > 0 and abs(np.median(a) / MODEL.fitts_a - 1) < 0.1


@pytest.mark.parametrize("bad", [{"fitts_b": 0.0}, {"max_corrections": -1},
                                 {"muscle_taus": ()}, {"reaction_median": "slow"}])
def test_model_refuses_bad_parameters_naming_the_field(bad):
    with pytest.raises(ParameterError, match=next(iter(bad))):
        SubjectModel(**bad)


# -- reaching to a goal point (the reach task) ---------------------------------------------

POINT = (0.06, 0.03, -0.02)


def test_a_goal_of_one_coordinate_is_the_1d_trial():
    """The same random draws in the same order: a list [g] gives the float goal's trial."""
    a, b = trial(goal=0.0792, seed=4), trial(goal=[0.0792], seed=4)
    np.testing.assert_array_equal(a.dq, b.dq)
    assert a.truth.keys() == b.truth.keys()
    for name in a.truth:
        np.testing.assert_array_equal(a.truth[name], b.truth[name])


@pytest.mark.parametrize("goal", [POINT, POINT[:2], (0.1, -0.06, 0.05)])
def test_a_reach_to_a_point_stops_there_on_every_axis(goal):
    d = len(goal)
    for seed in range(4):
        tr = trial(goal=goal, k=1.5, seed=seed)
        t = tr.truth
        press = np.flatnonzero(tr.button)[0]
        at = np.array([t[a][press] for a in "xyz"[:d]])
        speed = np.linalg.norm([t[f"{a}dot"][press] for a in "xyz"[:d]])
        assert np.linalg.norm(at - goal) < 2 * GOAL_HALF_WIDTH and speed < 0.01
        # the applied force compensates the resistance on each of the goal's axes
        for axis, f in zip("xyz"[:d], ["f", "fy", "fz"], strict=False):
            np.testing.assert_allclose(t[f], PEN_MASS * t[f"{axis}ddot"] + 1.5 * t[f"{axis}dot"])
            assert np.abs(t[f]).max() < 1.0 and np.abs(t[f"{axis}dot"]).max() < 0.5
        # the joint angles are still the inverse kinematics of the pen
        q = np.column_stack([t["q1"], t["q2"], t["q3"]])
        np.testing.assert_allclose(forward_kinematics(q), np.column_stack(
            [t["x"], t["y"], t["z"]]), atol=1e-12)


def test_the_path_to_a_point_is_nearly_straight_and_only_free_axes_wobble():
    quiet = replace(MODEL, motor_noise=0.0, scatter_base=0.0, scatter_slope=0.0,
                    undershoot=0.0, wall_noise=0.0)
    t = trial(goal=POINT[:2], seed=1, model=quiet).truth
    p = np.column_stack([t["x"], t["y"]])
    direction = np.array(POINT[:2]) / np.linalg.norm(POINT[:2])
    off_line = p - np.outer(p @ direction, direction)
    assert np.abs(off_line).max() < 1e-9  # one straight minimum-jerk stroke, out and back
    assert np.all(t["z"] == 0.0)  # no wall noise: z stays home
    wobbly = trial(goal=POINT[:2], seed=1).truth
    assert 0 < np.abs(wobbly["z"]).max() < 0.003  # against the wall, as y and z in 1-D
    assert np.abs(trial(goal=POINT, seed=1).truth["z"]).max() > 0.015  # z is the goal's


def test_the_correction_aims_at_the_goal_point_in_space():
    short = replace(MODEL, scatter_base=0.0, scatter_slope=0.0, motor_noise=0.0,
                    undershoot=0.3)
    tr = trial(goal=POINT, model=short)
    assert tr.events["corrections"] == 2
    press = np.flatnonzero(tr.button)[0]
    miss = np.array([tr.truth[a][press] for a in "xyz"]) - POINT
    np.testing.assert_allclose(miss, -(0.3**3) * np.array(POINT), rtol=1e-3)
