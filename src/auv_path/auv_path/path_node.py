"""The path node: publishes the desired path and runs the virtual target (7).

Thin shell around auv_path.geometry and auv_path.virtual_target: it converts messages,
matches odometry and water velocity by stamp (trigger: odometry) and publishes, stamped
with the instant t_k it computed, the target (nav_msgs/Odometry of {SF}), path/errors
(named vector PATH_ERROR_FIELDS) and, once, path/complete (stamped t_c, with the
vehicle's distance to the end). At start it checks the path against the vehicle at u_rd
(path.feasibility: warn logs, refuse stops). The target at the path's end holds there
until the vehicle is within target.end_band of the end, or target.end_timeout has passed
(auv_path.mission_target); then path/complete, and the log and the /diagnostics status
say which (level OK / WARN, `end not reached: 8.4 m from the end`, values
vehicle_end_distance_m, vehicle_within_end_band). After t_c the target follows the
mission's end behaviour. A step integrates at most one control period
(auv_path.time_step): an odometry gap is named once in the log.
"""

from typing import NamedTuple

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path

from auv_common import answer_gate, frames, interfaces, mission, navigation
from auv_common.graph_node import GraphNode, run_node
from auv_common.params import ConfigError
from auv_common.ros_io import (create_publisher, named_vector, ns_to_stamp,
                               path_complete_message, read_depth_sigma, read_odometry,
                               read_twist, stamp_to_ns)
from auv_common.lockstep import (HEALTH, Health, LockstepInputs, check_health_period,
                                 input_parameters)
from auv_common.schema import BOOL, FLOATS, POSITIVE, STR, Schema, Spec
from auv_common.sync import MODES
from auv_common.vehicle import VEHICLE
from auv_path.envelope import Envelope, EnvelopeWatch
from auv_path import parameters as path_parameters
from auv_path.mission_target import MissionTarget
from auv_path.parameters import FittedPath, check_feasibility, fitted_mission_target
from auv_path.path_step import PathStep
from auv_path.time_step import gap_text
from auv_path.virtual_target import end_distance, output_error_rates
from auv_path.waypoint_path import SENSES, TRANSITIONS

PARAMETERS = Schema({
    'path.waypoints': Spec('waypoints, NED: flat [x1, y1, z1, x2, y2, z2, ...]', 'm',
                           kind=FLOATS),
    'path.segment_types': "one per leg (waypoint i to i+1): 'line' or 'helix'",
    'path.fillet_radius': Spec('radius of the arcs rounding corners and helix-line junctions',
                               'm', **POSITIVE),
    'path.helix.radius': Spec('helix radius', 'm', **POSITIVE),
    'path.helix.pitch': Spec('depth gained per helix turn (positive = descending)', 'm'),
    'path.helix.turns': Spec('number of helix turns (need not be whole)', **POSITIVE),
    'path.helix.sense': Spec('helix sense seen from above: clockwise (psi increasing) or '
                             'counterclockwise', kind=STR, choices=tuple(SENSES)),
    'path.helix.start_heading': Spec('azimuth at the start of a helix that begins the path',
                                     'rad'),
    'path.transition': Spec("rounding of corners and helix-line junctions: 'arc' (circular, "
                            "the paper's) or 'clothoid' (curvature-continuous)", kind=STR,
                            choices=TRANSITIONS),
    # > 0 with path.transition clothoid only (unused with arcs): waypoint_path checks it
    'path.clothoid.spiral_length': Spec('length over which each spiral of a clothoid '
                                        'transition ramps the curvature (> 0 for clothoid)',
                                        'm'),
    'path.feasibility_current': Spec("the mission's current (at least the plant's in a "
                                     'scenario: the loader checks it); the check and the fit '
                                     'allow for it + path.feasibility_current_margin, from '
                                     'behind, below u_rd', 'm/s', low=0.0),
    'path.fit_to_vehicle': Spec('make the path flyable for the vehicle (vehicle.* at u_rd) '
                                'with path.fit_margin: lay down steep legs, grow helix and '
                                'fillet radii, lengthen legs too short for the fillets '
                                '(logged)', kind=BOOL),
    # >= 1 with path.fit_to_vehicle only (unused without): auv_path.fitting checks it
    'path.fit_margin': Spec('fitted path: radii >= this times the smallest the vehicle '
                            'holds, slopes <= the steepest divided by it (>= 1 for a fit)'),
    'target.s0': Spec('initial arc length of the target for start = path_start (at most '
                      'the path length)', 'm', low=0.0),
    'target.end_timeout': Spec('time the target holds at the end for a vehicle outside '
                               'target.end_band; then "end not reached" (WARN) and the path '
                               'is complete anyway', 's', low=0.0),
    'control_period': 'period of the instants, s: the longest step the target integrates '
                      '(after a gap it goes on as after one period)',
    'envelope.max_path_distance': Spec('the vehicle farther than this from the path, '
                                       'hypot(y_e, z_e), leaves the envelope (reported, '
                                       '/diagnostics)', 'm', **POSITIVE),
    'envelope.max_depth_sigma': Spec('a declared depth sigma (odometry pose covariance (z, '
                                     'z)) beyond this is named and the surface check uses '
                                     'this', 'm', **POSITIVE),
    'envelope.min_depth': Spec('the vehicle above this depth, world_ned z (0: the surface), '
                               'leaves the envelope (reported, /diagnostics)', 'm'),
    'u_rd': Spec('desired relative surge speed u_rd (the feasibility check)', 'm/s',
                 **POSITIVE),
    'sync_mode': Spec('input matching: exact (same stamp) or latest', kind=STR,
                      choices=MODES),
}) | HEALTH | path_parameters.PARAMETERS | mission.PARAMETERS | navigation.PARAMETERS \
    | input_parameters(('odometry', 'water_velocity')) | answer_gate.PARAMETERS | VEHICLE

