"""The plant node as a real process, driven over DDS in lockstep by a test node, checked
against the plant core stepped directly with the same commands."""

import math

import numpy as np
import pytest
from rclpy.duration import Duration

from auv_common import interfaces as itf
from auv_common.params import (default_files, merge_parameter_files, parameters_for,
                               vehicle_from_parameters)
from auv_common.ros_io import (ns_to_stamp, qos_for, read_named_vector, read_odometry, read_twist,
                               stamp_to_ns)
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig, WrenchCommand

PERIOD_NS = 100_000_000
# plant/status at every step (its default is once per diagnostics_period).
EVERY_STEP = {'diagnostics_period': PERIOD_NS * 1e-9}


def core_plant(overrides):
    values = parameters_for('plant', merge_parameter_files(default_files()))
    values.update(overrides)
    return Plant(vehicle_from_parameters(values), PlantConfig.from_parameters(values))


def topic(t):
    return t.name if t.name.startswith('/') else f'{itf.NAMESPACE}/{t.name}'


class Probe:
    """Subscribes to the plant's outputs (by stamp) and publishes its commands."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        self.node = node
        self.odom, self.water, self.act, self.truth, self.status, self.current = ({}, {}, {},
                                                                                 {}, {}, {})
        self.clock, self.diag = [], []
        self.odom_count = 0
        subs = ((Odometry, itf.ODOMETRY, self._on_odom),
                (TwistStamped, itf.WATER_VELOCITY, self._store(self.water)),
                (JointState, itf.ACTUATOR_STATE, self._store(self.act)),
                (JointState, itf.TRUE_STATE, self._store(self.truth)),
                (JointState, itf.PLANT_STATUS, self._store(self.status)),
                (Vector3Stamped, itf.TRUE_CURRENT, self._store(self.current)),
                (Clock, itf.CLOCK, lambda m: self.clock.append(stamp_to_ns(m.clock))),
                (DiagnosticArray, itf.DIAGNOSTICS, self.diag.append))
        self.subs = [node.create_subscription(t, topic(tp), cb, qos_for(tp)) for t, tp, cb in subs]
        self.pub_act = node.create_publisher(JointState, topic(itf.ACTUATOR_CMD),
                                             qos_for(itf.ACTUATOR_CMD))
        self.pub_wrench = node.create_publisher(WrenchStamped, topic(itf.WRENCH_CMD),
                                                qos_for(itf.WRENCH_CMD))
        self.JointState, self.WrenchStamped = JointState, WrenchStamped

    def _on_odom(self, msg):
        self.odom_count += 1
        self.odom[stamp_to_ns(msg.header.stamp)] = msg

    @staticmethod
    def _store(target):
        def callback(msg):
            target[stamp_to_ns(msg.header.stamp)] = msg
        return callback

    def matched(self, publisher):
        """Until the plant's subscription matched `publisher` (reliable: from then on
        nothing published is lost; before, a command would be, and the plant wait)."""
        assert self.node.spin_until(lambda: publisher.get_subscription_count() > 0, 60.0), \
            'the plant never subscribed to the commands'

    def send_actuator(self, k, command):
        self.matched(self.pub_act)
        msg = self.JointState()
        msg.header.stamp = ns_to_stamp(k * PERIOD_NS)
        msg.name = list(itf.ACTUATOR_JOINTS)
        msg.position = [0.0, command.stern_plane, command.rudder]
        msg.velocity = [command.propeller, 0.0, 0.0]
        self.pub_act.publish(msg)

    def send_wrench(self, k, command):
        self.matched(self.pub_wrench)
        msg = self.WrenchStamped()
        msg.header.stamp = ns_to_stamp(k * PERIOD_NS)
        msg.header.frame_id = 'base_link_frd'
        msg.wrench.force.x, msg.wrench.torque.y, msg.wrench.torque.z = (command.X, command.M,
                                                                      command.N)
        self.pub_wrench.publish(msg)

    def wait_odom(self, k, timeout=60.0):
        assert self.node.spin_until(lambda: k * PERIOD_NS in self.odom, timeout), \
            f'no odometry for t_{k}'

    def wait_all(self, k, timeout=30.0, status=True):
        """Every per-step topic of t_k received (topics are not ordered among each other).
        status=False: but plant/status, latched with depth 1: a plant that goes on
        advancing (real time) may replace t_k's status before a busy reader took it."""
        ns = k * PERIOD_NS
        stores = (self.odom, self.water, self.act, self.truth, self.current) + (
            (self.status,) if status else ())
        assert self.node.spin_until(lambda: all(ns in s for s in stores) and ns in self.clock,
                                    timeout), \
            f'not every plant output of t_{k} arrived'


