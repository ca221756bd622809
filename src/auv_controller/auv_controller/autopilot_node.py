"""The autopilot node: guidance reference + vehicle state in, commands out.

A thin shell around auv_controller.autopilot (docs/autopilot.md). At each instant t_k it
takes guidance/reference (trigger), odometry and water_velocity stamped t_k (StampSync,
parameter `sync_mode`), steps the law of parameter `law` with dt = t_k - t_{k-1} (0 on
the first) and publishes wrench_cmd, actuator_cmd and autopilot/internals, all stamped
t_k. A message whose stamp is not newer than the last instant processed is ignored (the
plant's discovery re-sends).

Safe state (docs/faults.md): on a rejected input (non-finite, malformed, stale), an
instant whose command is not finite, or no reference within `safe.reference_timeout`
wall seconds after the first one (in lockstep: after an instant became due, and on sim
time in simulated seconds, so a lockstep plant that waits for the command never lets it
run out; a plant that stopped advancing leaves none due, and is no fault), the node
commands the configured safe state
(`safe.propeller`, `safe.stern_plane`, `safe.rudder`; `safe.wrench`) on actuator_cmd
and wrench_cmd, stamped with the offending message's stamp (at least the last instant;
on a timeout the newest odometry's), reports ERROR on /diagnostics, and steps its law
again, with dt = 0 (the integrated states frozen over the spell), at the next complete
instant of good inputs.

On a vehicle's driver (`sync_mode: latest`, the wall clock; docs/faults.md, "The driver's
graph") the safe state is a stream of commands, not a report: within
`safe.reference_timeout` plus one control period of the last fresh instant, or as soon as
an input is named missing, stale or frozen (`inputs.*`), the node publishes the safe
command stamped with its own clock, and again every control period while the state
lasts; it leaves it only once every input has brought fresh data. The commands are offered
with a deadline and a liveliness lease (`safe.reference_timeout` + 2 control periods), so a
driver's middleware tells it when the graph itself died or hung.
"""

import dataclasses
import math
import time

from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from auv_common import answer_gate, frames, interfaces, mission, navigation
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.graph_node import GraphNode, run_node
from auv_common.schema import BOOL, FLOATS, POSITIVE, STR, Schema, Spec
from auv_common.sync import MODES
from auv_common.input_watch import ALIVE
from auv_common.ros_io import (create_publisher, named_vector, ns_to_stamp, read_named_vector,
                               read_odometry, read_twist, subscribe_completion, watched_qos)
from auv_common.lockstep import (HEALTH, Health, LockstepInputs, check_health_period,
                                 input_counters, input_parameters)
from auv_common.vehicle import VEHICLE
from auv_controller.autopilot import REGISTRY, make_autopilot
from auv_controller.autopilot_step import AutopilotStep
from auv_controller.command import Command
from auv_common.reference import Reference

def law_schema():
    """The parameters of every registered autopilot law: its gains' fields (the law's
    section, auv_controller.autopilot.REGISTRY)."""
    return Schema.of_laws(REGISTRY)


