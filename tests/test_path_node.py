"""The path node as a process: lockstep inputs from the test node, outputs compared with
the core VirtualTarget stepped directly; the latched path and completion."""

import collections
import math
import time

import numpy as np
import pytest

from auv_common import frames, interfaces
from auv_common.ros_io import (fill_odometry, fill_twist, ns_to_stamp, qos_for,
                               read_named_vector, stamp_to_ns)
from auv_path.waypoint_path import build_path
from auv_path.virtual_target import VirtualTarget

WAYPOINTS = [0.0, 0.0, 2.0, 6.0, 0.0, 2.0, 6.0, 6.0, 4.0]
TYPES = ['line', 'line']
RADIUS, SPACING, K1, K2 = 2.0, 0.25, 0.1, 0.2
PERIOD_NS = 100_000_000


def test_path_node_follows_the_core_and_completes(launcher, ros_node):
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry, Path
    from sensor_msgs.msg import JointState

    proc = launcher.start('auv_path', 'path', parameters={
        'path.waypoints': WAYPOINTS, 'path.segment_types': TYPES,
        'path.fillet_radius': RADIUS, 'path.sample_spacing': SPACING,
        'target.k1': K1, 'target.k2': K2})
    targets, errors, complete = collections.defaultdict(list), {}, []
    ros_node.create_subscription(Odometry, '/auv/' + interfaces.TARGET.name,
                                 lambda m: targets[stamp_to_ns(m.header.stamp)].append(m),
                                 qos_for(interfaces.TARGET))
    ros_node.create_subscription(JointState, '/auv/' + interfaces.PATH_ERRORS.name,
                                 lambda m: errors.__setitem__(stamp_to_ns(m.header.stamp), m),
                                 qos_for(interfaces.PATH_ERRORS))
    ros_node.create_subscription(
        JointState, '/auv/' + interfaces.PATH_COMPLETE.name,
        lambda m: complete.append((read_named_vector(m, interfaces.PATH_COMPLETE_FIELDS)[0][0]
                                   == 1.0, stamp_to_ns(m.header.stamp), m)),
        qos_for(interfaces.PATH_COMPLETE))
    from diagnostic_msgs.msg import DiagnosticArray
    statuses = []
    ros_node.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 lambda m: statuses.extend(m.status),
                                 qos_for(interfaces.DIAGNOSTICS))
    pub_odom = ros_node.create_publisher(Odometry, '/auv/' + interfaces.ODOMETRY.name,
                                         qos_for(interfaces.ODOMETRY))
    pub_water = ros_node.create_publisher(TwistStamped, '/auv/' + interfaces.WATER_VELOCITY.name,
                                          qos_for(interfaces.WATER_VELOCITY))

    path = build_path(WAYPOINTS, TYPES, RADIUS)

    def vehicle(k):
        # Near the path, ahead of the target by 1 m, off it by 0.3 m and 0.5 m, heading
        # 0.1 rad off the tangent, u_r = 1 m/s.
        s = min(1.0 + 0.9 * k * PERIOD_NS * 1e-9, path.length)
        point = path.evaluate(s)
        eta = np.array([*(point.position + [0.0, 0.3, 0.5]), 0.01, point.theta + 0.02,
                        point.psi + 0.1])
        nu = np.array([0.95, -0.05, 0.0, 0.0, 0.0, 0.0])
        nu_r = np.array([1.0, 0.02, -0.01, 0.0, 0.0, 0.0])
        return eta, nu, nu_r

    def publish(k):
        eta, nu, nu_r = vehicle(k)
        stamp = ns_to_stamp(k * PERIOD_NS)
        pub_water.publish(fill_twist(TwistStamped(), stamp, nu_r))
        pub_odom.publish(fill_odometry(Odometry(), stamp, eta, nu))   # odometry last

    # Discovery: re-publish t_0 until the node answers (as the plant does).
    deadline = time.monotonic() + 60.0
    while not (0 in errors and 0 in targets) and time.monotonic() < deadline:
        publish(0)
        ros_node.spin_until(lambda: 0 in errors and 0 in targets, timeout=0.2)
    assert 0 in errors and 0 in targets, f'no answer from the path node ({proc.describe_exit()})'

    core = VirtualTarget(path, K1, K2)
    worst = 0.0
    k, last_ns = 0, None
    while True:
        ns = k * PERIOD_NS
        if k > 0:
            publish(k)
            if k == 5:
                publish(2)        # a stale instant must be ignored
        assert ros_node.spin_until(lambda: ns in errors and ns in targets, timeout=30.0), \
            f'no output for step {k}'
        eta, nu, nu_r = vehicle(k)
        expected = core.step(eta, nu_r, 0.0 if last_ns is None else (ns - last_ns) * 1e-9)
        last_ns = ns
        msg = targets[ns][0]
        assert msg.header.frame_id == frames.WORLD_FRAME
        assert msg.child_frame_id == frames.PATH_FRAME
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        _, theta, psi = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
        worst = max(worst, np.max(np.abs([p.x, p.y, p.z] - expected.position)),
                    abs(theta - expected.theta_F), abs(math.sin(psi - expected.psi_F)),
                    abs(msg.twist.twist.linear.x - expected.u_F),
                    abs(msg.twist.twist.angular.y - expected.q_F),
                    abs(msg.twist.twist.angular.z - expected.r_F))
        values, rates = read_named_vector(errors[ns], interfaces.PATH_ERROR_FIELDS)
        want = [*expected.errors, expected.s, expected.d_x_hat, expected.u_F,
                expected.segment, expected.path_length]
        worst = max(worst, np.max(np.abs(values - want)))
        worst = max(worst, abs(rates[interfaces.PATH_ERROR_FIELDS.index('s')] - expected.u_F))
        if expected.complete:
            break
        k += 1
        assert k < 400, 'the target never reached the end'
    assert worst < 1e-9
    assert 80 < k < 120    # ~11.4 m at about 1.1 m/s
    # Each instant is answered once; t_0 may be answered again while discovery repeats it,
    # and then with the same outputs (republished, not computed again).
    assert all(len(msgs) == 1 for ns, msgs in targets.items() if ns != 0), \
        'an instant was answered twice'
    first = targets[0][0].pose.pose.position
    assert all((m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z) ==
               (first.x, first.y, first.z) for m in targets[0])
    assert ros_node.spin_until(lambda: complete and complete[-1][0], timeout=30.0)
    assert not complete[0][0] and [c[0] for c in complete].count(True) == 1
    # The vehicle is within target.end_band when the target reaches the end: complete at
    # that instant, stamped with it; the vehicle's distance to the end then.
    _, stamp_ns, msg = complete[-1]
    assert stamp_ns == k * PERIOD_NS
    distance = read_named_vector(msg, interfaces.PATH_COMPLETE_FIELDS)[0][1]
    eta = vehicle(k)[0]
    assert distance == pytest.approx(np.linalg.norm(eta[:3] - path.position(path.length)),
                                     abs=1e-9)

    # A late subscriber still gets the path (transient local).
    paths = []
    ros_node.create_subscription(Path, '/auv/' + interfaces.PATH.name, paths.append,
                                 qos_for(interfaces.PATH))
    assert ros_node.spin_until(lambda: paths, timeout=30.0)
    poses = paths[0].poses
    assert paths[0].header.frame_id == frames.WORLD_FRAME
    assert len(poses) == len(path.sample_arc_lengths(SPACING))
    xyz = np.array([[q.pose.position.x, q.pose.position.y, q.pose.position.z] for q in poses])
    np.testing.assert_allclose(xyz[0], WAYPOINTS[:3], atol=1e-12)
    np.testing.assert_allclose(xyz[-1], WAYPOINTS[-3:], atol=1e-12)
    chords = np.sum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))
    assert chords <= path.length and chords > path.length * (1 - 1e-3)

    # 'path complete' is logged once.
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        with open(proc.log_path, encoding='utf-8') as log:
            text = log.read()
        if 'path complete' in text:
            break
        time.sleep(0.1)
    assert text.count('path complete') == 1
    # ... saying both facts: where the vehicle is (about 0.6 m from the end point)
    distance = float(np.linalg.norm(expected.errors[:3]))
    assert 0.5 < distance < 1.0
    assert (f'the vehicle reached the end: {distance:.2f} m from it, within the 3 m band '
            '(target.end_band)') in text
    # and on /diagnostics
    assert ros_node.spin_until(lambda: any(
        {v.key: v.value for v in st.values}.get('vehicle_within_end_band') == 'true'
        for st in statuses), timeout=30.0)
    # 2 m fillets are tighter than the vehicle turns: warned at start (path.feasibility)
    assert 'path.feasibility: corner at waypoint 2 (6, 0, 2)' in text


