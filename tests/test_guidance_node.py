"""The guidance node as a process: its reference equals the core stepped directly, and a
re-sent instant is not computed again: the latest one is answered with the same output
(the plant re-sends t_0 during discovery), an older one is ignored."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import frames, interfaces
from auv_common.ros_io import (fill_odometry, fill_twist, ns_to_stamp, qos_for,
                               read_named_vector, seconds_to_ns, stamp_to_ns)
from auv_guidance.error_rates import position_error_rate
from auv_guidance.ilos import PathFrame, TrackingErrors
from auv_guidance.laws import make_guidance
from auv_guidance.kinematic_loop import default_parameters
from auv_path.error_model import tracking_errors

PERIOD = 0.1


def instant(k):
    """Vehicle eta, nu, nu_r and the target (P_P, theta_F, psi_F, u_F, q_F, r_F) at t_k."""
    t = k * PERIOD
    eta = np.array([t, -19.0 + 0.1 * t, 5.8 - 0.05 * t, 0.01, -0.2 + 0.01 * t, 0.15 - 0.02 * t])
    nu = np.array([1.05, 0.12, -0.04, 0.0, 0.01, -0.02])
    nu_r = nu - np.array([0.1, -0.1, 0.0, 0.0, 0.0, 0.0])
    theta_F = -math.atan(1 / math.pi)
    target = (np.array([0.98 * t, -20.0, 5.0 + 0.3 * t]), theta_F, 0.05 * t, 1.0,
              0.0 if k < 3 else 0.02, 0.05 * math.cos(theta_F))
    return eta, nu, nu_r, target


def target_message(stamp, target):
    position, theta_F, psi_F, u_F, q_F, r_F = target
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.WORLD_FRAME
    msg.child_frame_id = frames.PATH_FRAME
    p = msg.pose.pose.position
    p.x, p.y, p.z = (float(v) for v in position)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = frames.euler_to_quaternion(0.0, theta_F, psi_F)
    msg.twist.twist.linear.x = u_F
    msg.twist.twist.angular.y = q_F
    msg.twist.twist.angular.z = r_F
    return msg


def guidance_inputs_publishers(node, ns):
    """The test node's publishers of the guidance's three inputs under `ns` ('/auv/')."""
    return {
        'odometry': node.create_publisher(Odometry, ns + interfaces.ODOMETRY.name,
                                          qos_for(interfaces.ODOMETRY)),
        'water': node.create_publisher(TwistStamped, ns + interfaces.WATER_VELOCITY.name,
                                       qos_for(interfaces.WATER_VELOCITY)),
        'target': node.create_publisher(Odometry, ns + interfaces.TARGET.name,
                                        qos_for(interfaces.TARGET)),
    }


def send_guidance_instant(pubs, k):
    """Publish instant k's odometry, water velocity and target."""
    eta, nu, nu_r, target = instant(k)
    stamp = ns_to_stamp(seconds_to_ns(k * PERIOD))
    pubs['odometry'].publish(fill_odometry(Odometry(), stamp, eta, nu))
    pubs['water'].publish(fill_twist(TwistStamped(), stamp, nu_r))
    pubs['target'].publish(target_message(stamp, target))


def expected_step(law, k, eta, nu, target, dt):
    position, theta_F, psi_F, u_F, q_F, r_F = target
    x_e, y_e, z_e, theta_e, psi_e = tracking_errors(eta, position, theta_F, psi_F)
    _, y_dot, z_dot = position_error_rate(eta, nu, position, theta_F, psi_F, u_F, q_F, r_F)
    return law.step(TrackingErrors(x_e, y_e, z_e, theta_e, psi_e, y_dot, z_dot, nu[0]),
                    PathFrame(theta_F, psi_F, q_F, r_F), dt)


@pytest.mark.parametrize('law_name', ['improved_ilos', 'classic_ilos'])
def test_node_reference_equals_core_and_ignores_duplicates(launcher, ros_node, law_name):
    proc = launcher.start('auv_guidance', 'guidance', name=f'guidance_{law_name}',
                          parameters={'law': law_name})
    node = ros_node
    ns = interfaces.NAMESPACE + '/'
    pubs = guidance_inputs_publishers(node, ns)
    references, internals = [], []
    node.create_subscription(JointState, ns + interfaces.REFERENCE.name, references.append,
                             qos_for(interfaces.REFERENCE))
    node.create_subscription(JointState, ns + interfaces.GUIDANCE_INTERNALS.name,
                             internals.append, qos_for(interfaces.GUIDANCE_INTERNALS))
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and node.count_publishers(ns + interfaces.REFERENCE.name) > 0,
                           timeout=60.0), f'guidance did not come up: {proc.describe_exit()}'

    def send(k):
        send_guidance_instant(pubs, k)

    # t_0 until the node answers: its publishers then reach our subscriptions (that we see
    # them does not promise it); the first instant below is a re-send: the same outputs.
    assert node.until_answered(lambda: send(0),
                               lambda: references and internals, period=5.0), \
        f'no answer: {proc.describe_exit()}'
    for received in (references, internals):
        received.clear()
    core = make_guidance(law_name, default_parameters())
    sent = [0, 1, 2, 2, 3, 1, 4, 5, 6]  # 2 re-sent at once: same answer; 1 late: ignored
    done = []
    resent = 0
    # The references expected so far: each step looks at its own at its index, so one
    # that should not have come (an answer to a late instant) is the wrong one there at
    # the next step, however late it came; no window of silence is waited for.
    expected = 0
    for k in sent:
        count = expected
        send(k)
        if done and k == done[-1]:
            assert node.spin_until(lambda: len(references) > count, timeout=10.0)
            assert references[count] == references[count - 1], \
                f'instant {k} re-sent was computed again'
            resent += 1
            expected += 1
            continue
        if done and k < done[-1]:
            continue      # ignored: the next step finds its own answer at this index
        assert node.spin_until(lambda: len(references) > count and len(internals) > count,
                               timeout=10.0), f'no reference for instant {k}'
        eta, nu, _, target = instant(k)
        dt = 0.0 if not done else (k - done[-1]) * PERIOD
        want = expected_step(core, k, eta, nu, target, dt)
        msg = references[count]
        assert stamp_to_ns(msg.header.stamp) == seconds_to_ns(k * PERIOD), \
            f'instant {k}: reference {count} is not its answer (one more came before it)'
        values, rates = read_named_vector(msg, interfaces.REFERENCE_FIELDS)
        np.testing.assert_allclose(values, want.reference.values(), rtol=0, atol=1e-9)
        np.testing.assert_allclose(rates, want.reference.rates(), rtol=0, atol=1e-9)
        values, rates = read_named_vector(internals[count], core.INTERNAL_FIELDS)
        np.testing.assert_allclose(values, want.internals, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rates, want.internal_rates, rtol=0, atol=1e-9)
        done.append(k)
        expected += 1
    # A last instant proves the pipe live: its answer comes next, nothing before it.
    send(7)
    assert node.spin_until(lambda: len(references) > expected, timeout=10.0)
    assert stamp_to_ns(references[expected].header.stamp) == seconds_to_ns(7 * PERIOD)
    assert len(references) == 7 + 1 + resent and resent == 1
    # The integrated states moved: the comparison covered the Euler advance too.
    assert abs(want.internals[0]) > 1e-6 or abs(want.internals[1]) > 1e-6
    assert proc.poll() is None
