"""The autopilot node: guidance reference + vehicle state in, commands out.

A thin shell around auv_controller.autopilot (docs/autopilot.md). At each instant t_k it
takes guidance/reference (trigger), odometry and water_velocity stamped t_k (StampSync,
parameter `sync_mode`), steps the law of parameter `law` with dt = t_k - t_{k-1} (0 on
the first) and publishes wrench_cmd, actuator_cmd and autopilot/internals, all stamped
t_k. A message whose stamp is not newer than the last instant processed is ignored (the
plant's discovery re-sends).
"""

import dataclasses

import rclpy
from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from auv_common import frames, interfaces
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.ros_io import (declare_parameters, named_vector, ns_to_stamp, qos_for,
                               read_named_vector, read_odometry, read_twist)
from auv_common.lockstep import LockstepInputs
from auv_common.vehicle import VehicleParams
from auv_controller.autopilot import make_autopilot
from auv_controller.reference import Reference

PARAMETERS = {
    'law': "control law: 'basmc' ((10)-(12), method 1) or 'pid' (baseline, method 2)",
    'sync_mode': "input matching: 'exact' (same stamp, simulation) or 'latest' (real vehicle)",
    'control_period': 'control period of the graph, s (checked against the differentiators)',
    'actuators.reverse_thrust': 'X_tau < 0: false = propeller stops, true = turns backwards',
    'actuators.min_speed': 'floor of |u_r| in the fin laws, m/s (finite angles as u_r -> 0)',
    'basmc.k5': 'BASMC: adaptation gain of d_u_hat (10)',
    'basmc.k6': 'BASMC: surge feedback gain, 1/s (10)',
    'basmc.k7': 'BASMC: sigmoid slope, sig(x) = tanh(k7 x / 2)',
    'basmc.k8': 'BASMC: yaw kinematic gain of r_d, 1/s (11)',
    'basmc.k9': 'BASMC: adaptation gain of d_r_hat (11)',
    'basmc.k10': 'BASMC: yaw-rate feedback gain, 1/s (11)',
    'basmc.k11': 'BASMC: pitch kinematic gain of q_d, 1/s (12)',
    'basmc.k12': 'BASMC: adaptation gain of d_q_hat (12)',
    'basmc.k13': 'BASMC: pitch-rate feedback gain, 1/s (12)',
    'basmc.eps1': 'BASMC: surge sliding gain epsilon_1, m/s^2 (10)',
    'basmc.eps2': 'BASMC: yaw sliding gain epsilon_2, rad/s^2 (11)',
    'basmc.eps3': 'BASMC: pitch sliding gain epsilon_3, rad/s^2 (12)',
    'basmc.diff_time_constant': 'BASMC: time constant of the reference differentiator, s',
    'basmc.diff_limit': 'BASMC: clip of the differentiator output, rad/s^2',
    'pid.diff_time_constant': 'PID: time constant of the u_r differentiator, s',
    'pid.diff_limit': 'PID: clip of the u_r differentiator output, m/s^2',
}
for _axis, _units in (('surge', ('N/(m/s)', 'N/m', 'N/(m/s^2)', 'm')),
                      ('pitch', ('N m/rad', 'N m/(rad s)', 'N m/(rad/s)', 'rad s')),
                      ('yaw', ('N m/rad', 'N m/(rad s)', 'N m/(rad/s)', 'rad s'))):
    for _key, _what, _unit in zip(('kp', 'ki', 'kd', 'i_max'),
                                  ('proportional gain', 'integral gain', 'derivative gain',
                                   'integrator bound'), _units):
        PARAMETERS[f'pid.{_axis}.{_key}'] = f'PID {_axis}: {_what}, {_unit}'
for _field in dataclasses.fields(VehicleParams):
    PARAMETERS[f'vehicle.{_field.name}'] = (
        f'nominal REMUS-100 coefficient {_field.name} (SI, config/remus100.yaml)')


