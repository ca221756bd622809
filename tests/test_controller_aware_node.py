"""The autopilot node runs the actuator-aware BASMC with `-p law:=basmc_aware`: its
commands and internals equal the core stepped directly, stamped with their inputs."""

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_common.ros_io import (fill_odometry, ns_to_stamp, qos_for, read_named_vector,
                               read_odometry, seconds_to_ns, stamp_to_ns)
from auv_controller.autopilot import make_autopilot

from test_controller_node import PERIOD, autopilot_inputs, instant, send_instant


def test_node_runs_the_aware_law(launcher, ros_node):
    proc = launcher.start('auv_controller', 'autopilot', name='autopilot_aware',
                          parameters={'law': 'basmc_aware'})
    node = ros_node
    ns = interfaces.NAMESPACE + '/'
    pubs = autopilot_inputs(node, ns)
    wrenches, actuators, internals = [], [], []
    node.create_subscription(WrenchStamped, ns + interfaces.WRENCH_CMD.name, wrenches.append,
                             qos_for(interfaces.WRENCH_CMD))
    node.create_subscription(JointState, ns + interfaces.ACTUATOR_CMD.name, actuators.append,
                             qos_for(interfaces.ACTUATOR_CMD))
    node.create_subscription(JointState, ns + interfaces.AUTOPILOT_INTERNALS.name,
                             internals.append, qos_for(interfaces.AUTOPILOT_INTERNALS))
    assert node.spin_until(
        lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
        and node.count_publishers(ns + interfaces.AUTOPILOT_INTERNALS.name) > 0,
        timeout=60.0), f'autopilot did not come up: {proc.describe_exit()}'

    # t_0 until the node answers: its publishers then reach our subscriptions (that we see
    # them does not promise it); the first instant below is a re-send: the same outputs.
    assert node.until_answered(lambda: send_instant(pubs, 0),
                               lambda: wrenches and actuators and internals, period=5.0), \
        f'no answer: {proc.describe_exit()}'
    for received in (wrenches, actuators, internals):
        received.clear()
    params = node_defaults('autopilot')
    core = make_autopilot('basmc_aware', params, vehicle_from_parameters(params))
    for k in range(6):
        eta, nu, nu_r, ref = instant(k)
        count = len(internals)
        send_instant(pubs, k)
        assert node.spin_until(lambda: len(internals) > count and len(wrenches) > count
                               and len(actuators) > count, timeout=10.0), \
            f'no command for instant {k}: {proc.describe_exit()}'
        eta_read, _ = read_odometry(fill_odometry(Odometry(), ns_to_stamp(0), eta, nu))
        want = core.step(ref, eta_read, nu_r, 0.0 if k == 0 else PERIOD)
        w, a, i = wrenches[-1], actuators[-1], internals[-1]
        assert [stamp_to_ns(m.header.stamp) for m in (w, a, i)] == [seconds_to_ns(k * PERIOD)] * 3
        np.testing.assert_allclose([w.wrench.force.x, w.wrench.torque.y, w.wrench.torque.z],
                                   [want.X_tau, want.M_tau, want.N_tau], rtol=0, atol=1e-9)
        joints = dict(zip(a.name, zip(a.position, a.velocity)))
        np.testing.assert_allclose(
            [joints['propeller'][1], joints['stern_plane'][0], joints['rudder'][0]],
            [want.prop_speed, want.stern_plane, want.rudder], rtol=0, atol=1e-9)
        got, _ = read_named_vector(i, core.INTERNAL_FIELDS)
        np.testing.assert_allclose(got, [want.internals[f] for f in core.INTERNAL_FIELDS],
                                   rtol=0, atol=1e-9)
    # The law's own states moved (compensating signals, filters): not a trivial match.
    assert max(abs(want.internals[f]) for f in ('xi_psi', 'xi_theta', 'r_d', 'q_d')) > 1e-4
    assert proc.poll() is None