def check_against_core(probe, plant, k):
    """Every published output at t_k equals the core's."""
    probe.wait_all(k)
    out = plant.output()
    ns = k * PERIOD_NS
    eta, nu = read_odometry(probe.odom[ns])
    np.testing.assert_allclose(eta, out.eta, atol=1e-9, rtol=0)
    np.testing.assert_allclose(nu, out.nu, atol=1e-9, rtol=0)
    np.testing.assert_allclose(read_twist(probe.water[ns]), out.nu_r, atol=1e-12, rtol=0)
    act = probe.act[ns]
    assert list(act.name) == list(itf.ACTUATOR_JOINTS)
    np.testing.assert_allclose([act.velocity[0], act.position[1], act.position[2]],
                               out.actuators, atol=1e-12, rtol=0)
    truth, _ = read_named_vector(probe.truth[ns], itf.TRUE_STATE_FIELDS)
    np.testing.assert_allclose(truth, [out.alpha, out.beta, out.alpha_r, out.beta_r,
                                       out.multiplier, *out.current_body], atol=1e-12, rtol=0)
    c = probe.current[ns]
    assert c.header.frame_id == 'world_ned'
    assert (c.vector.x, c.vector.y, c.vector.z) == pytest.approx(out.current_ned, abs=1e-12)