PARAMETERS = Schema({
    'law': Spec('control law: ' + '; '.join(f"'{name}' ({entry.summary})"
                                            for name, entry in REGISTRY.items()), kind=STR),
    'sync_mode': Spec("input matching: 'exact' (same stamp, simulation) or 'latest' (real "
                      'vehicle)', kind=STR, choices=MODES),
    'actuators.reverse_thrust': Spec('X_tau < 0: false = propeller stops, true = turns '
                                     'backwards', kind=BOOL),
    'actuators.min_speed': Spec('floor of |u_r| in the fin laws (finite angles as u_r -> 0)',
                                'm/s', **POSITIVE),
    'actuators.thrust_adaptation': Spec('adaptive thrust map: fit the thrust gain of the '
                                        'propeller from the surge motion (any law)',
                                        kind=BOOL),
    'actuators.thrust_adaptation_window': Spec('adaptive thrust map: forgetting time of the '
                                               'least squares', 's', **POSITIVE),
    'actuators.thrust_filter_time': Spec('adaptive thrust map: time constant of the signal '
                                         'filter', 's', **POSITIVE),
    'actuators.thrust_gain_min': Spec('adaptive thrust map: smallest thrust gain estimate '
                                      '(<= 1)', **POSITIVE),
    'actuators.thrust_gain_max': Spec('adaptive thrust map: largest thrust gain estimate',
                                      low=1.0),
    'safe.reference_timeout': Spec('time without a new instant (after the first) before the '
                                   'safe state is commanded: wall time; in lockstep on sim '
                                   'time, simulated time (a lockstep plant waits for the '
                                   'command: never)', 's', **POSITIVE),
    'safe.propeller': Spec('safe-state propeller speed (0: stopped; within the vehicle\'s '
                           'limit)', 'rad/s'),
    'safe.stern_plane': Spec('safe-state stern-plane angle (0: neutral; within the '
                             'vehicle\'s limit)', 'rad'),
    'safe.rudder': Spec('safe-state rudder angle (0: neutral; within the vehicle\'s limit)',
                        'rad'),
    'safe.wrench': Spec('safe-state wrench_cmd [X_tau N, M_tau N m, N_tau N m]', kind=FLOATS,
                        size=3),
}) | law_schema() | VEHICLE | mission.PARAMETERS | navigation.PARAMETERS \
    | input_parameters(('reference', 'odometry', 'water_velocity')) | answer_gate.PARAMETERS \
    | HEALTH | {'control_period': Spec('control period of the graph (checked against the '
                                    'differentiators; latest mode: the rate of the safe '
                                    'commands)', 's', **POSITIVE)}

# The parameters that cannot change while the node runs, and why; every other one
# (gains, actuator settings, the safe state, timeouts) is dynamic.
READ_ONLY = {
    'law': 'the control law is chosen at start (the states of one law mean nothing to '
           'another); restart the node with -p law:=...',
    'sync_mode': 'how the inputs are matched is chosen at start',
    'safe.reference_timeout': "the commands' offered deadline is fixed at start (a QoS "
                              'cannot change); restart the node to change it',
    'control_period': "the graph's control period is fixed at start (the plant steps with "
                      'it)',
    'vehicle.': 'the nominal vehicle model is fixed at start',
    **answer_gate.READ_ONLY,
    **mission.READ_ONLY,
    **navigation.READ_ONLY,
}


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


TIMEOUT_REASON = 'no new reference'


def safe_command(params, vehicle, source='autopilot node parameters'):
    """The safe-state Command from the safe.* parameters; ConfigError for a bad one
    (fins beyond the vehicle's fin_angle_max, propeller beyond prop_rpm_max)."""
    for key, limit, unit in (('safe.stern_plane', vehicle.fin_angle_max, 'rad'),
                             ('safe.rudder', vehicle.fin_angle_max, 'rad'),
                             ('safe.propeller', vehicle.prop_speed_max, 'rad/s')):
        value = params[key]
        if not (math.isfinite(value) and abs(value) <= limit):
            raise ConfigError(f'{source}: {key}: must be within +-{limit:.4g} {unit} (the '
                              f'vehicle limit), got {value!r}')
    wrench = PARAMETERS['safe.wrench'].check(params['safe.wrench'], f'{source}: safe.wrench')
    return Command(X_tau=float(wrench[0]), M_tau=float(wrench[1]), N_tau=float(wrench[2]),
                   prop_speed=float(params['safe.propeller']),
                   stern_plane=float(params['safe.stern_plane']),
                   rudder=float(params['safe.rudder']))


@dataclasses.dataclass(frozen=True)
class AutopilotConfig:
    """What the autopilot's start-up checks give: the law (a new one, from the registry;
    a change hands its gains and mapping to the running law) and the safe Command."""

    law: object
    safe: Command


def check_parameters(params, source='autopilot node parameters'):
    """Every check the node makes of its parameters, at start and of every change (the
    scenario loader's autopilot validator too): the AutopilotConfig, or ConfigError."""
    PARAMETERS.check(params, source)
    check_periods(params, source)
    check_health_period(params, source)
    try:
        vehicle = vehicle_from_parameters(params, source)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    return AutopilotConfig(make_autopilot(params['law'], params, vehicle, source),
                           safe_command(params, vehicle, source))


