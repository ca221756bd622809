"""Frame conventions at the boundary: odometry quaternion <-> Euler angles, J1, and the
NED/FRD <-> ENU/FLU conversions of auv_common.frames (used by REP-103 tools)."""

import math

import numpy as np
import pytest

from auv_common import frames
from auv_common.ros_io import fill_odometry, ns_to_stamp, read_odometry

ANGLES = [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-1.0, 0.8, -2.5), (2.9, -1.3, 3.0),
          (0.1, 0.05, -3.1)]


def quaternion_matrix(x, y, z, w):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize('angles', ANGLES)
def test_quaternion_is_the_rotation_j1_and_round_trips(angles):
    q = frames.euler_to_quaternion(*angles)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
    np.testing.assert_allclose(quaternion_matrix(*q), frames.rotation_matrix(*angles), atol=1e-12)
    np.testing.assert_allclose(frames.quaternion_to_euler(*q), angles, atol=1e-12)


def test_j1_maps_body_forward_to_heading():
    # psi = 90 deg (east), level: body x points east in NED; body z stays down.
    J1 = frames.rotation_matrix(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(J1 @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(J1 @ [0, 0, 1], [0, 0, 1], atol=1e-15)
    # Nose up (theta > 0): body x has a negative (upward) NED z component.
    assert (frames.rotation_matrix(0.0, 0.2, 0.0) @ [1, 0, 0])[2] < 0.0


def test_bad_quaternion_is_rejected():
    with pytest.raises(ValueError, match='unit quaternion'):
        frames.quaternion_to_euler(0.0, 0.0, 0.0, 2.0)


def test_ned_enu_and_frd_flu():
    np.testing.assert_allclose(frames.ned_to_enu([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_allclose(frames.ned_to_enu(frames.ned_to_enu([1.0, 2.0, 3.0])), [1, 2, 3])
    np.testing.assert_allclose(frames.frd_to_flu([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    np.testing.assert_allclose(frames.frd_to_flu(frames.frd_to_flu([1.0, 2.0, 3.0])), [1, 2, 3])


@pytest.mark.parametrize('angles', ANGLES)
def test_attitude_in_enu_flu_is_consistent(angles):
    """A body vector mapped to the world gives the same physical vector either way."""
    R_ned = frames.rotation_matrix(*angles)
    R_enu = frames.rotation_ned_frd_to_enu_flu(R_ned)
    v_frd = np.array([0.7, -0.3, 0.2])
    np.testing.assert_allclose(R_enu @ frames.frd_to_flu(v_frd), frames.ned_to_enu(R_ned @ v_frd),
                               atol=1e-12)
    np.testing.assert_allclose(R_enu @ R_enu.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R_enu) == pytest.approx(1.0)
    # Heading in ENU (counter-clockwise from east) = pi/2 - psi.
    if abs(angles[1]) < 1.0:
        forward = R_enu @ [1.0, 0.0, 0.0]
        yaw_enu = math.atan2(forward[1], forward[0])
        assert math.cos(yaw_enu - (math.pi / 2 - angles[2])) == pytest.approx(1.0)


@pytest.mark.parametrize('angles', ANGLES)
def test_odometry_round_trip(angles):
    from nav_msgs.msg import Odometry
    eta = np.array([1.0, -2.0, 3.5, *angles])
    nu = np.array([1.2, 0.1, -0.05, 0.01, -0.02, 0.03])
    msg = fill_odometry(Odometry(), ns_to_stamp(1_500_000_000), eta, nu)
    assert (msg.header.frame_id, msg.child_frame_id) == ('world_ned', 'base_link_frd')
    eta2, nu2 = read_odometry(msg)
    np.testing.assert_allclose(eta2, eta, atol=1e-12)
    np.testing.assert_array_equal(nu2, nu)
    msg.child_frame_id = 'base_link'
    with pytest.raises(ValueError, match='base_link_frd'):
        read_odometry(msg)
