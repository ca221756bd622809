"""The autopilot node as a process: its commands equal the core stepped directly, carry
the stamp of their inputs, and a re-sent instant (same stamp) is ignored."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.params import node_defaults, vehicle_from_parameters
from auv_common.ros_io import (fill_odometry, fill_twist, named_vector, ns_to_stamp, qos_for,
                               read_named_vector, read_odometry, seconds_to_ns, stamp_to_ns)
from auv_controller.autopilot import make_autopilot
from auv_common.reference import Reference

PERIOD = 0.1


def instant(k):
    """Vehicle eta, nu, nu_r and the reference at t_k: moderate errors, slowly changing."""
    t = k * PERIOD
    eta = np.array([t, -19.0, 5.0, 0.01, -0.05 + 0.01 * t, 0.1 - 0.02 * t])
    nu = np.array([1.1 + 0.005 * t, 0.02, -0.01, 0.0, 0.01, -0.02])
    nu_r = nu - np.array([0.1, -0.1, 0.0, 0.0, 0.0, 0.0])
    theta_F, psi_F = -0.1, 0.2 + 0.01 * t
    ref = Reference(u_rd=1.0, theta_ed=0.05 - 0.01 * t, psi_ed=-0.1, theta_d=theta_F + 0.05,
                    psi_d=psi_F - 0.1 / math.cos(theta_F), theta_e=eta[4] - theta_F,
                    psi_e=math.cos(theta_F) * (eta[5] - psi_F), theta_F=theta_F, psi_F=psi_F,
                    q_F=0.0, r_F=0.01 * math.cos(theta_F) if k < 3 else 0.0,
                    theta_ed_dot=-0.01, psi_ed_dot=0.0, theta_d_dot=0.0, psi_d_dot=0.01)
    return eta, nu, nu_r, ref


def autopilot_inputs(node, ns):
    """The test node's publishers of the autopilot's three inputs under `ns` ('/auv/')."""
    return {
        'odometry': node.create_publisher(Odometry, ns + interfaces.ODOMETRY.name,
                                          qos_for(interfaces.ODOMETRY)),
        'water': node.create_publisher(TwistStamped, ns + interfaces.WATER_VELOCITY.name,
                                       qos_for(interfaces.WATER_VELOCITY)),
        'reference': node.create_publisher(JointState, ns + interfaces.REFERENCE.name,
                                           qos_for(interfaces.REFERENCE)),
    }


def send_instant(pubs, k, reference_fields=interfaces.REFERENCE_FIELDS):
    """Publish instant k's odometry, water velocity and reference (with `reference_fields`)."""
    eta, nu, nu_r, ref = instant(k)
    stamp = ns_to_stamp(seconds_to_ns(k * PERIOD))
    pubs['odometry'].publish(fill_odometry(Odometry(), stamp, eta, nu))
    pubs['water'].publish(fill_twist(TwistStamped(), stamp, nu_r))
    values, rates = list(ref.values()), list(ref.rates())
    n = len(reference_fields)
    pubs['reference'].publish(named_vector(stamp, reference_fields, values[:n], rates[:n]))


