"""The guidance node: virtual target + vehicle state in, the autopilot's reference out.

A thin shell around auv_guidance.ilos (docs/guidance.md). At each instant t_k it takes
the target (trigger), the odometry and the water velocity stamped t_k (StampSync),
computes the tracking errors and their measured rates
(auv_guidance.error_rates.guidance_inputs), steps the law with dt = t_k - t_{k-1} (0 on
the first; at most one control_period, auv_path.time_step: after a gap in the target the
law's integrals go on as after one period, and the gap is named once in the log), and
publishes guidance/reference and guidance/internals stamped t_k. A
message whose stamp is not newer than the last instant processed is ignored (the
plant's discovery re-sends).
"""

import math
from dataclasses import dataclass

import numpy as np
from nav_msgs.msg import Odometry
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import JointState

from auv_common import answer_gate, frames, interfaces, mission, navigation
from auv_common.graph_node import GraphNode, run_node
from auv_common.schema import STR, Schema, Spec
from auv_common.sync import MODES
from auv_common.ros_io import (create_publisher, named_vector, ns_to_stamp, read_odometry,
                               read_twist, subscribe_completion)
from auv_common.lockstep import HEALTH, Health, LockstepInputs, check_health_period, \
    input_parameters
from auv_guidance.guidance_step import GuidanceStep
from auv_guidance.laws import REGISTRY, make_guidance
from auv_path.time_step import StepLimit, gap_text

def law_schema():
    """The parameters of every registered guidance law: its gains' fields (u_rd and the law's
    section, auv_guidance.laws.REGISTRY)."""
    return Schema.of_laws(REGISTRY)


PARAMETERS = Schema({
    'law': Spec('guidance law: ' + '; '.join(f"'{name}' ({entry.summary})"
                                              for name, entry in REGISTRY.items()),
                kind=STR,
                read_only='the guidance law is chosen at start (the states of one law mean '
                          'nothing to another); restart the node with -p law:=...'),
    'sync_mode': Spec("input matching: 'exact' (same stamp, simulation) or 'latest' (real "
                      'vehicle)', kind=STR, choices=MODES,
                      read_only='how the inputs are matched is chosen at start'),
}) | HEALTH | law_schema() | mission.PARAMETERS | navigation.PARAMETERS \
    | input_parameters(('target', 'odometry', 'water_velocity')) | answer_gate.PARAMETERS

# The parameters that cannot change while the node runs, and why (the schema's and its
# components'); every other one (u_rd, gains, look-ahead distances, boundary layers) is
# dynamic.
READ_ONLY = {
    **PARAMETERS.read_only(),
    'control_period': "the graph's period is fixed at start",
    **answer_gate.READ_ONLY,
    **mission.READ_ONLY,
    **navigation.READ_ONLY,
}


@dataclass(frozen=True)
class GuidanceConfig:
    """What the guidance node's start-up checks give: the law (a new one, made from the
    registry with its gains; a change hands its gains to the running law)."""

    law: object


def check_parameters(values, source='guidance'):
    """The GuidanceConfig of the node's parameters `values`, or ConfigError / ValueError:
    the checks the node makes at start and of every change, and the scenario loader of a
    scenario's guidance section (auv_bringup.scenario)."""
    PARAMETERS.check(values, source)
    check_health_period(values, 'guidance')
    StepLimit(values['control_period'])
    return GuidanceConfig(make_guidance(values['law'], values, source=source))


def read_target(msg):
    """(P_P [m, NED], theta_F, psi_F [rad], u_F [m/s], q_F, r_F [rad/s]) from the target
    Odometry (world_ned -> path_sf). ValueError for other frames or non-finite numbers."""
    if msg.header.frame_id != frames.WORLD_FRAME or msg.child_frame_id != frames.PATH_FRAME:
        raise ValueError(f'target must be {frames.WORLD_FRAME} -> {frames.PATH_FRAME}, got '
                         f'{msg.header.frame_id!r} -> {msg.child_frame_id!r}')
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    numbers = (p.x, p.y, p.z, t.linear.x, t.angular.y, t.angular.z)
    if not all(math.isfinite(v) for v in numbers):
        raise ValueError('target has non-finite values')
    _, theta_F, psi_F = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
    return np.array([p.x, p.y, p.z]), theta_F, psi_F, t.linear.x, t.angular.y, t.angular.z