def test_path_node_refuses_an_infeasible_path(launcher):
    proc = launcher.start('auv_path', 'path', name='infeasible_path', parameters={
        'path.waypoints': WAYPOINTS, 'path.segment_types': TYPES,
        'path.fillet_radius': RADIUS, 'path.feasibility': 'refuse'})
    proc.popen.wait(20.0)
    assert proc.poll() == 2
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    assert 'path.feasibility: refuse' in text and 'turn radius of 2.00 m' in text


def test_path_node_refuses_a_degenerate_path(launcher):
    proc = launcher.start('auv_path', 'path', name='bad_path', parameters={
        'path.waypoints': [0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        'path.segment_types': ['line', 'line'], 'path.fillet_radius': 10.0})
    proc.popen.wait(20.0)
    assert proc.poll() == 2
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    assert 'waypoint 2' in text and 'too sharp' in text


def test_path_node_fits_the_path_to_the_vehicle_and_says_so(launcher, ros_node):
    """path.fit_to_vehicle with refuse: the 2 m fillets grow to 1.5 x 6.59 m over
    ground in the default path.feasibility_current (0.283 + 0.05 m/s), so the node
    starts; the log and /diagnostics name each change; the latched path is the fitted
    one (its length that of build_path with 13.183 m fillets)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Path
    waypoints = [0.0, 0.0, 2.0, 40.0, 0.0, 2.0, 40.0, 40.0, 2.0]
    statuses, paths = [], []
    ros_node.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 lambda m: statuses.extend(m.status),
                                 qos_for(interfaces.DIAGNOSTICS))
    ros_node.create_subscription(Path, '/auv/' + interfaces.PATH.name, paths.append,
                                 qos_for(interfaces.PATH))
    proc = launcher.start('auv_path', 'path', name='fitted_path', parameters={
        'path.waypoints': waypoints, 'path.segment_types': TYPES,
        'path.fillet_radius': RADIUS, 'path.feasibility': 'refuse',
        'path.fit_to_vehicle': True, 'path.sample_spacing': SPACING})
    change = 'path.fillet_radius 2 -> 13.183 m'
    assert ros_node.spin_until(lambda: any(
        change in {v.key: v.value for v in st.values}.get('fit_to_vehicle', '')
        for st in statuses), timeout=60.0)
    assert ros_node.spin_until(lambda: paths, timeout=30.0)
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    assert f'path.fit_to_vehicle: {change}' in text
    assert 'path.fit_to_vehicle: corner at waypoint 2 (40, 0, 2): turn radius 2.00 m -> ' \
           '13.18 m' in text
    assert 'path.feasibility:' not in text and proc.poll() is None   # no warning
    assert ('path.fit_to_vehicle: fitted over ground in a 0.333 m/s current '
            '(path.feasibility_current 0.283 m/s + margin 0.05 m/s)') in text
    assert ("checked against the vehicle at u_rd = 1 m/s with a fin at 13.6 deg: turn "
            'radius >= 6.04 m') in text and "(the model's steady states (vehicle.*))" in text
    xyz = np.array([[q.pose.position.x, q.pose.position.y, q.pose.position.z]
                    for q in paths[-1].poses])
    chords = np.sum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))
    fitted = build_path(waypoints, TYPES, 13.183)
    assert chords == pytest.approx(fitted.length, rel=1e-3)
    assert abs(chords - build_path(waypoints, TYPES, RADIUS).length) > 1.0