@pytest.mark.parametrize('law_name', ['basmc', 'pid'])
def test_node_commands_equal_core_and_carry_stamp(launcher, ros_node, law_name):
    proc = launcher.start('auv_controller', 'autopilot', name=f'autopilot_{law_name}',
                          parameters={'law': law_name})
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
        and node.count_publishers(ns + interfaces.WRENCH_CMD.name) > 0
        and node.count_publishers(ns + interfaces.ACTUATOR_CMD.name) > 0
        and node.count_publishers(ns + interfaces.AUTOPILOT_INTERNALS.name) > 0,
        timeout=60.0), f'autopilot did not come up: {proc.describe_exit()}'

    def send(k, reference_fields=interfaces.REFERENCE_FIELDS):
        send_instant(pubs, k, reference_fields)

    # t_0 until the node answers: its publishers then reach our subscriptions (that we see
    # them does not promise it); the first instant below is a re-send: the same outputs.
    assert node.until_answered(lambda: send(0),
                               lambda: wrenches and actuators and internals, period=5.0), \
        f'no answer: {proc.describe_exit()}'
    for received in (wrenches, actuators, internals):
        received.clear()
    params = node_defaults('autopilot')
    core = make_autopilot(law_name, params, vehicle_from_parameters(params))
    # 2 re-sent at once: the same command again; 1 re-sent late: stale, 7 arrives with a
    # reference that lacks a field: rejected; both answered with the safe command, the
    # node lives on and computes 4 and 8 with dt = 0.
    sent = [0, 1, 2, 2, 3, 1, 4, 5, 6, 7, 8]
    done = []
    frozen = []
    # The commands expected so far: each step looks at the one it expects at its index, so
    # a command that should not have come (a second safe command, an answer to an instant
    # already done) shows as the wrong command there, at the next step, however late it
    # came: no window of silence is waited for.
    # Every command is a wrench_cmd and an actuator_cmd (one index for both); a law's
    # command (a step or its repeat) has its internals too, a safe command none.
    expected = expected_i = 0
    for k in sent:
        count, count_i = expected, expected_i
        if k == 7:
            send(k, interfaces.REFERENCE_FIELDS[:-1])
        else:
            send(k)
        if k != 7 and done and k == done[-1]:
            # The latest instant re-sent: the same command again, not a new step.
            assert node.spin_until(lambda: len(wrenches) > count and len(actuators) > count
                                   and len(internals) > count_i, timeout=10.0)
            assert wrenches[count] == wrenches[count - 1]
            assert actuators[count] == actuators[count - 1]
            expected += 1
            expected_i += 1
            continue
        if k == 7 or (done and k < done[-1]):
            # Rejected (a field missing) or stale (docs/faults.md): no step of the
            # law, the safe command (propeller stopped, fins neutral) stamped with the
            # newer of the message's stamp and the last instant; the next instant steps
            # with dt = 0 (integrators frozen over the fault).
            assert node.spin_until(lambda: len(wrenches) > count and len(actuators) > count,
                                   timeout=10.0)
            w = wrenches[count]
            assert stamp_to_ns(w.header.stamp) == seconds_to_ns(max(k, done[-1]) * PERIOD)
            assert stamp_to_ns(actuators[count].header.stamp) == stamp_to_ns(w.header.stamp)
            assert (w.wrench.force.x, w.wrench.torque.y, w.wrench.torque.z) == (0.0, 0.0, 0.0)
            frozen.append(k)
            expected += 1
            continue
        if k in done:
            continue      # no command: the next step finds its own at this index
        assert node.spin_until(lambda: len(wrenches) > count and len(actuators) > count
                               and len(internals) > count_i, timeout=10.0), \
            f'no command for instant {k}: {proc.describe_exit()}'
        eta, nu, nu_r, ref = instant(k)
        eta_read, _ = read_odometry(fill_odometry(Odometry(), ns_to_stamp(0), eta, nu))
        dt = 0.0 if not done or frozen else (k - done[-1]) * PERIOD
        frozen.clear()
        want = core.step(ref, eta_read, nu_r, dt)
        stamp = seconds_to_ns(k * PERIOD)
        w, a, i = wrenches[count], actuators[count], internals[count_i]
        assert [stamp_to_ns(m.header.stamp) for m in (w, a, i)] == [stamp] * 3, \
            f'instant {k}: command {count} is not its answer (one more came before it)'
        assert w.header.frame_id == 'base_link_frd'
        np.testing.assert_allclose(
            [w.wrench.force.x, w.wrench.force.y, w.wrench.force.z, w.wrench.torque.x,
             w.wrench.torque.y, w.wrench.torque.z],
            [want.X_tau, 0, 0, 0, want.M_tau, want.N_tau], rtol=0, atol=1e-9)
        assert list(a.name) == list(interfaces.ACTUATOR_JOINTS)
        joints = dict(zip(a.name, zip(a.position, a.velocity)))
        np.testing.assert_allclose(
            [joints['propeller'][1], joints['stern_plane'][0], joints['rudder'][0]],
            [want.prop_speed, want.stern_plane, want.rudder], rtol=0, atol=1e-9)
        values, _ = read_named_vector(i, core.INTERNAL_FIELDS)
        np.testing.assert_allclose(values, [want.internals[f] for f in core.INTERNAL_FIELDS],
                                   rtol=0, atol=1e-9)
        done.append(k)
        expected += 1
        expected_i += 1
    # A last instant proves the pipe live: its answer comes next, nothing before it.
    send(9)
    assert node.spin_until(lambda: len(wrenches) > expected, timeout=10.0)
    assert stamp_to_ns(wrenches[expected].header.stamp) == seconds_to_ns(9 * PERIOD)
    # eight instants and the probe, the re-sent answer, two safe commands
    assert len(wrenches) == 9 + 1 + 2
    # Fins inside their limits (and the BASMC's propeller; the PID's surge integrator
    # starts at 0, so its thrust is below 0 and clipped): the comparison covered the laws.
    inside = ('sat_X', 'sat_M', 'sat_N') if law_name == 'basmc' else ('sat_M', 'sat_N')
    assert all(want.internals[f] == 0 for f in inside)
    # The integrated states moved: the comparison covered the Euler advance too.
    moved = ('d_u_hat', 'd_r_hat', 'd_q_hat') if law_name == 'basmc' else ('I_u', 'I_theta',
                                                                          'I_psi')
    assert max(abs(want.internals[f]) for f in moved) > 1e-6
    assert proc.poll() is None