class GuidanceNode(GraphNode):
    """ROS shell of the guidance law chosen by the parameter `law`."""

    PARAMETERS = PARAMETERS
    READ_ONLY = READ_ONLY

    def __init__(self):
        super().__init__('guidance')
        params = self.parameter_values
        conditioning = navigation.make_navigation(params, 'guidance node parameters')
        self.law = self.configure(params).law
        # The per-instant work (auv_guidance.guidance_step, the batch runner's too)
        self.stepper = GuidanceStep(
            self.law, mission.MissionEnd.from_parameters(params, 'guidance'),
            params['control_period'], conditioning)
        self.completion_sub = subscribe_completion(
            self, lambda instant_ns, _distance: self.stepper.complete_at(instant_ns))
        self.reference_pub = create_publisher(self, interfaces.REFERENCE, JointState)
        self.internals_pub = create_publisher(self, interfaces.GUIDANCE_INTERNALS, JointState)
        # Odometry once the recorder's subscription has matched the reference's publisher.
        self.gate = answer_gate.AnswerGate(self, (self.reference_pub,), params['recorded_by'])
        self.inputs = LockstepInputs(self, (
            ('target', interfaces.TARGET, Odometry, read_target),
            ('odometry', interfaces.ODOMETRY, Odometry, read_odometry),
            ('water_velocity', interfaces.WATER_VELOCITY, TwistStamped, read_twist),
        ), trigger='target', mode=params['sync_mode'], compute=self._compute,
            max_jump=params['max_stamp_jump'], gate=self.gate)
        self.health = Health(self, 'auv_guidance/guidance', params['health_period'])
        self.health.watch(self.inputs)
        self.get_logger().info(f'guidance law {params["law"]}')

    # --- Parameters ---
    def configure(self, values):
        """The GuidanceConfig of `values`, by the start-up checks (check_parameters)."""
        return check_parameters(values, 'guidance node parameters')

    def reconfigure(self, configured, changes):
        """The new gains from the next instant on; the law's states are kept."""
        self.stepper.retune(configured.law.gains)
        self.health.set_period(self.parameter_values['health_period'])
        self.inputs.set_max_jump(self.parameter_values['max_stamp_jump'])

    def _compute(self, stamp_ns, dt, inputs):
        eta, nu = inputs['odometry']
        out, los, loiter = self.stepper.step(stamp_ns, dt, eta, nu, inputs['water_velocity'],
                                             inputs['target'])
        if loiter:
            self.get_logger().info(f'path complete: loitering at u_rd = '
                                   f'{self.stepper.mission_end.loiter_speed} m/s from '
                                   f't = {stamp_ns * 1e-9:.3f} s')
        steps = self.stepper.steps
        if steps.gap is not None:
            self.get_logger().warning(gap_text('target', steps.gap, 'guidance law',
                                               steps.period))
        stamp = ns_to_stamp(stamp_ns)
        return [
            (self.reference_pub, named_vector(
                stamp, interfaces.REFERENCE_FIELDS, out.reference.values(),
                out.reference.rates(), frame_id=frames.PATH_FRAME)),
            (self.internals_pub, named_vector(
                stamp, self.law.INTERNAL_FIELDS + interfaces.LOS_FIELDS, out.internals + los,
                out.internal_rates + (0.0,) * len(los), frame_id=frames.PATH_FRAME))]


def main(args=None):
    """Entry point `guidance` of auv_guidance."""
    run_node(GuidanceNode, 'guidance', args)


if __name__ == '__main__':
    main()
