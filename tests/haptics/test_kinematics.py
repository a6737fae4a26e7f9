"""PHANToM kinematics (docs/design.md §4.1): hand-computed poses, Jacobian, inverse, workspace."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armrl.errors import ParameterError
from armrl.haptics.kinematics import (
    PhantomGeometry,
    cartesian_velocity,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    joint_velocity,
)

L1, L2 = 0.215, 0.170
# the task's workspace: x over the arm simulator's bounds, y and z inside the walls (and more)
X_RANGE, YZ_RANGE = (-0.02, 0.15), (-0.02, 0.02)
points = st.tuples(st.floats(*X_RANGE), st.floats(*YZ_RANGE), st.floats(*YZ_RANGE))
angles = st.tuples(*[st.floats(-0.7, 0.7)] * 3)


@pytest.mark.parametrize(("q", "p"), [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((np.pi / 2, 0.0, 0.0), (L1, 0.0, -L1)),  # base turned a quarter: r = l1 along x
    ((0.0, np.pi / 2, 0.0), (0.0, L1, -L1)),  # first link up: r = 0
    ((0.0, 0.0, np.pi / 2), (0.0, L2, L2)),  # second link horizontal: r = l1 + l2
])
def test_forward_kinematics_matches_hand_computed_poses(q, p):
    np.testing.assert_allclose(forward_kinematics(np.array(q)), p, atol=1e-15)


def test_forward_kinematics_uses_the_geometry():
    geometry = PhantomGeometry(l1=0.3, l2=0.1)
    np.testing.assert_allclose(forward_kinematics(np.array([0.0, 0.0, np.pi / 2]), geometry),
                               (0.0, 0.1, 0.1), atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(angles)
def test_jacobian_matches_central_finite_differences(q):
    q = np.array(q)
    h = 1e-6
    fd = np.column_stack([(forward_kinematics(q + h * e) - forward_kinematics(q - h * e)) / (2 * h)
                          for e in np.eye(3)])
    np.testing.assert_allclose(jacobian(q), fd, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(points)
def test_forward_of_inverse_is_identity_over_the_workspace(p):
    p = np.array(p)
    np.testing.assert_allclose(forward_kinematics(inverse_kinematics(p)), p, rtol=0, atol=1e-9)


def test_forward_of_inverse_on_a_dense_workspace_grid():
    grid = np.stack(np.meshgrid(np.linspace(*X_RANGE, 35), np.linspace(*YZ_RANGE, 9),
                                np.linspace(*YZ_RANGE, 9)), axis=-1).reshape(-1, 3)
    assert np.abs(forward_kinematics(inverse_kinematics(grid)) - grid).max() < 1e-9


@settings(max_examples=200, deadline=None)
@given(angles)
def test_inverse_of_forward_recovers_angles_on_the_home_branch(q):
    q = np.array(q)
    np.testing.assert_allclose(inverse_kinematics(forward_kinematics(q)), q, atol=1e-9)


def test_inverse_kinematics_of_home_is_zero_angles():
    np.testing.assert_allclose(inverse_kinematics(np.zeros(3)), np.zeros(3), atol=1e-15)


def test_inverse_kinematics_refuses_points_out_of_reach():
    with pytest.raises(ParameterError, match="out of the device's reach"):
        inverse_kinematics(np.array([0.0, 0.5, 0.0]))


@settings(max_examples=100, deadline=None)
@given(points, st.tuples(*[st.floats(-0.5, 0.5)] * 3))
def test_joint_velocity_inverts_cartesian_velocity(p, pdot):
    q = inverse_kinematics(np.array(p))
    dq = joint_velocity(q, np.array(pdot))
    np.testing.assert_allclose(cartesian_velocity(q, dq), pdot, atol=1e-12)


def test_kinematics_broadcast_over_leading_axes():
    q = np.random.default_rng(0).uniform(-0.5, 0.5, (4, 5, 3))
    assert forward_kinematics(q).shape == (4, 5, 3)
    assert jacobian(q).shape == (4, 5, 3, 3)
    np.testing.assert_allclose(jacobian(q)[2, 3], jacobian(q[2, 3]))


@pytest.mark.parametrize("bad", [{"l1": 0.0}, {"l2": -0.1}, {"l1": float("nan")}])
def test_geometry_refuses_non_positive_lengths(bad):
    with pytest.raises(ParameterError, match=next(iter(bad))):
        PhantomGeometry(**bad)