def test_parameter_services_follow_the_environment(launcher, ros_node, monkeypatch):
    """A node started by hand offers the parameter services (`ros2 param`); with
    AUV_PARAMETER_SERVICES=0 (what the runner sets unless runner.parameter_services) it
    offers none; any other value is refused with the variable named."""
    from auv_common import ros_io
    parameter_services = {'get_parameters', 'set_parameters', 'list_parameters',
                          'describe_parameters', 'get_parameter_types',
                          'set_parameters_atomically'}

    def services(name):
        return {s.rsplit('/', 1)[1] for s, _ in ros_node.get_service_names_and_types()
                if s.startswith(name + '/')}
    for value in ('1', '0'):
        launcher.env[ros_io.PARAMETER_SERVICES_ENV] = value
        proc = launcher.start('auv_controller', 'autopilot', name=f'autopilot{value}',
                              remaps={'__ns': f'/services{value}'})
        name = f'/services{value}/autopilot'
        if value == '1':
            assert ros_node.spin_until(lambda: services(name) >= parameter_services, 60.0), \
                (services(name), proc.describe_exit())
        else:
            # Its one other service (type description) seen, and its command publisher,
            # made after any parameter service would have been: the middleware announces
            # a participant's writers in the order they were made (the services' reply
            # writers among them), so every service it has is known by then.
            assert ros_node.spin_until(
                lambda: 'get_type_description' in services(name) and ros_node.count_publishers(
                    f'/services{value}/{interfaces.WRENCH_CMD.name}') > 0, 60.0), \
                proc.describe_exit()
            assert not services(name) & parameter_services, services(name)
    monkeypatch.setenv(ros_io.PARAMETER_SERVICES_ENV, 'yes')
    with pytest.raises(ros_io.ConfigError, match='AUV_PARAMETER_SERVICES must be 0 or 1'):
        ros_io.node_options()
    monkeypatch.setenv(ros_io.PARAMETER_SERVICES_ENV, '0')
    assert ros_io.node_options() == {'start_parameter_services': False}