def read_reference(msg):
    """Reference from the guidance/reference named vector (ValueError if malformed)."""
    return Reference.from_named(*read_named_vector(msg, interfaces.REFERENCE_FIELDS))


def actuator_message(stamp, command):
    """actuator_cmd: propeller velocity (rad/s), stern_plane and rudder position (rad)."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.BODY_FRAME
    msg.name = list(interfaces.ACTUATOR_JOINTS)
    by_joint = {interfaces.PROPELLER: (0.0, command.prop_speed),
                interfaces.STERN_PLANE: (command.stern_plane, 0.0),
                interfaces.RUDDER: (command.rudder, 0.0)}
    msg.position = [float(by_joint[j][0]) for j in interfaces.ACTUATOR_JOINTS]
    msg.velocity = [float(by_joint[j][1]) for j in interfaces.ACTUATOR_JOINTS]
    return msg


def wrench_message(stamp, command):
    """wrench_cmd in base_link_frd: force.x = X_tau, torque.y = M_tau, torque.z = N_tau."""
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.BODY_FRAME
    msg.wrench.force.x = float(command.X_tau)
    msg.wrench.torque.y = float(command.M_tau)
    msg.wrench.torque.z = float(command.N_tau)
    return msg


def check_periods(params, source='autopilot node parameters'):
    """The explicit-Euler differentiators need control_period < 2 * time constant."""
    for key in ('basmc.diff_time_constant', 'pid.diff_time_constant'):
        if not params['control_period'] < 2.0 * params[key]:
            raise ConfigError(f'{source}: {key} = {params[key]} s must be more than half of '
                              f'control_period = {params["control_period"]} s')


class AutopilotNode(Node):
    """ROS shell of the autopilot law chosen by the parameter `law`."""

    def __init__(self):
        super().__init__('autopilot', namespace=interfaces.NAMESPACE)
        params = declare_parameters(self, PARAMETERS)
        source = 'autopilot node parameters'
        check_periods(params, source)
        try:
            vehicle = vehicle_from_parameters(params, source)
        except ValueError as error:
            raise ConfigError(str(error)) from None
        self.law = make_autopilot(params['law'], params, vehicle, source)
        self.wrench_pub = self.create_publisher(
            WrenchStamped, interfaces.WRENCH_CMD.name, qos_for(interfaces.WRENCH_CMD))
        self.actuator_pub = self.create_publisher(
            JointState, interfaces.ACTUATOR_CMD.name, qos_for(interfaces.ACTUATOR_CMD))
        self.internals_pub = self.create_publisher(
            JointState, interfaces.AUTOPILOT_INTERNALS.name,
            qos_for(interfaces.AUTOPILOT_INTERNALS))
        self.inputs = LockstepInputs(self, (
            ('reference', interfaces.REFERENCE, JointState, read_reference),
            ('odometry', interfaces.ODOMETRY, Odometry, read_odometry),
            ('water_velocity', interfaces.WATER_VELOCITY, TwistStamped, read_twist),
        ), trigger='reference', mode=params['sync_mode'], compute=self._compute)
        self.get_logger().info(f'autopilot law {params["law"]}')

    def _compute(self, stamp_ns, dt, inputs):
        eta, _ = inputs['odometry']
        command = self.law.step(inputs['reference'], eta, inputs['water_velocity'], dt)
        stamp = ns_to_stamp(stamp_ns)
        fields = self.law.INTERNAL_FIELDS
        return [
            (self.wrench_pub, wrench_message(stamp, command)),
            (self.actuator_pub, actuator_message(stamp, command)),
            (self.internals_pub, named_vector(stamp, fields, [command.internals[f] for f in fields],
                                              frame_id=frames.BODY_FRAME))]


def main(args=None):
    """Entry point `autopilot` of auv_controller."""
    rclpy.init(args=args)
    node = None
    try:
        node = AutopilotNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
