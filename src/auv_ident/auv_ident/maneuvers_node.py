"""The maneuvers node (`auv_ident maneuvers`): flies the identification manoeuvres on the
graph's topics and records what it sent and received (docs/ident.md).

Inputs odometry (the trigger) and water_velocity, matched as the autopilot matches them
(auv_common.lockstep, parameter `sync_mode`: `exact` in lockstep with the simulated
plant, `latest` for a vehicle's driver); ONE actuator_cmd answers each instant, stamped
with it. The schedule is auv_ident.schedule (pure). The bag (`output`, a rosbag2 MCAP
folder, auv_bag.bag_writer) holds odometry, water_velocity, actuator_state (when a
driver publishes it) as received and actuator_cmd as sent.

End: after the last manoeuvre the safe command (propeller 0, fins neutral) answers the
instant, the bag is closed and the node exits 0. Abort (depth band, time limit, a bad
input: the schedule cannot fly on it): the safe command, the bag closed, one line
'maneuvers: aborted: ...' and exit code 1. SIGINT / SIGTERM: the same safe command, bag
closed, exit 0 (run_node). Bad parameters: one line, exit code 2.
"""

from typing import NamedTuple

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from sensor_msgs.msg import JointState

from auv_bag.bag_writer import BagWriter, default_bag_name, serialize
from auv_bag.recorder_node import declared_profile
from auv_common import frames, interfaces
from auv_common.graph_node import GraphNode, run_node
from auv_common.lockstep import (HEALTH, Health, LockstepInputs, check_health_period,
                                 input_parameters)
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.propeller import rpm_to_rad_s
from auv_common.ros_io import (create_publisher, create_subscription, input_qos, ns_to_stamp,
                               offered_qos, read_odometry, read_twist)
from auv_common.schema import STR, Schema, Spec
from auv_common.sync import MODES
from auv_common.vehicle import VEHICLE, VehicleParams
from auv_ident.schedule import PARAMETERS as PLAN, SAFE, Abort, Maneuvers, plan_from_parameters

_PLAN = 'the manoeuvre plan is fixed at start'
PARAMETERS = Schema({
    'output': 'bag folder of what the node sent and received ("" = rosbag2_<date> here)',
    'sync_mode': Spec("input matching: 'exact' (lockstep with a simulated plant) or 'latest' "
                      "(a vehicle's driver)", kind=STR, choices=MODES),
}) | HEALTH | PLAN | input_parameters(('odometry', 'water_velocity')) | VEHICLE
READ_ONLY = {name: _PLAN for name in PARAMETERS}

RECORDED = (interfaces.ODOMETRY, interfaces.WATER_VELOCITY, interfaces.ACTUATOR_STATE)


class ManeuversSetup(NamedTuple):
    """What the maneuvers node's parameters make: the schedule and the described vehicle."""

    schedule: Maneuvers
    vehicle: VehicleParams


def check_parameters(values, source='maneuvers parameters'):
    """Every start-up check of the maneuvers node's parameters (its configure and the
    scenario loader): the ManeuversSetup, or ConfigError naming the parameter."""
    PARAMETERS.check(values, source)
    check_health_period(values, source)
    try:
        vehicle = vehicle_from_parameters(values, source)
        segments, loops, settings = plan_from_parameters(values, vehicle, source)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    return ManeuversSetup(Maneuvers(segments, loops, **settings), vehicle)


