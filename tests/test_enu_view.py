"""The REP-103 view for tools (enu_view, launch argument view:=true): read back from a
recorded bag with the independent rosbags reader, every ENU/FLU value equals the NED/FRD
one it shows, converted; /tf and /tf_static chain to the odometry's NED/FRD pose; a late
subscriber gets /tf_static; and the conversions themselves on known attitudes."""

import math

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage

from auv_bringup.run import run_scenario
from auv_bringup.scenario import load_scenario
from auv_common import frames, interfaces
from auv_common.ros_io import SENSOR, qos_for
from auv_guidance.ilos import (ImprovedILOS, ImprovedILOSGains, PathFrame, TrackingErrors,
                               los_point)
from domains import domain_for


def rotation(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize('euler,expected', [
    # north: ENU yaw +90
    ((0.0, 0.0, 0.0), (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))),
    # east: yaw 0
    ((0.0, 0.0, math.pi / 2), (0.0, 0.0, 0.0, 1.0)),
])
def test_headings_in_enu(euler, expected):
    assert np.allclose(frames.attitude_enu_flu(*euler), expected, atol=1e-12)


def test_nose_up_and_starboard_down_in_enu():
    # Pitch 10 deg nose up, roll 20 deg starboard down (NED/FRD): in ENU the nose points
    # up, and FLU's left axis points up too.
    R = rotation(frames.attitude_enu_flu(math.radians(20.0), math.radians(10.0), 0.3))
    assert R[:, 0][2] == pytest.approx(math.sin(math.radians(10.0)))
    assert R[:, 1][2] > 0.3


def test_los_point_of_the_improved_law_is_the_shifted_path():
    law = ImprovedILOS(ImprovedILOSGains(1.0, 0.02, 0.05, 6.0, 5.0, 2.0, 2.0),
                       alpha_hat=0.05, beta_hat=-0.1)
    errors = TrackingErrors(0.3, 1.2, -0.4, 0.0, 0.0, 0.0, 0.0, 1.0)
    frame = PathFrame(0.0, 0.4, 0.0, 0.0)
    out = law.step(errors, frame, 0.0)
    target = np.array([10.0, -5.0, 8.0])
    los = los_point(errors, frame, out.reference, target, law.look_ahead)
    t, n = np.array([math.cos(0.4), math.sin(0.4), 0.0]), np.array([-math.sin(0.4),
                                                                   math.cos(0.4), 0.0])
    want = target + (0.3 + 5.0) * t + (-5.0 * -0.1) * n + np.array([0, 0, 6.0 * 0.05])
    assert np.allclose(los, want, atol=1e-12)


def pose_matrix(translation, q):
    """The 4x4 homogeneous transform of a translation and a quaternion (x, y, z, w)."""
    out = np.eye(4)
    out[:3, :3] = rotation(q)
    out[:3, 3] = translation
    return out


def tf_matrix(t):
    """The 4x4 transform of a geometry_msgs/TransformStamped (child in parent)."""
    tr, q = t.transform.translation, t.transform.rotation
    return pose_matrix([tr.x, tr.y, tr.z], [q.x, q.y, q.z, q.w])


def assert_tf_chain_is_the_ned_pose(static, dynamic, odometry):
    """world_ned -> base_link_frd through the tf tree, (world_enu -> world_ned)^-1
    (world_enu -> base_link) (base_link -> base_link_frd), equals the odometry's pose."""
    by_child = {t.child_frame_id: t for t in static}
    assert {(t.header.frame_id, t.child_frame_id) for t in static} == {
        ('world_enu', 'world_ned'), ('base_link', 'base_link_frd')}
    assert (dynamic.header.frame_id, dynamic.child_frame_id) == ('world_enu', 'base_link')
    chain = (np.linalg.inv(tf_matrix(by_child['world_ned'])) @ tf_matrix(dynamic)
             @ tf_matrix(by_child['base_link_frd']))
    p, q = odometry.pose.pose.position, odometry.pose.pose.orientation
    assert np.allclose(chain, pose_matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w]), atol=1e-9)


