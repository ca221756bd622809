"""Faults injected over DDS into the node processes (docs/faults.md): a non-finite or
stale message is not acted on; the autopilot commands its safe state (also when no
reference comes within safe.reference_timeout), says so on /diagnostics and in its log,
freezes its integrators and recovers when good messages return; the path and guidance
nodes report on /diagnostics; the plant ignores a non-finite command."""

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_common.ros_io import (fill_odometry, fill_twist, named_vector, ns_to_stamp, qos_for,
                               read_odometry, seconds_to_ns, stamp_to_ns)
from auv_controller.autopilot import make_autopilot
from test_controller_node import PERIOD, instant as state

NS = interfaces.NAMESPACE + '/'




def publishers(node, *topics):
    from auv_common.ros_io import msg_class
    return {t.name: node.create_publisher(msg_class(t.type), NS + t.name, qos_for(t))
            for t in topics}


def collect(node, topic, absolute=False):
    from auv_common.ros_io import msg_class
    got = []
    node.create_subscription(msg_class(topic.type), topic.name if absolute else NS + topic.name,
                             got.append, qos_for(topic))
    return got


def statuses(diagnostics, name):
    return [s for msg in diagnostics for s in msg.status if s.name == name]


def joints(msg):
    by = dict(zip(msg.name, zip(msg.position, msg.velocity)))
    return by['propeller'][1], by['stern_plane'][0], by['rudder'][0]