def actuator_message(stamp, command):
    """actuator_cmd of a schedule Command (rpm -> rad/s)."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.BODY_FRAME
    msg.name = list(interfaces.ACTUATOR_JOINTS)
    values = {interfaces.PROPELLER: (0.0, rpm_to_rad_s(command.rpm)),
              interfaces.STERN_PLANE: (command.stern_plane, 0.0),
              interfaces.RUDDER: (command.rudder, 0.0)}
    msg.position = [float(values[j][0]) for j in interfaces.ACTUATOR_JOINTS]
    msg.velocity = [float(values[j][1]) for j in interfaces.ACTUATOR_JOINTS]
    return msg


class ManeuversNode(GraphNode):
    """ROS shell of auv_ident.schedule.Maneuvers."""

    PARAMETERS = PARAMETERS
    READ_ONLY = READ_ONLY

    def __init__(self):
        super().__init__('maneuvers')
        params = self.parameter_values
        setup = self.configure(params)
        self.schedule, self.vehicle = setup.schedule, setup.vehicle
        output = params['output'] or default_bag_name()
        try:
            self.bag = BagWriter(output)
        except (OSError, ValueError) as error:
            raise ConfigError(f'maneuvers: output: {error}') from None
        self.actuator_pub = create_publisher(self, interfaces.ACTUATOR_CMD, JointState)
        self.answered_ns = None     # stamp of the last command sent
        self.segment = None
        self.told = 0               # schedule.flown entries already looked at
        mode = params['sync_mode']
        for topic in (*RECORDED, interfaces.ACTUATOR_CMD):
            self.bag.add_topic(self.get_namespace().rstrip('/') + '/' + topic.name,
                               topic.type, [declared_profile(offered_qos(topic))])
        for topic in RECORDED:
            msg_type = {interfaces.ODOMETRY: Odometry,
                        interfaces.WATER_VELOCITY: TwistStamped}.get(topic, JointState)
            create_subscription(self, topic.name, msg_type,
                                lambda data, topic=topic: self._record(topic, bytes(data)),
                                input_qos(topic, mode), raw=True)
        self.inputs = LockstepInputs(self, (
            ('odometry', interfaces.ODOMETRY, Odometry, read_odometry),
            ('water_velocity', interfaces.WATER_VELOCITY, TwistStamped, read_twist),
        ), trigger='odometry', mode=mode, compute=self._compute,
            max_jump=params['max_stamp_jump'])
        self.health = Health(self, 'auv_ident/maneuvers', params['health_period'])
        self.health.watch(self.inputs)
        self.get_logger().info(f'maneuvers: {len(self.schedule.segments)} segments, '
                               f'{self.schedule.duration:.0f} s at most; recording to '
                               f'{self.bag.bag_dir}')

    def configure(self, values):
        """The ManeuversSetup of `values` (check_parameters)."""
        return check_parameters(values)

    def _record(self, topic, data):
        if not self.bag.closed:
            self.bag.write_topic(self.get_namespace().rstrip('/') + '/' + topic.name, data,
                                 self.get_clock().now().nanoseconds)
            self.bag.maybe_flush()

    def _send(self, stamp_ns, command):
        msg = actuator_message(ns_to_stamp(stamp_ns), command)
        self._record(interfaces.ACTUATOR_CMD, serialize(msg))
        self.answered_ns = stamp_ns
        return [(self.actuator_pub, msg)]

    def _compute(self, stamp_ns, dt, inputs):
        if self.exit_code is not None:
            return None
        eta, _ = inputs['odometry']
        try:
            command = self.schedule.command(stamp_ns * 1e-9, eta, inputs['water_velocity'])
        except Abort as error:
            self.get_logger().error(f'aborted: {error}; safe command sent')
            outputs = self._send(stamp_ns, SAFE)
            self.finish(1, f'aborted: {error}')
            return outputs
        self._say_unsettled()
        if command.segment != self.segment and command.segment:
            self.segment = command.segment
            self.get_logger().info(f't = {stamp_ns * 1e-9:.1f} s: {command.segment} at '
                                   f'{command.rpm:.0f} rpm')
        if self.schedule.done:
            self.get_logger().info(f'manoeuvres done at t = {stamp_ns * 1e-9:.1f} s; safe '
                                   'command sent')
            self.finish(0, f'done: bag {self.bag.bag_dir}')
            return self._send(stamp_ns, SAFE)
        return self._send(stamp_ns, command)

    def _say_unsettled(self):
        """One warning per manoeuvre that ended without its response settling."""
        while self.told < len(self.schedule.flown):
            flown = self.schedule.flown[self.told]
            self.told += 1
            if not flown.settled:
                self.get_logger().warning(f'{flown.name}: did not settle: {flown.note}')

    def on_shutdown(self):
        """The safe command (unless the last command sent was), acknowledged, then the bag
        closed."""
        if self.context.ok():
            newest = self.inputs.newest_ns.get('odometry')
            if self.exit_code is None and newest is not None:
                stamp = newest if self.answered_ns is None or newest > self.answered_ns \
                    else self.answered_ns + 1
                self.actuator_pub.publish(self._send(stamp, SAFE)[0][1])
            self.actuator_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.bag.close()


def main(args=None):
    """Entry point `maneuvers` of auv_ident."""
    run_node(ManeuversNode, 'maneuvers', args)


if __name__ == '__main__':
    main()