def test_tf_is_the_odometry_pose_and_tf_static_reaches_a_late_subscriber(launcher, ros_node):
    namespace = '/tf_view'
    launcher.start('auv_bringup', 'enu_view', name='tf_view', remaps={'__ns': namespace})
    # Late: subscribe only once the view's /tf_static publisher is up (it published at
    # start, before anyone subscribed).
    assert ros_node.spin_until(
        lambda: ros_node.count_publishers(interfaces.TF_STATIC.name) > 0, 60.0)
    static, dynamic = [], []
    ros_node.create_subscription(TFMessage, interfaces.TF_STATIC.name, static.append,
                                 qos_for(interfaces.TF_STATIC))
    ros_node.create_subscription(TFMessage, interfaces.TF.name, dynamic.append,
                                 qos_for(interfaces.TF))
    assert ros_node.spin_until(lambda: static, 30.0), 'no /tf_static for a late subscriber'
    assert len(static[0].transforms) == 2
    for t in static[0].transforms:
        tr = t.transform.translation
        assert (tr.x, tr.y, tr.z) == (0.0, 0.0, 0.0)
    # A vehicle at a pose with every angle non-zero: /tf carries it, at its stamp.
    odometry = Odometry()
    odometry.header.frame_id, odometry.child_frame_id = 'world_ned', 'base_link_frd'
    odometry.header.stamp.sec, odometry.header.stamp.nanosec = 12, 300_000_000
    p = odometry.pose.pose.position
    p.x, p.y, p.z = 40.0, -12.5, 7.25
    x, y, z, w = frames.euler_to_quaternion(0.2, -0.1, 2.5)
    odometry.pose.pose.orientation = Quaternion(x=x, y=y, z=z, w=w)
    pub = ros_node.create_publisher(Odometry, f'{namespace}/{interfaces.ODOMETRY.name}', SENSOR)
    assert ros_node.until_answered(lambda: pub.publish(odometry), lambda: dynamic, 60.0)
    (transform,) = dynamic[0].transforms
    assert (transform.header.stamp.sec, transform.header.stamp.nanosec) == (12, 300_000_000)
    tr = transform.transform.translation
    assert np.allclose([tr.x, tr.y, tr.z], [-12.5, 40.0, -7.25], atol=1e-12)
    assert_tf_chain_is_the_ned_pose(static[0].transforms, transform, odometry)