def test_autopilot_safe_state_diagnostics_and_recovery(launcher, ros_node):
    safe = {'safe.propeller': 20.0, 'safe.stern_plane': -0.1, 'safe.rudder': 0.05,
            'safe.wrench': [5.0, 0.0, -1.0], 'safe.reference_timeout': 0.6,
            'health_period': 0.3}
    proc = launcher.start('auv_controller', 'autopilot', parameters=safe)
    node = ros_node
    pubs = publishers(node, interfaces.ODOMETRY, interfaces.WATER_VELOCITY, interfaces.REFERENCE)
    actuators = collect(node, interfaces.ACTUATOR_CMD)
    wrenches = collect(node, interfaces.WRENCH_CMD)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and node.count_publishers(NS + 'actuator_cmd') > 0
                           and statuses(diagnostics, 'auv_controller/autopilot'),
                           timeout=60.0), f'autopilot did not come up: {proc.describe_exit()}'

    def send(k, odometry=True, water=True, reference=True, bad=None):
        eta, nu, nu_r, ref = state(k)
        stamp = ns_to_stamp(seconds_to_ns(k * PERIOD))
        if reference:
            values, rates = list(ref.values()), list(ref.rates())
            pubs['guidance/reference'].publish(
                named_vector(stamp, interfaces.REFERENCE_FIELDS, values, rates))
        if water:
            msg = fill_twist(TwistStamped(), stamp, nu_r)
            if bad == 'water':
                msg.twist.linear.x = float('inf')
            pubs['water_velocity'].publish(msg)
        # Odometry last: it makes the instant due for the safe state's watchdog, which
        # would answer it with a safe command if it ran before the reference came.
        if odometry:
            msg = fill_odometry(Odometry(), stamp, eta, nu)
            if bad == 'odometry':
                msg.pose.pose.position.z = float('nan')
            pubs['odometry'].publish(msg)

    answered = [0]   # the commands taken so far (after t_0's)

    def wait_command(n_before):
        # The command at the index the test expects next, not the newest: one that should
        # not have come (a second command for an instant) is then the wrong one here or
        # at the next look, however late it came; no window of silence is waited for.
        assert n_before == answered[0], f'{n_before} commands counted, {answered[0]} expected'
        assert node.spin_until(lambda: len(actuators) > n_before and len(wrenches) > n_before,
                               timeout=10.0), f'no command: {proc.describe_exit()}'
        answered[0] += 1
        return actuators[n_before], wrenches[n_before]

    params = node_defaults('autopilot')
    core = make_autopilot('basmc', params, vehicle_from_parameters(params))

    def core_step(k, dt):
        eta, nu, nu_r, ref = state(k)
        eta_read, _ = read_odometry(fill_odometry(Odometry(), ns_to_stamp(0), eta, nu))
        return core.step(ref, eta_read, nu_r, dt)

    def assert_law(k, dt):
        n = len(actuators)
        send(k)
        a, w = wait_command(n)
        want = core_step(k, dt)
        assert stamp_to_ns(a.header.stamp) == seconds_to_ns(k * PERIOD)
        np.testing.assert_allclose(joints(a), [want.prop_speed, want.stern_plane, want.rudder],
                                   rtol=0, atol=1e-9)
        assert len(actuators) == n + 1
        return want

    def assert_safe(n_before, stamp_k, reason):
        a, w = wait_command(n_before)
        assert len(actuators) == n_before + 1 and len(wrenches) == n_before + 1
        assert stamp_to_ns(a.header.stamp) == seconds_to_ns(stamp_k * PERIOD)
        assert stamp_to_ns(w.header.stamp) == seconds_to_ns(stamp_k * PERIOD)
        assert joints(a) == (20.0, -0.1, 0.05)
        assert (w.wrench.force.x, w.wrench.torque.y, w.wrench.torque.z) == (5.0, 0.0, -1.0)
        assert node.spin_until(lambda: any(
            s.level == DiagnosticStatus.ERROR and reason in s.message
            for s in statuses(diagnostics, 'auv_controller/autopilot')), timeout=5.0), \
            [s.message for s in statuses(diagnostics, 'auv_controller/autopilot')]

    def assert_recovered():
        assert node.spin_until(lambda: (statuses(diagnostics, 'auv_controller/autopilot')[-1].level
                                        == DiagnosticStatus.OK), timeout=5.0)

    # t_0 until the node answers: its publishers then reach our subscriptions (that we see
    # them does not promise it); assert_law(0) below is a re-send: the same outputs.
    assert node.until_answered(lambda: send(0), lambda: actuators and wrenches, period=5.0), \
        proc.describe_exit()
    actuators.clear()
    wrenches.clear()
    for k in range(4):
        first = assert_law(k, 0.0 if k == 0 else PERIOD)
    moved = first.internals['d_u_hat']
    assert abs(moved) > 1e-9

    # NaN in odometry at t = 0.4: the safe state, stamped 0.4 (the plant is waiting for it).
    n = len(actuators)
    send(4, bad='odometry')
    assert_safe(n, 4, 'odometry stamped 0.400 s rejected: odometry has non-finite values')
    # Inf in the water velocity at 0.5: still safe, a safe command for that instant too.
    n = len(actuators)
    send(5, bad='water')
    assert_safe(n, 5, 'water_velocity stamped 0.500 s rejected')
    # Good inputs at 0.6: the law again, its states frozen over 0.3 .. 0.6 (dt = 0).
    assert_law(6, 0.0)
    assert_recovered()
    # A stamp going backwards (odometry of 0.2 after 0.6): stale, safe, stamped 0.6.
    n = len(actuators)
    send(2, water=False, reference=False)
    assert_safe(n, 6, 'stale: stamped 0.200 s')
    assert_law(7, 0.0)
    assert_recovered()
    # A normal step after recovering integrates normally.
    assert_law(8, PERIOD)

    # No reference: the plant's odometry of 0.9 comes, no reference. On sim time the
    # timeout counts simulated s: while the clock stands (a lockstep plant waiting for
    # the command) twice the timeout of wall time is no fault; once /clock runs 0.7 s past
    # the last instant (a real-time plant) the safe state, stamped with the newest
    # odometry.
    # (The autopilot's own periodic statuses, one every 0.3 wall s, count the wall time
    # it has run since: five of them after the odometry came are 1.2 s at least.)
    n = len(actuators)
    seen = len(statuses(diagnostics, 'auv_controller/autopilot'))
    send(9, reference=False)
    assert node.spin_until(lambda: len(statuses(diagnostics, 'auv_controller/autopilot'))
                           >= seen + 5, timeout=30.0), proc.describe_exit()
    assert len(actuators) == n, 'the watchdog fired while simulated time stood still'
    assert all(s.level == DiagnosticStatus.OK
               for s in statuses(diagnostics, 'auv_controller/autopilot')[seen:])
    from rosgraph_msgs.msg import Clock
    clock = node.create_publisher(Clock, interfaces.CLOCK.name, qos_for(interfaces.CLOCK))
    assert node.until_answered(
        lambda: clock.publish(Clock(clock=ns_to_stamp(seconds_to_ns(1.5)))),
        lambda: len(actuators) > n, timeout=30.0, period=0.3), proc.describe_exit()
    assert_safe(n, 9, 'no new reference within 0.6 s of simulated time')
    # While safe for that reason, every newer odometry is answered with the safe command.
    n = len(actuators)
    send(10, reference=False)
    assert_safe(n, 10, 'no new reference')
    assert_law(11, 0.0)
    assert_recovered()
    # No reference and no newer odometry (a plant stopped at the end of a run, or being
    # stopped): no instant is due, so no reference is missing: said once at OK, no safe
    # state, no command.
    n = len(actuators)
    assert node.spin_until(lambda: any(
        s.level == DiagnosticStatus.OK and 'the simulated time stopped' in s.message
        and 'since t = 1.100 s' in s.message
        for s in statuses(diagnostics, 'auv_controller/autopilot')), timeout=10.0), \
        [s.message for s in statuses(diagnostics, 'auv_controller/autopilot')][-3:]
    assert not any(s.level == DiagnosticStatus.ERROR and 'last instant 1.100 s' in s.message
                   for s in statuses(diagnostics, 'auv_controller/autopilot'))
    assert len(actuators) == n, 'a safe command for no new instant'
    log = open(proc.log_path, encoding='utf-8').read()
    assert 'safe state: odometry stamped 0.400 s rejected' in log
    assert 'safe state left at t = 0.600 s' in log
    assert proc.poll() is None
    # The periodic status carries the counters.
    last = statuses(diagnostics, 'auv_controller/autopilot')[-1]
    values = {kv.key: kv.value for kv in last.values}
    assert values['safe'] == 'false' and int(values['safe_commands']) == 5
    assert int(values['faults']) >= 3