# The parameters that cannot change while the node runs, and why; the others (the
# target's gains k1, k2, its end band, u_rd: a new one is checked for feasibility,
# health_period) are dynamic.
READ_ONLY = {
    'path.': 'the path is built at start (the target and the errors refer to it); restart '
             'the node with the new path',
    'target.start': 'used only at the first instant',
    'target.s0': 'used only at the first instant',
    'sync_mode': 'how the inputs are matched is chosen at start',
    'control_period': "the graph's period is fixed at start",
    **answer_gate.READ_ONLY,
    'vehicle.': 'the vehicle model of the feasibility check is fixed at start',
    **mission.READ_ONLY,
    **navigation.READ_ONLY,
}


def _read_odometry(msg):
    """((eta, nu), the depth's declared standard deviation, m) of an Odometry: the
    envelope's surface bound is widened by the latter (auv_path.envelope)."""
    return read_odometry(msg), read_depth_sigma(msg)


class PathSetup(NamedTuple):
    """What the path node's parameters make: the fitted path (its fit's changes), the
    mission's target, the feasibility warnings and the envelope."""

    fitted: FittedPath
    target: MissionTarget
    warnings: list
    envelope: Envelope


def check_parameters(values, source='path', running=None):
    """Every start-up check of the path node's parameters (its configure and the scenario
    loader): the PathSetup, or ConfigError / ValueError (with path.feasibility: refuse,
    an infeasible path at u_rd is an error). The feasibility is checked on `running`, the
    path a running node flies, when given (path.* are read-only: a new u_rd would fit
    another path), else on the fitted one."""
    check_health_period(values, source)
    try:
        fitted, target = fitted_mission_target(values)
        envelope = Envelope.from_parameters(values, source)
        warnings = check_feasibility(values, fitted.path if running is None else running)
    except ConfigError as error:
        raise ConfigError(f'{source}: {error}') from None
    return PathSetup(fitted, target, warnings, envelope)