def test_lockstep_actuator_commands_match_the_core(launcher, ros_node):
    overrides = {'initial.nu': [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 'initial.rpm': 1200.0}
    proc = launcher.start('auv_dynamics', 'plant', parameters={**EVERY_STEP, **overrides})
    probe = Probe(ros_node)
    plant = core_plant(overrides)
    probe.wait_odom(0)
    steps = 30
    # Within the actuators' limits (159.7 rad/s, 13.6 deg): beyond them a command is
    # refused (tests/test_stamps_verdict.py, test_plant_refuses_and_counts_bad_commands).
    commands = [ActuatorCommand(130.0 + 1.0 * k, math.radians(3.0 * math.sin(0.3 * k)),
                                math.radians(-5.0 + 0.5 * k)) for k in range(steps)]
    for k, command in enumerate(commands):
        probe.wait_odom(k)
        check_against_core(probe, plant, k)
        if k == 5:
            probe.send_actuator(k - 1, commands[k - 1])  # a stale duplicate: ignored
        probe.send_actuator(k, command)
        plant.step(command)
    probe.wait_odom(steps)
    check_against_core(probe, plant, steps)
    assert ros_node.spin_until(lambda: steps * PERIOD_NS in probe.status, 30.0)
    status, _ = read_named_vector(probe.status[steps * PERIOD_NS], itf.PLANT_STATUS_FIELDS)
    assert status[0] == steps and status[1] == 0  # no double step, no missed deadline
    assert max(probe.odom) == steps * PERIOD_NS
    # /clock went through every instant, in order, and came before the odometry.
    ticks = sorted(set(probe.clock))
    assert ticks == [k * PERIOD_NS for k in range(steps + 1)]
    # The scenario's multiplier and current are in force: x1.2 at the start, [0.2, 0.2, 0].
    assert plant.output().multiplier == 1.2 and plant.output().current_ned == (0.2, 0.2, 0.0)
    assert proc.poll() is None


def test_wrench_input_and_duration(launcher, ros_node):
    overrides = {'command_input': 'wrench', 'duration': 1.5,
                 'initial.nu': [0.8, 0.0, 0.0, 0.0, 0.0, 0.0]}
    launcher.start('auv_dynamics', 'plant', parameters={**EVERY_STEP, **overrides})
    probe = Probe(ros_node)
    plant = core_plant(overrides)
    steps = 15
    for k in range(steps):
        probe.wait_odom(k)
        check_against_core(probe, plant, k)
        command = WrenchCommand(3.0, 0.4 * math.cos(0.2 * k), -0.3)
        probe.send_wrench(k, command)
        plant.step(command)
    probe.wait_odom(steps)
    check_against_core(probe, plant, steps)
    # Actuator state in wrench mode: zeros (the actuators are not modelled).
    act = probe.act[steps * PERIOD_NS]
    assert list(act.position) == [0.0, 0.0, 0.0] and list(act.velocity) == [0.0, 0.0, 0.0]
    # Duration reached: a command for t_15 does not advance the plant any more.
    probe.send_wrench(steps, WrenchCommand(3.0, 0.0, 0.0))
    ros_node.spin_until(lambda: (steps + 1) * PERIOD_NS in probe.odom, 1.5)
    assert max(probe.odom) == steps * PERIOD_NS


def test_a_silent_graph_holds_the_plant_at_its_instant(launcher, ros_node):
    """Lockstep: no command for t_k holds the plant at t_k however long (simulated time
    stands still: the load changes nothing). After step_timeout it reports the instant
    held up (ERROR, counted once as a hang, naming who has not answered: here no node
    of the graph runs) and goes on waiting; a late command advances it exactly as the
    core, with no missed deadline."""
    from diagnostic_msgs.msg import DiagnosticStatus
    # step_timeout longer than a busy test process takes to answer an instant (an
    # instant reported before t_4 would count a second hang).
    overrides = {'step_timeout': 3.0, 'initial.nu': [1.2, 0.0, 0.0, 0.0, 0.0, 0.0],
                 'initial.rpm': 1500.0}
    launcher.start('auv_dynamics', 'plant', parameters={**EVERY_STEP, **overrides})
    probe = Probe(ros_node)
    plant = core_plant(overrides)
    sent = 4
    command = ActuatorCommand(157.0, math.radians(2.0), math.radians(4.0))
    for k in range(sent):
        probe.wait_odom(k)
        probe.send_actuator(k, command)
        plant.step(command)
    probe.wait_odom(sent)

    def reports():
        return [s for d in probe.diag for s in d.status if s.level == DiagnosticStatus.ERROR]
    # Several step timeouts of silence: reported, not advanced.
    assert ros_node.spin_until(lambda: len(reports()) >= 2, 60.0), \
        [s.message for d in probe.diag[-2:] for s in d.status]
    report = reports()[-1]
    assert report.message.startswith(f'no command for t = {sent * PERIOD_NS * 1e-9:.3f} s '), \
        report.message
    assert 'path is not in the ROS graph' in report.message, report.message
    values = {kv.key: kv.value for kv in report.values}
    assert (values['hangs'], values['missed_deadlines']) == ('1', '0'), values
    assert max(probe.odom) == sent * PERIOD_NS
    # The late command: one step, as the core's.
    probe.send_actuator(sent, command)
    plant.step(command)
    probe.wait_odom(sent + 1)
    check_against_core(probe, plant, sent + 1)
    status, _ = read_named_vector(probe.status[(sent + 1) * PERIOD_NS],
                                  itf.PLANT_STATUS_FIELDS)
    assert status[0] == sent + 1 and status[1] == 0


def test_bad_parameter_fails_at_start_naming_it(launcher):
    proc = launcher.start('auv_dynamics', 'plant', parameters={'mode': 'fast'})
    proc.popen.wait(20.0)
    assert proc.poll() == 2
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    assert 'mode' in text and "'fast'" in text


def test_realtime_mode_advances_on_the_wall_clock(launcher, ros_node):
    launcher.start('auv_dynamics', 'plant', parameters={**EVERY_STEP, 'mode': 'realtime'})
    probe = Probe(ros_node)
    assert ros_node.spin_until(lambda: max(probe.odom, default=-1) >= 5 * PERIOD_NS, 60.0)
    k = max(probe.odom) // PERIOD_NS
    probe.wait_all(k, status=False)
    # The first status at t_k or later (the plant has gone on advancing meanwhile).
    assert ros_node.spin_until(lambda: max(probe.status, default=-1) >= k * PERIOD_NS, 30.0)
    j = min(stamp for stamp in probe.status if stamp >= k * PERIOD_NS) // PERIOD_NS
    status, _ = read_named_vector(probe.status[j * PERIOD_NS], itf.PLANT_STATUS_FIELDS)
    # No command at all: every period after the first counts as missed.
    assert status[0] == j and status[1] == j - 1
    # Every period's odometry, none lost, up to the newest received (t_k or later).
    last = max(probe.odom) // PERIOD_NS
    assert last >= k
    assert sorted(probe.odom) == [i * PERIOD_NS for i in range(min(probe.odom) // PERIOD_NS,
                                                                last + 1)]


def test_stop_at_path_end_stays_at_the_completed_instant(launcher, ros_node):
    """With stop_at_path_end, path/complete = true received before the command of t_k
    keeps the plant at t_k: neither that command nor the step timeout advances it.
    false (latched at the path node's start) changes nothing."""
    from sensor_msgs.msg import JointState
    from auv_common.ros_io import path_complete_message
    overrides = {'stop_at_path_end': True, 'step_timeout': 1.0}
    launcher.start('auv_dynamics', 'plant', parameters={**EVERY_STEP, **overrides})
    probe = Probe(ros_node)
    complete = ros_node.create_publisher(JointState, topic(itf.PATH_COMPLETE),
                                         qos_for(itf.PATH_COMPLETE))
    complete.publish(path_complete_message(ns_to_stamp(0), False, -1.0))
    command = ActuatorCommand(130.0, 0.0, 0.0)
    for k in range(4):
        probe.wait_odom(k)
        probe.send_actuator(k, command)
    probe.wait_odom(4)
    assert ros_node.spin_until(lambda: complete.get_subscription_count() > 0, 10.0)
    complete.publish(path_complete_message(ns_to_stamp(4 * PERIOD_NS), True, 0.5))
    # It has reached the plant before the command below (reliable, acknowledged).
    assert complete.wait_for_all_acked(Duration(seconds=30.0))
    probe.send_actuator(4, command)
    ros_node.spin_until(lambda: 5 * PERIOD_NS in probe.odom, 3.0)  # > step_timeout
    assert max(probe.odom) == 4 * PERIOD_NS