def test_path_and_guidance_reject_and_report(launcher, ros_node):
    """A NaN odometry at an instant: neither node computes it, both say so (WARN) on
    /diagnostics; the next good instant is computed and they report OK again."""
    path = launcher.start('auv_path', 'path', parameters={'health_period': 0.3})
    guidance = launcher.start('auv_guidance', 'guidance', parameters={'health_period': 0.3})
    node = ros_node
    pubs = publishers(node, interfaces.ODOMETRY, interfaces.WATER_VELOCITY)
    references = collect(node, interfaces.REFERENCE)
    targets = collect(node, interfaces.TARGET)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    assert node.spin_until(lambda: pubs['odometry'].get_subscription_count() >= 2
                           and statuses(diagnostics, 'auv_path/path')
                           and statuses(diagnostics, 'auv_guidance/guidance'),
                           timeout=60.0), (path.describe_exit(), guidance.describe_exit())

    def send(k, nan=False):
        eta = np.array([0.5 + 0.1 * k, -19.5, 5.5, 0.0, 0.3, 0.1])
        nu = np.array([1.0, 0.0, 0.05, 0.0, 0.0, 0.0])
        stamp = ns_to_stamp(seconds_to_ns(k * PERIOD))
        msg = fill_odometry(Odometry(), stamp, eta, nu)
        if nan:
            msg.twist.twist.angular.z = float('nan')
        pubs['water_velocity'].publish(fill_twist(TwistStamped(), stamp, nu))
        pubs['odometry'].publish(msg)

    # t_0 re-sent until the chain answers (as the plant does during discovery); answers
    # to the re-sends may still come: the instants after it are told by their stamps.
    assert node.until_answered(lambda: send(0), lambda: len(references) >= 1), \
        (path.describe_exit(), guidance.describe_exit())

    def after_t0(messages):
        return [m for m in messages if stamp_to_ns(m.header.stamp) != 0]

    send(1, nan=True)
    assert node.spin_until(lambda: any(
        s.level == DiagnosticStatus.WARN and 'odometry stamped 0.100 s rejected' in s.message
        for s in statuses(diagnostics, 'auv_path/path')), timeout=30.0)
    assert node.spin_until(lambda: any(
        s.level == DiagnosticStatus.WARN and 'odometry stamped 0.100 s rejected' in s.message
        for s in statuses(diagnostics, 'auv_guidance/guidance')), timeout=30.0)
    # The next good instant proves the pipe live: the first answers after t_0 are its own
    # (each node's writer delivers in order: an answer to 0.1 would come before them).
    send(2)
    assert node.spin_until(lambda: after_t0(references) and after_t0(targets), timeout=30.0)
    assert [stamp_to_ns(after_t0(m)[0].header.stamp) for m in (references, targets)] == \
        [seconds_to_ns(0.2)] * 2, 'a rejected instant was computed'
    for name in ('auv_path/path', 'auv_guidance/guidance'):
        def recovered():
            last = statuses(diagnostics, name)[-1]
            return last.level == DiagnosticStatus.OK and 'recovered at 0.200 s' in last.message
        assert node.spin_until(recovered, timeout=30.0), name
    assert path.poll() is None and guidance.poll() is None


def test_plant_ignores_a_non_finite_command_and_reports_it(launcher, ros_node):
    plant = launcher.start('auv_dynamics', 'plant', parameters={'step_timeout': 30.0})
    node = ros_node
    odometry = collect(node, interfaces.ODOMETRY)
    diagnostics = collect(node, interfaces.DIAGNOSTICS, absolute=True)
    pub = publishers(node, interfaces.ACTUATOR_CMD)['actuator_cmd']
    assert node.spin_until(lambda: odometry and pub.get_subscription_count() > 0,
                           timeout=60.0), plant.describe_exit()

    def command(prop):
        msg = JointState()
        msg.header.stamp = ns_to_stamp(0)
        msg.name = list(interfaces.ACTUATOR_JOINTS)
        msg.position = [0.0, 0.0, 0.0]
        msg.velocity = [prop, 0.0, 0.0]
        return msg

    pub.publish(command(float('nan')))
    assert node.spin_until(lambda: any(
        s.level == DiagnosticStatus.WARN and 'ignoring bad actuator_cmd' in s.message
        for s in statuses(diagnostics, 'auv_dynamics/plant')), timeout=30.0)
    # The good command proves the pipe live: the plant steps on it to 0.1 with a finite
    # state; had it stepped on the NaN, 0.1 would have come before (not finite), and the
    # good command (stamped 0, then behind t_k) would have been ignored.
    pub.publish(command(50.0))
    assert node.spin_until(lambda: stamp_to_ns(odometry[-1].header.stamp) == seconds_to_ns(0.1),
                           timeout=30.0)
    first = next(m for m in odometry if stamp_to_ns(m.header.stamp) != 0)
    eta, nu = read_odometry(first)
    assert np.isfinite(eta).all() and np.isfinite(nu).all(), 'advanced on a NaN command'
    assert plant.poll() is None