def read_bag(bag_dir):
    store = get_typestore(Stores.ROS2_JAZZY)
    topics = {}
    with Reader(bag_dir) as reader:
        for connection, _, raw in reader.messages():
            topics.setdefault(connection.topic, []).append(
                store.deserialize_cdr(raw, connection.msgtype))
    return topics


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_recorded_enu_topics_equal_the_ned_ones(tmp_path):
    path = tmp_path / 'view.yaml'
    path.write_text(yaml.safe_dump({'/**/runner': {'ros__parameters': {
        'name': 'view', 'duration': 8.0, 'view': True}}}))
    result = run_scenario(load_scenario(path), tmp_path, domain_for('enu-view'),
                          progress=False)
    assert result.ok, result.message
    bag = read_bag(result.bag_dir)
    ned = {ns(m.header.stamp): m for m in bag['/auv/odometry']}
    enu = {ns(m.header.stamp): m for m in bag['/auv/enu/odometry']}
    # The view and the recorder are best effort (a viewer may drop): on a loaded machine
    # either drops samples, and the recorder misses the view's first ones until it has
    # matched the view's publisher (the 8 s run takes about a second). So: every ENU
    # message is one of the run's instants, and each recorded with its NED one equals it.
    instants = {k * 100_000_000 for k in range(81)}
    assert set(enu) <= instants
    common = sorted(set(enu) & set(ned))
    assert len(common) >= 20, (len(enu), len(ned))
    for stamp in common:
        m, n = enu[stamp], ned[stamp]
        assert m.header.frame_id == 'world_enu' and m.child_frame_id == 'base_link'
        p, q = n.pose.pose.position, n.pose.pose.orientation
        pe, qe = m.pose.pose.position, m.pose.pose.orientation
        assert np.allclose([pe.x, pe.y, pe.z], [p.y, p.x, -p.z], atol=1e-12)
        R_ned = rotation((q.x, q.y, q.z, q.w))
        R_enu = rotation((qe.x, qe.y, qe.z, qe.w))
        # Body axes: forward is forward, left is minus starboard, up is minus down.
        for flu, frd in (([1, 0, 0], [1, 0, 0]), ([0, 1, 0], [0, -1, 0]), ([0, 0, 1], [0, 0, -1])):
            assert np.allclose(R_enu @ flu, frames.ned_to_enu(R_ned @ frd), atol=1e-9)
        t, te = n.twist.twist, m.twist.twist
        assert np.allclose([te.linear.x, te.linear.y, te.linear.z, te.angular.x, te.angular.y,
                            te.angular.z], [t.linear.x, -t.linear.y, -t.linear.z,
                                            t.angular.x, -t.angular.y, -t.angular.z], atol=1e-12)
    # /tf: one transform per recorded instant, the ENU odometry's pose; through
    # /tf_static (recorded once, latched) the chain gives back the NED/FRD pose.
    assert bag.get('/tf_static'), 'no /tf_static in the bag'
    # Latched: one message with both transforms (a reader may get it again on rematch).
    tf_static = bag['/tf_static'][-1]
    assert all(m.transforms == tf_static.transforms for m in bag['/tf_static'])
    tf = {ns(m.transforms[0].header.stamp): m.transforms[0] for m in bag['/tf']}
    assert all(len(m.transforms) == 1 for m in bag['/tf'])
    assert set(tf) <= instants
    with_tf = sorted(set(tf) & set(ned))
    assert len(with_tf) >= 20, (len(tf), len(ned))
    for stamp in with_tf:
        assert_tf_chain_is_the_ned_pose(tf_static.transforms, tf[stamp], ned[stamp])
        if stamp in enu:
            pose, tr = enu[stamp].pose.pose, tf[stamp].transform
            assert [tr.translation.x, tr.translation.y, tr.translation.z, tr.rotation.x,
                    tr.rotation.y, tr.rotation.z, tr.rotation.w] == [
                pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
                pose.orientation.y, pose.orientation.z, pose.orientation.w]
    # (Heading north is ENU yaw +90 deg: test_headings_in_enu.)
    # The path, point by point.
    (path_ned,), (path_enu,) = bag['/auv/path'], bag['/auv/enu/path']
    assert path_enu.header.frame_id == 'world_enu' and len(path_enu.poses) == len(path_ned.poses)
    for a, b in zip(path_ned.poses, path_enu.poses):
        pa, pb = a.pose.position, b.pose.position
        assert np.allclose([pb.x, pb.y, pb.z], [pa.y, pa.x, -pa.z], atol=1e-12)
    # Markers: the vehicle at its ENU pose, the target and the LOS point at the ENU
    # positions of the messages they are stamped with.
    targets = {ns(m.header.stamp): m.pose.pose.position for m in bag['/auv/target']}
    internals = {ns(m.header.stamp): dict(zip(m.name, m.position))
                 for m in bag['/auv/guidance/internals']}
    vehicle = {stamp: m.pose.pose.position for stamp, m in ned.items()}
    seen, checked = set(), {0: 0, 1: 0, 2: 0}
    for array in bag['/auv/enu/markers']:
        for mk in array.markers:
            stamp, position = ns(mk.header.stamp), mk.pose.position
            got = [position.x, position.y, position.z]
            assert mk.header.frame_id == 'world_enu'
            seen.add(mk.id)
            source = {0: vehicle, 1: targets, 2: internals}.get(mk.id, {})
            if stamp not in source:     # its NED message not recorded (best effort)
                continue
            if mk.id == 2:
                los = internals[stamp]
                assert np.allclose(got, [los['los_y'], los['los_x'], -los['los_z']], atol=1e-12)
            else:
                p = source[stamp]
                assert np.allclose(got, [p.y, p.x, -p.z], atol=1e-12)
            checked[mk.id] += 1
    assert seen == {0, 1, 2, 3} and min(checked.values()) >= 20, checked