def command_is_finite(command):
    return all(math.isfinite(v) for v in (command.X_tau, command.M_tau, command.N_tau,
                                          command.prop_speed, command.stern_plane,
                                          command.rudder))


class AutopilotNode(GraphNode):
    """ROS shell of the autopilot law chosen by the parameter `law`."""

    PARAMETERS = PARAMETERS
    READ_ONLY = READ_ONLY

    def __init__(self):
        super().__init__('autopilot')
        params = self.parameter_values
        conditioning = navigation.make_navigation(params, 'autopilot node parameters')
        configured = self.configure(params)
        self.law, self.safe_cmd = configured.law, configured.safe
        self._init_timing(params)
        self._init_command_publishers()
        self.mission_end = mission.MissionEnd.from_parameters(params, 'autopilot')
        # The per-instant work (auv_controller.autopilot_step, the batch runner's too)
        self.stepper = AutopilotStep(self.law, self.mission_end, conditioning)
        self.end = self.stepper.end
        self.mission_pub = create_publisher(self, interfaces.MISSION_STATE, String)
        self.mission_pub.publish(String(data=mission.FOLLOWING))
        self.completion_sub = subscribe_completion(
            self, lambda instant_ns, _distance: self.end.complete_at(instant_ns))
        self._init_inputs(params)
        self.watchdog = self.create_timer(self._watchdog_period(), self._on_watchdog,
                                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        capped = getattr(getattr(self.law, 'gains', None), 'capped', ())
        self.get_logger().info(f'autopilot law {params["law"]}' + (
            f' (control_period {params["control_period"]:g} s caps ' + ', '.join(capped)
            + ')' if capped else ''))

    def _init_timing(self, params):
        """The safe state's bookkeeping, the sync mode and the commands' deadline."""
        self.reference_timeout = float(params['safe.reference_timeout'])
        self.safe_reason = ''         # why the safe state is commanded ('' = not safe)
        self.safe_stamp_ns = None     # stamp of the last safe command published
        self.safe_count = 0           # safe commands published
        self.safe_since = None        # monotonic time of the last reason to be safe
        self.command_ns = None        # stamp of the last command published
        self.last_instant_wall = None  # monotonic time of the last instant computed
        # A vehicle's driver: the safe state is commanded on the node's own clock.
        self.latest = params['sync_mode'] == 'latest'
        self.control_period = float(params['control_period'])
        # Lockstep: an instant is only due once the plant has published its odometry.
        self.lockstep = params['sync_mode'] == 'exact'
        # ... and on sim time the timeout counts simulated seconds (a lockstep plant waits
        # for the command, so its time stands still: a slow guidance is no fault).
        self.sim_clock = bool(self.get_parameter('use_sim_time').value)
        self.due_since = None         # monotonic time an odometry newer than the last
        #                               instant answered was first seen (lockstep)
        self.time_stopped = False     # the plant's time stopped (said once, until it steps)
        # The commands' deadline: the longest a driver can go without one while the node
        # lives (the reference timeout, then the safe stream at the control rate).
        self.command_deadline = self.reference_timeout + 2.0 * self.control_period

    def _init_command_publishers(self):
        """wrench_cmd and actuator_cmd (with a deadline a driver watches, latest mode) and
        the law's internals."""
        qos = {}
        if self.latest:
            qos = {topic: watched_qos(topic, self.command_deadline)
                   for topic in (interfaces.WRENCH_CMD, interfaces.ACTUATOR_CMD)}
        self.wrench_pub = create_publisher(self, interfaces.WRENCH_CMD, WrenchStamped,
                                           qos.get(interfaces.WRENCH_CMD))
        self.actuator_pub = create_publisher(self, interfaces.ACTUATOR_CMD, JointState,
                                             qos.get(interfaces.ACTUATOR_CMD))
        self.internals_pub = create_publisher(self, interfaces.AUTOPILOT_INTERNALS, JointState)

    def _init_inputs(self, params):
        """The lockstepped inputs (reference, odometry, water velocity) behind the answer
        gate, and the node's health."""
        # Odometry once the recorder's subscriptions have matched the commands' publishers.
        self.gate = answer_gate.AnswerGate(self, (self.actuator_pub, self.wrench_pub),
                                           params['recorded_by'])
        self.inputs = LockstepInputs(self, (
            ('reference', interfaces.REFERENCE, JointState, read_reference),
            ('odometry', interfaces.ODOMETRY, Odometry, read_odometry),
            ('water_velocity', interfaces.WATER_VELOCITY, TwistStamped, read_twist),
        ), trigger='reference', mode=params['sync_mode'], compute=self._compute,
            max_jump=params['max_stamp_jump'], on_fault=self._on_fault,
            on_recover=self._on_recover, freeze_after_fault=True, gate=self.gate)
        self.health = Health(self, 'auv_controller/autopilot', params['health_period'],
                             values=self._health_values)
        self.health.inputs = self.inputs
        self.health.message = 'waiting for the first instant'
        self.inputs.on_inputs = self._on_inputs

    # --- Parameters ---
    def configure(self, values):
        """The AutopilotConfig of `values`, by the start-up checks (check_parameters)."""
        return check_parameters(values)

    def reconfigure(self, configured, changes):
        """Gains, actuator mapping, safe state and timeouts from the next instant on; the
        law's states are kept."""
        self.safe_cmd = configured.safe
        self.law.retune(configured.law.gains, configured.law.mapping)
        self.reference_timeout = float(self.parameter_values['safe.reference_timeout'])
        self.watchdog.timer_period_ns = int(self._watchdog_period() * 1e9)
        self.health.set_period(self.parameter_values['health_period'])
        self.inputs.set_max_jump(self.parameter_values['max_stamp_jump'])

    def _watchdog_period(self):
        """Wall s between the watchdog's looks: the control period on a vehicle's driver
        (the rate of the safe commands), a quarter of the reference timeout in lockstep."""
        return self.control_period if self.latest else self.reference_timeout / 4.0

    def own_stamp_ns(self):
        """A safe command's stamp on a vehicle's driver: the node's clock, and after
        every command published before (a driver may refuse stamps going backwards)."""
        now = self.get_clock().now().nanoseconds
        return now if self.command_ns is None else max(now, self.command_ns + 1)

    def on_shutdown(self):
        """The node's last act: the safe command (propeller stopped, fins neutral, or
        safe.*), acknowledged by the subscribers before the node goes (at most 1 s).
        Stamped with the newest odometry if no command answered it yet (a lockstepped
        plant waits for it), else 1 ns after the last instant answered: it never stands
        for an instant that has its command."""
        if not self.context.ok():
            return
        answered = [s for s in (self.inputs.last_ns, self.safe_stamp_ns) if s is not None]
        newest = self.inputs.newest_ns.get('odometry')
        if self.latest:
            stamp_ns = self.own_stamp_ns()
        elif answered and (newest is None or newest <= max(answered)):
            stamp_ns = max(answered) + 1
        else:
            stamp_ns = newest if newest is not None else self.get_clock().now().nanoseconds
        self.publish_safe(stamp_ns, fault=False)
        for publisher in (self.actuator_pub, self.wrench_pub):
            publisher.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info(f'shutdown: safe command sent, stamped {stamp_ns * 1e-9:.9f} s')

    def _end_mission(self, stamp_ns):
        """Switch to the end behaviour (the first instant after the path's end): say so
        on mission/state (latched), /diagnostics and the log."""
        state = self.mission_end.state(True)
        what = ('propeller stopped, fins neutral' if state == 'stop' else
                f'loitering on the {self.mission_end.loiter_radius:g} m circle about the '
                f"path's end at {self.mission_end.loiter_speed:g} m/s")
        text = (f'mission complete (path end at t = {self.end.completed_ns * 1e-9:.3f} s): '
                f'{state} from t = {stamp_ns * 1e-9:.3f} s, {what}')
        self.mission_pub.publish(String(data=state))
        self.get_logger().info(text)
        self.health.report(DiagnosticStatus.OK, text, stamp_ns)

    def _compute(self, stamp_ns, dt, inputs):
        if self.time_stopped:      # the plant steps again
            self.time_stopped = False
            if not self.safe_reason:
                self.health.message = 'computing'
        if self.stepper.switch(stamp_ns):
            self._end_mission(stamp_ns)
        if self.latest and self.safe_reason and not self.inputs.inputs_alive(self.safe_since):
            return None   # the safe stream goes on until every input is fresh again
        eta, nu = inputs['odometry']
        command = self.stepper.step(stamp_ns, dt, inputs['reference'], eta, nu,
                                    inputs['water_velocity'])
        if self.stepper.stopped:   # STOP: no internals
            stamp = ns_to_stamp(stamp_ns)
            self.last_instant_wall = time.monotonic()
            self.command_ns = stamp_ns
            return [(self.wrench_pub, wrench_message(stamp, command)),
                    (self.actuator_pub, actuator_message(stamp, command))]
        if not command_is_finite(command):
            raise ValueError(f'the {self.law.__class__.__name__} command is not finite: '
                             f'X {command.X_tau}, M {command.M_tau}, N {command.N_tau}')
        self.last_instant_wall = time.monotonic()
        self.command_ns = stamp_ns
        stamp = ns_to_stamp(stamp_ns)
        fields = self.law.INTERNAL_FIELDS
        return [
            (self.wrench_pub, wrench_message(stamp, command)),
            (self.actuator_pub, actuator_message(stamp, command)),
            (self.internals_pub, named_vector(stamp, fields, [command.internals[f] for f in fields],
                                              frame_id=frames.BODY_FRAME))]

    # --- Safe state ---
    def _on_fault(self, name, stamp_ns, text):
        if self.latest:
            self.go_safe(text, self.own_stamp_ns())
            return
        done = self.inputs.last_ns
        self.go_safe(text, stamp_ns if done is None else max(stamp_ns, done))

    def _on_inputs(self, changes):
        """Latest mode: an input named missing, stale or frozen is the safe state once an
        instant has been computed; before the first (the graph starting, a new driver's
        discovery) the safe command is already streaming (_watch_driver) and the status
        says, at WARN, what is awaited."""
        dead = [c.text for c in changes if c.state != ALIVE]
        if not dead:
            return
        if self.last_instant_wall is not None:
            self.go_safe('; '.join(dead), self.own_stamp_ns())
        elif not self.safe_reason:
            self.health.report(DiagnosticStatus.WARN, 'waiting for the first instant: '
                               + '; '.join(dead))

    def _on_recover(self, stamp_ns):
        self.get_logger().info(f'safe state left at t = {stamp_ns * 1e-9:.3f} s: '
                               f'{self.law.__class__.__name__} commands again')
        self.safe_reason = ''
        self.health.report(DiagnosticStatus.OK, f'recovered at {stamp_ns * 1e-9:.3f} s',
                           stamp_ns)

    def _on_watchdog(self):
        """No instant within reference_timeout (armed by the first): safe state; while
        safe for that reason, answer every newer odometry with the safe command.

        In lockstep the timeout counts from when an instant became due (an odometry newer
        than the last instant answered: the plant waits for its command), on sim time in
        simulated seconds: the node's /clock ahead of the last instant by more than the
        timeout (a plant that advances without the command: realtime); a lockstep plant
        waits for it, its time stands still, and a slow guidance is no fault. With none, the
        simulated time has stopped (the plant reached its end, is being stopped, paused
        or died: the runner names a death): no command is due and no reference missing,
        so this is said once at INFO, not an error. On `latest` (a vehicle's driver) the
        timeout counts from the last instant, as before."""
        if self.latest:
            self._watch_driver()
            return
        last = self.inputs.last_ns
        if self.last_instant_wall is None or last is None:
            return
        newest = max(self.inputs.newest_ns.get('odometry', last), last)
        answered = max(last, self.safe_stamp_ns or last)
        due = newest > answered
        now = time.monotonic()
        if self.safe_reason.startswith(TIMEOUT_REASON):
            if due:
                self.publish_safe(newest)
            return
        since = self.last_instant_wall
        if self.lockstep:
            if not due:
                self.due_since = None
                if not self.time_stopped and now - since > self.reference_timeout:
                    self.time_stopped = True
                    text = (f'no new instant since t = {last * 1e-9:.3f} s and no newer '
                            'odometry: the simulated time stopped (the plant ended or is not '
                            'stepping); no command is due')
                    self.get_logger().info(text)
                    if not self.safe_reason:   # a fault's ERROR stands until recovered
                        self.health.report(DiagnosticStatus.OK, text, last)
                return
            if self.sim_clock:
                behind = (self.get_clock().now().nanoseconds - last) * 1e-9
                if behind > self.reference_timeout:
                    self.go_safe(f'{TIMEOUT_REASON} within {self.reference_timeout} s of '
                                 f'simulated time (last instant {last * 1e-9:.3f} s, clock '
                                 f'{last * 1e-9 + behind:.3f} s)', newest)
                return
            if self.due_since is None:
                self.due_since = now
            since = max(since, self.due_since)
        if now - since > self.reference_timeout:
            self.go_safe(f'{TIMEOUT_REASON} within {self.reference_timeout} s '
                         f'(last instant {last * 1e-9:.3f} s)', newest, publish=due)

    def _watch_driver(self):
        """Latest mode, every control period: the safe state while it lasts is a command
        every period, stamped with the node's clock; no fresh instant within the
        reference timeout (after the first) enters it. Before the first instant (waiting
        for the driver) the safe command goes out every period too, not as a fault: a
        driver sees commands at the control rate from the node's start."""
        if self.safe_reason:
            self.publish_safe(self.own_stamp_ns())
            return
        if self.last_instant_wall is None:
            self.publish_safe(self.own_stamp_ns(), fault=False)
            return
        quiet = time.monotonic() - self.last_instant_wall
        if quiet > self.reference_timeout:
            self.go_safe(f'{TIMEOUT_REASON} within {self.reference_timeout} s (last instant '
                         f'{self.inputs.last_ns * 1e-9:.3f} s, {quiet:.2f} s ago)',
                         self.own_stamp_ns())

    def go_safe(self, reason, stamp_ns, publish=True):
        """Command the safe state stamped `stamp_ns` (unless not `publish`); ERROR on
        /diagnostics."""
        entering = not self.safe_reason
        if entering or (reason.startswith(TIMEOUT_REASON) and not self.latest):
            self.get_logger().error(f'safe state: {reason}')
        self.safe_reason = reason
        self.safe_since = time.monotonic()
        # Frozen integrators: the next instant computed steps with dt = 0.
        self.inputs.faulted = True
        # One safe command per instant: on entering, and for every newer stamp.
        if publish and (entering or self.safe_stamp_ns is None
                        or stamp_ns > self.safe_stamp_ns):
            self.publish_safe(stamp_ns)
        self.health.report(DiagnosticStatus.ERROR, f'safe state: {reason}', stamp_ns)

    def publish_safe(self, stamp_ns, fault=True):
        """The safe command stamped `stamp_ns`; counted in safe_commands (a run's verdict:
        a fault) unless not `fault` (the shutdown's last act)."""
        stamp = ns_to_stamp(stamp_ns)
        self.wrench_pub.publish(wrench_message(stamp, self.safe_cmd))
        self.actuator_pub.publish(actuator_message(stamp, self.safe_cmd))
        self.safe_stamp_ns = stamp_ns
        self.command_ns = stamp_ns if self.command_ns is None else max(self.command_ns, stamp_ns)
        self.safe_count += bool(fault)

    def _health_values(self):
        values = input_counters(self.inputs)
        values.update(safe='true' if self.safe_reason else 'false',
                      safe_reason=self.safe_reason or 'none',
                      safe_commands=self.safe_count,
                      mission=self.mission_end.state(self.end.ended))
        return values


def main(args=None):
    """Entry point `autopilot` of auv_controller."""
    run_node(AutopilotNode, 'autopilot', args)


if __name__ == '__main__':
    main()
