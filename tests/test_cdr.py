"""auv_common.cdr reads the lockstep inputs' bytes as rclpy does: every field of random
Odometry, TwistStamped and JointState messages (strings of every length, empty and
unequal sequences) equals the rclpy message the bytes came from; truncated bytes and
other encapsulations are refused; ros_io.wire_reader hands the latter to rclpy."""

import array
import random

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from auv_common import cdr
from auv_common.ros_io import read_named_vector, read_odometry, read_twist, wire_reader


def assert_same(view, msg, path='msg'):
    """Every field of the rclpy message `msg` equals the view's, recursively."""
    if hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            assert_same(getattr(view, name), getattr(msg, name), f'{path}.{name}')
    elif isinstance(msg, (list, tuple, np.ndarray, array.array)):
        assert len(view) == len(msg), path
        for i, (a, b) in enumerate(zip(view, msg)):
            assert_same(a, b, f'{path}[{i}]')
    else:
        assert view == msg, f'{path}: {view!r} != {msg!r}'


def random_header(msg, rng):
    msg.header.stamp.sec = rng.randint(-3, 2**31 - 1)
    msg.header.stamp.nanosec = rng.randint(0, 999_999_999)
    msg.header.frame_id = 'f' * rng.randint(0, 9)


def random_odometry(rng):
    msg = Odometry()
    random_header(msg, rng)
    msg.child_frame_id = 'c' * rng.randint(0, 9)
    for part in (msg.pose.pose.position, msg.twist.twist.linear, msg.twist.twist.angular):
        part.x, part.y, part.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (rng.uniform(-1, 1) for _ in range(4))
    msg.pose.covariance = np.array([rng.random() for _ in range(36)])
    msg.twist.covariance = np.array([rng.random() for _ in range(36)])
    return msg


def random_twist(rng):
    msg = TwistStamped()
    random_header(msg, rng)
    for part in (msg.twist.linear, msg.twist.angular):
        part.x, part.y, part.z = (rng.uniform(-10, 10) for _ in range(3))
    return msg


def random_joint_state(rng):
    msg = JointState()
    random_header(msg, rng)
    n = rng.randint(0, 6)
    msg.name = ['j' * rng.randint(0, 8) for _ in range(n)]
    msg.position = [rng.uniform(-5, 5) for _ in range(rng.choice((0, n)))]
    msg.velocity = [rng.uniform(-5, 5) for _ in range(rng.choice((0, n, 3)))]
    msg.effort = [rng.uniform(-5, 5) for _ in range(rng.choice((0, 2)))]
    return msg


@pytest.mark.parametrize('make, read', [(random_odometry, cdr.odometry),
                                        (random_twist, cdr.twist_stamped),
                                        (random_joint_state, cdr.joint_state)])
def test_every_field_equals_rclpys(make, read):
    rng = random.Random(14)
    for _ in range(200):
        msg = make(rng)
        assert_same(read(serialize_message(msg)), msg)


def test_header_stamp_of_any_stamped_message():
    rng = random.Random(9)
    for make in (random_odometry, random_twist, random_joint_state):
        msg = make(rng)
        stamp = msg.header.stamp
        assert cdr.header_stamp_ns(serialize_message(msg)) == \
            stamp.sec * 1_000_000_000 + stamp.nanosec


def test_the_node_readers_give_the_same_values_from_either():
    rng = random.Random(3)
    odometry, twist, joints = random_odometry(rng), random_twist(rng), JointState()
    odometry.header.frame_id, odometry.child_frame_id = 'world_ned', 'base_link_frd'
    o = odometry.pose.pose.orientation
    o.x, o.y, o.z, o.w = 0.1, -0.2, 0.3, (1 - 0.01 - 0.04 - 0.09) ** 0.5
    twist.header.frame_id = 'base_link_frd'
    joints.name, joints.position, joints.velocity = ['a', 'b'], [1.5, -2.0], [0.25, 4.0]
    for a, b in zip(read_odometry(odometry),
                    read_odometry(cdr.odometry(serialize_message(odometry)))):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(read_twist(twist),
                                  read_twist(cdr.twist_stamped(serialize_message(twist))))
    for a, b in zip(read_named_vector(joints, ('b', 'a')),
                    read_named_vector(cdr.joint_state(serialize_message(joints)), ('b', 'a'))):
        np.testing.assert_array_equal(a, b)


def test_truncated_bytes_and_other_encapsulations_are_refused():
    data = serialize_message(random_odometry(random.Random(5)))
    for cut, what in ((3, 'no encapsulation header'), (60, 'truncated'), (400, 'truncated')):
        with pytest.raises(ValueError, match=what):
            cdr.odometry(data[:cut])
    with pytest.raises(ValueError, match='not plain CDR'):
        cdr.odometry(b'\x00\x07' + data[2:])
    names = serialize_message(JointState(name=['abcdef']))
    with pytest.raises(ValueError, match='beyond the end'):
        cdr.joint_state(names[:16])


def test_wire_reader_reads_its_types_and_leaves_the_others():
    msg = random_twist(random.Random(8))
    view = wire_reader(TwistStamped)(serialize_message(msg))
    assert_same(view, msg)
    from nav_msgs.msg import Path
    assert wire_reader(Path) is None