class PathNode(GraphNode):
    """Desired path + virtual target on the lockstep protocol."""

    PARAMETERS = PARAMETERS
    READ_ONLY = READ_ONLY

    def __init__(self):
        super().__init__('path')
        values = self.parameter_values
        conditioning = navigation.make_navigation(values, 'path node parameters')
        setup = self.configure(values)
        self.path, self.target = setup.fitted.path, setup.target
        # The per-instant work (auv_path.path_step, the batch runner's too)
        self.stepper = PathStep(self.target, conditioning)
        self.envelope = EnvelopeWatch(setup.envelope)
        for change in setup.fitted.changes:
            self.get_logger().info(f'path.fit_to_vehicle: {change}')
        for warning in setup.warnings:
            self.get_logger().warning(f'path.feasibility: {warning}')
        self.end_status = {}
        self.fit_status = {'fit_to_vehicle': '; '.join(setup.fitted.changes) or (
            'unchanged' if values['path.fit_to_vehicle'] else 'off')}
        self.complete_sent = False
        self.holding_reported = False   # the target's hold at the end is logged once
        self.pub_path = self._publisher(interfaces.PATH)
        self.pub_target = self._publisher(interfaces.TARGET)
        self.pub_errors = self._publisher(interfaces.PATH_ERRORS)
        self.pub_complete = self._publisher(interfaces.PATH_COMPLETE)
        # Odometry once the recorder's subscriptions have matched the answers' publishers.
        self.gate = answer_gate.AnswerGate(self, (self.pub_target, self.pub_errors),
                                           values['recorded_by'])
        self.inputs = LockstepInputs(self, (
            ('odometry', interfaces.ODOMETRY, Odometry, _read_odometry),
            ('water_velocity', interfaces.WATER_VELOCITY, TwistStamped, read_twist),
        ), trigger='odometry', mode=values['sync_mode'], compute=self._compute,
            max_jump=values['max_stamp_jump'], gate=self.gate)
        self.health = Health(self, 'auv_path/path', values['health_period'])
        self.health.watch(self.inputs)
        counters = self.health.values
        self.health.values = lambda: {
            **counters(), **self.envelope.values(), **self.fit_status,
            'target_steps_capped': str(self.target.steps.capped), **self.end_status}
        self.pub_path.publish(self._path_message(values['path.sample_spacing']))
        self.pub_complete.publish(path_complete_message(self.get_clock().now().to_msg(),
                                                        False, -1.0))
        self.get_logger().info(
            f'path of {len(self.path.segments)} segments, length {self.path.length:.3f} m; '
            f'checked against {path_parameters.feasibility_basis(values)}')

    # --- Parameters ---
    def configure(self, values):
        """The PathSetup of `values` (check_parameters), its feasibility checked on the
        path flown once the node runs."""
        return check_parameters(values, running=getattr(self, 'path', None))

    def reconfigure(self, configured, changes):
        """The target's gains, its end band and wait and the envelope from the next
        instant on (its s and d_x_hat are kept)."""
        target = configured.target
        self.envelope.envelope = configured.envelope
        for warning in configured.warnings:
            self.get_logger().warning(f'path.feasibility at the new parameters: {warning}')
        self.target.retune(target.path_target.k1, target.path_target.k2)
        self.target.set_end(target.end_band, target.end_timeout)
        self.health.set_period(self.parameter_values['health_period'])
        self.inputs.set_max_jump(self.parameter_values['max_stamp_jump'])

    def _publisher(self, topic):
        return create_publisher(self, topic)

    def _path_message(self, spacing):
        msg = Path()
        msg.header.frame_id = frames.WORLD_FRAME
        msg.header.stamp = self.get_clock().now().to_msg()
        for s in self.path.sample_arc_lengths(spacing):
            point = self.path.evaluate(s)
            pose = PoseStamped()
            pose.header.frame_id = frames.WORLD_FRAME
            pose.header.stamp = msg.header.stamp
            p = pose.pose.position
            p.x, p.y, p.z = (float(v) for v in point.position)
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = frames.euler_to_quaternion(0.0, point.theta, point.psi)
            msg.poses.append(pose)
        return msg

    def _compute(self, stamp_ns, dt, inputs):
        (eta, nu), depth_sigma = inputs['odometry']
        out, eta, nu = self.stepper.step(dt, eta, nu, inputs['water_velocity'])
        steps = self.target.steps
        if steps.gap is not None:
            self.get_logger().warning(gap_text('odometry', steps.gap, 'target', steps.period))
        if self.target.waiting is not None and not self.holding_reported:
            self.holding_reported = True
            self._report_holding(stamp_ns, out)
        if not (self.complete_sent and self.target.mission_end.behaviour == 'stop'):
            self._watch_envelope(stamp_ns, out.errors, eta[2], depth_sigma)
        return self._outputs(ns_to_stamp(stamp_ns), out, eta, nu)

    def _watch_envelope(self, stamp_ns, errors, z, depth_sigma):
        """The envelope at this instant (until the path's end with the stop behaviour:
        then the vehicle coasts and drifts, as it should), on the conditioned depth with
        the odometry's declared depth sigma; a first breach of each kind is logged and
        reported (WARN)."""
        for text in self.envelope.update(stamp_ns * 1e-9, errors[1], errors[2], z,
                                         depth_sigma):
            self.get_logger().warning(text)
            self.health.report(DiagnosticStatus.WARN, text, stamp_ns)

    def _report_holding(self, stamp_ns, out):
        """The target reached the end with the vehicle outside the band: it holds there
        (logged once)."""
        distance = end_distance(out.errors)
        self.get_logger().info(
            f'target at the end (s = {out.s:.3f} m, t = {stamp_ns * 1e-9:.3f} s), the '
            f'vehicle {distance:.1f} m from it: the target holds there until the vehicle '
            f'is within {self.target.end_band:g} m (target.end_band), at most '
            f'{self.target.end_timeout:g} s (target.end_timeout)')

    def _outputs(self, stamp, out, eta, nu):
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = frames.WORLD_FRAME
        msg.child_frame_id = frames.PATH_FRAME
        p = msg.pose.pose.position
        p.x, p.y, p.z = (float(v) for v in out.position)
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = frames.euler_to_quaternion(0.0, out.theta_F, out.psi_F)
        msg.twist.twist.linear.x = float(out.u_F)
        msg.twist.twist.angular.y = float(out.q_F)
        msg.twist.twist.angular.z = float(out.r_F)
        rates = output_error_rates(out, eta, nu)
        values = {'s': out.s, 'd_x_hat': out.d_x_hat, 'u_F': out.u_F,
                  'segment': out.segment, 'path_length': out.path_length}
        rate_of = {'s': out.u_F, 'd_x_hat': out.d_x_hat_rate}
        for name, value, rate in zip(('x_e', 'y_e', 'z_e', 'theta_e', 'psi_e'),
                                     out.errors, rates):
            values[name], rate_of[name] = value, rate
        fields = interfaces.PATH_ERROR_FIELDS
        outputs = [(self.pub_target, msg),
                   (self.pub_errors, named_vector(stamp, fields, [values[f] for f in fields],
                                                  [rate_of.get(f, 0.0) for f in fields]))]
        if out.complete and not self.complete_sent:
            self.complete_sent = True
            end = self.target.end
            self.pub_complete.publish(path_complete_message(stamp, True, end.distance))
            within = end.within
            self.end_status = {'vehicle_end_distance_m': f'{end.distance:.3f}',
                               'vehicle_within_end_band': str(within).lower()}
            t = stamp.sec + 1e-9 * stamp.nanosec
            after = f', {end.waited:.1f} s after the target' if end.waited > 0.0 else ''
            if within:
                message = (f'path complete (s = {out.s:.3f} m, t = {t:.3f} s): {end.text}'
                           f'{after}')
            else:
                message = (f'{end.text}, {end.waited:.1f} s after the target got there '
                           f'(target.end_timeout); path complete (s = {out.s:.3f} m, '
                           f't = {t:.3f} s)')
            message += f'; {self.target.mission_end.behaviour} from the next instant'
            (self.get_logger().info if within else self.get_logger().warning)(message)
            self.health.report(DiagnosticStatus.OK if within else DiagnosticStatus.WARN,
                               message, stamp_to_ns(stamp))
        return outputs


def main(args=None):
    """Entry point `path` of auv_path."""
    run_node(PathNode, 'path', args)


if __name__ == '__main__':
    main()
