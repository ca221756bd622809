"""The plant node (`auv_dynamics plant`): the simulated REMUS-100, owner of /clock.

Thin shell around `auv_dynamics.plant.Plant`: parameters, messages, timing. Lockstep
(docs/plant.md): at each instant t_k it publishes /clock, water_velocity,
actuator_state, truth/current, truth/state, plant/status and LAST odometry, all stamped
t_k; when the command stamped t_k arrives it advances to t_{k+1}, however long that takes:
simulated time stands still while it waits, so a slow node (a loaded machine) changes
nothing of the run. If the command has not come within `step_timeout` wall seconds the
plant reports the instant held up (ERROR on /diagnostics naming the node that has not
answered, auv_common.liveness; counted as `hangs`) and goes on waiting. Only a real-time
plant misses deadlines; it holds t_0, as a lockstep plant does, until its start gate
opens (odometry has start_subscribers / graph_subscribers), and only then starts its
wall-clock steps. Before the first command it re-publishes t_0 every
`startup_republish_period` wall seconds (discovery). Commands stamped before t_k are
ignored (duplicates); stamped after it, refused and counted (auv_common.stamps); a
malformed, non-finite or out-of-range command (beyond the actuators' limits) is
refused and counted, and the plant waits for a good command of t_k (docs/faults.md).
The node runs on the wall (steady) clock, never on sim time.
"""

import math
import time
from typing import NamedTuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from auv_common import frames, interfaces as itf, liveness
from auv_common.params import ConfigError, vehicle_from_parameters
from auv_common.schema import BOOL, INT, POSITIVE, STR, Schema, Spec
from auv_common.stamps import AHEAD, classify_stamp
from auv_common.graph_node import GraphNode, run_node
from auv_common.ros_io import (Z_VARIANCE, create_publisher, create_subscription,
                               fill_odometry, fill_twist, ns_to_stamp, qos_for, seconds_to_ns,
                               stamp_to_ns, subscribe_completion, wire_reader)
from auv_common.cdr import header_stamp_ns
from auv_common.vehicle import VEHICLE
from auv_dynamics import plant as plant_core, sensors
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig, WrenchCommand

MODES = ('lockstep', 'realtime')
GATE_PERIOD_S = 0.02     # wall s between two looks of a real-time plant's closed start gate
ACK_WAIT_AT_END = 10.0   # wall s, at most, for the last status when ending by itself
HELD_STATUS_PERIOD = 1.0  # wall s between status messages of a plant that has stopped advancing
# The largest actuator_cmd the plant converts (serialized bytes; the autopilot's three
# joints take some 150): a larger one (a rogue 10^6-joint message) is refused from its
# length alone and counted, before any conversion (no stall, no memory taken).
MAX_COMMAND_BYTES = 16 * 1024

PARAMETERS = Schema({
    'mode': Spec('lockstep (advance on the command of t_k) or realtime (one period per wall '
                 'period)', kind=STR, choices=MODES),
    'step_timeout': Spec('lockstep: wall time without the command of t_k after which the '
                         'plant reports the instant held up, naming the node (it goes on '
                         'waiting)', 's', **POSITIVE),
    'startup_republish_period': Spec('wall time between re-publications of t_0 before the '
                                     'first command', 's', **POSITIVE),
    'start_subscribers': Spec('hold t_0 back (lockstep, and a real-time plant its wall-clock '
                              'steps) until odometry has this many subscribers (the graph and '
                              'the recorder); 0: start at once', kind=INT, low=0),
    'graph_subscribers': Spec('the odometry subscribers of the graph the launch file '
                              'starts (it sets them); the plant holds t_0 until odometry has '
                              'the larger of start_subscribers and this (a node recording its '
                              "answers, recorded_by, listens once the recorder's "
                              'subscriptions to them have matched)', kind=INT, low=0),
    'start_settle': Spec('wall time to wait after start_subscribers is reached (discovery '
                         'of the other endpoints)', 's', low=0.0),
    'duration': Spec('simulated time after which the plant stops advancing; 0 = unlimited',
                     's', low=0.0),
    'stop_at_path_end': Spec('lockstep: stop advancing at the instant the path node reports '
                             'the path complete (path/complete), so a run ends there exactly',
                             kind=BOOL),
    'exit_at_end': Spec('once the plant has stopped advancing (duration, or the path complete '
                        'with stop_at_path_end) its process ends, exit 0, after its last '
                        'status is acknowledged: the launch file ends with it '
                        '(on_exit="shutdown")', kind=BOOL),
    'end_readers': Spec('with exit_at_end: the readers of plant/status and /diagnostics (the '
                        'runner, a recorder) the exit waits for, matched and acknowledged (at '
                        'most ACK_WAIT_AT_END wall s); 0: one reader, whoever it is', kind=INT,
                        low=0),
    'diagnostics_period': Spec('simulated time between /diagnostics and plant/status '
                               'messages', 's', **POSITIVE),
})
PARAMETERS = plant_core.PARAMETERS | PARAMETERS | sensors.PARAMETERS | VEHICLE

# What cannot change while the plant runs, and why: the simulated scenario (vehicle, model,
# current, uncertainty, initial state) and the stepping. Dynamic: step_timeout,
# startup_republish_period, start_settle, duration, exit_at_end, end_readers,
# diagnostics_period.
_SCENARIO = 'the simulated scenario is fixed at start; restart the plant to change it'
READ_ONLY = {
    'control_period': "the graph's control period is fixed at start",
    'mode': 'the stepping (lockstep or realtime) is chosen at start',
    'command_input': 'the command subscription is made at start',
    'model': _SCENARIO, 'integration_step': _SCENARIO, 'initial.': _SCENARIO,
    'current.': _SCENARIO, 'uncertainty.': _SCENARIO, 'vehicle.': _SCENARIO,
    'sensors.': _SCENARIO,
    'start_subscribers': 'used only before the first step',
    'graph_subscribers': 'used only before the first step',
    'stop_at_path_end': 'the path/complete subscription is made at start',
}


class PlantSetup(NamedTuple):
    """What the plant's parameters make: the simulated vehicle, its configuration and the
    sensor model (None when sensors.enabled is false: the plant reports the truth)."""

    plant: Plant
    config: PlantConfig
    sensors: sensors.SensorModel | None


def check_parameters(values, source='plant'):
    """Every start-up check of the plant's parameters (the node's configure and the
    scenario loader), rclpy's use_sim_time too when `values` has it: the PlantSetup, or
    ConfigError naming the key."""
    if values.get('use_sim_time'):
        raise ConfigError(f'{source}: use_sim_time: must be false: the plant publishes /clock '
                          'and runs on the wall clock (config/plant.yaml)')
    PARAMETERS.check(values, source)
    try:
        vehicle = vehicle_from_parameters(values, f'{source} parameters')
        config = PlantConfig.from_parameters(values)
        return PlantSetup(Plant(vehicle, config), config,
                          sensors.make_sensors(values, config.control_period))
    except (ValueError, ArithmeticError) as error:
        raise ConfigError(f'{source}: {error}') from None


class PlantNode(GraphNode):
    """The simulated vehicle on the graph."""

    PARAMETERS = PARAMETERS
    READ_ONLY = READ_ONLY

    def __init__(self):
        super().__init__('plant')
        values = self.parameter_values
        self.mode = values['mode']
        setup = self.configure(
            {**values, 'use_sim_time': self.get_parameter('use_sim_time').value})
        self.plant, self.config, self.sensors = setup.plant, setup.config, setup.sensors
        self.period_ns = seconds_to_ns(self.config.control_period)
        self._set_timing(values)
        self._init_counts(values)
        self._make_publishers()
        # path/complete before the command: of the two arriving together, it is taken first.
        self.path_complete = False
        self.stop_at_path_end = bool(values['stop_at_path_end'])
        if self.stop_at_path_end:
            self.sub_complete = subscribe_completion(self, self.on_path_complete)
        self._subscribe_commands()
        # The nodes' health (lockstep): who holds up an instant (auv_common.liveness).
        self.statuses = {}   # status name -> ({key: value}, monotonic time received)
        if self.mode == 'lockstep':
            self.sub_diag = create_subscription(self, itf.DIAGNOSTICS.name, DiagnosticArray,
                                                self.on_diagnostics, qos_for(itf.DIAGNOSTICS))
        self._make_messages()
        self._make_timers(values)
        self.get_logger().info(
            f'plant ready: {self.config.model} model, {self.config.command_input} input, '
            f'{self.mode}, period {self.config.control_period} s, RK4 step '
            f'{self.config.integration_step} s')
        if self.gate_open:
            self.republish_t0()

    def _init_counts(self, values):
        """The counts and the start gate's state, before the first step."""
        self.steps = 0
        self.missed = 0   # realtime: periods without a new command
        self.hangs = 0    # lockstep: instants held up beyond step_timeout
        self.last_hang = ''
        self.waiting_since = None  # monotonic time t_k was published (lockstep)
        self.rejected = 0  # commands ignored as malformed, not finite or out of range
        self.refused_stamps = 0  # commands ignored as stamped after the current instant
        self.stopped = False
        self.started_wall = None
        self.start_subscribers = max(int(values['start_subscribers']),
                                     int(values['graph_subscribers']))
        self.gate_open = self.start_subscribers == 0
        self.gate_reached = None  # monotonic time the subscriber count was reached
        self.last_republish = None
        self.last_command = (ActuatorCommand(self.plant.act[0], self.plant.act[1],
                                             self.plant.act[2])
                             if self.config.command_input == 'actuator'
                             else WrenchCommand(0.0, 0.0, 0.0))
        self.new_command = False
        self.last_cmd_ns = -1

    def _make_publishers(self):
        self.pub_clock = create_publisher(self, itf.CLOCK, ClockMsg)
        self.pub_odom = create_publisher(self, itf.ODOMETRY, Odometry)
        self.pub_water = create_publisher(self, itf.WATER_VELOCITY, TwistStamped)
        self.pub_act = create_publisher(self, itf.ACTUATOR_STATE, JointState)
        self.pub_current = create_publisher(self, itf.TRUE_CURRENT, Vector3Stamped)
        self.pub_truth = create_publisher(self, itf.TRUE_STATE, JointState)
        self.pub_status = create_publisher(self, itf.PLANT_STATUS, JointState)
        self.pub_diag = create_publisher(self, itf.DIAGNOSTICS, DiagnosticArray)
        if self.sensors is not None:  # the truth beside the measurements (docs/sensors.md)
            self.pub_true_odom = create_publisher(self, itf.TRUE_ODOMETRY, Odometry)
            self.pub_true_water = create_publisher(self, itf.TRUE_WATER_VELOCITY, TwistStamped)
            self.msg_true_odom = Odometry()
            self.msg_true_water = TwistStamped()

    def _subscribe_commands(self):
        """actuator_cmd (raw: its size is checked first) or wrench_cmd."""
        if self.config.command_input == 'actuator':
            self.read_command = wire_reader(JointState)
            self.sub_cmd = create_subscription(self, itf.ACTUATOR_CMD.name, JointState,
                                               self.on_actuator_bytes,
                                               qos_for(itf.ACTUATOR_CMD), raw=True)
        else:
            self.sub_cmd = create_subscription(self, itf.WRENCH_CMD.name, WrenchStamped,
                                               self.on_wrench_cmd, qos_for(itf.WRENCH_CMD))

    def _make_messages(self):
        """The messages, built once and refilled each step."""
        self.msg_clock = ClockMsg()
        self.msg_odom = Odometry()
        if self.sensors is not None:   # the declared depth uncertainty (docs/sensors.md)
            self.msg_odom.pose.covariance[Z_VARIANCE] = self.sensors.depth_variance()
        self.msg_water = TwistStamped()
        self.msg_act = JointState()
        self.msg_act.name = list(itf.ACTUATOR_JOINTS)
        self.msg_current = Vector3Stamped()
        self.msg_current.header.frame_id = frames.WORLD_FRAME
        self.msg_truth = JointState()
        self.msg_truth.name = list(itf.TRUE_STATE_FIELDS)
        self.msg_truth.velocity = [0.0] * len(itf.TRUE_STATE_FIELDS)
        self.msg_status = JointState()
        self.msg_status.name = list(itf.PLANT_STATUS_FIELDS)
        self.msg_status.velocity = [0.0] * len(itf.PLANT_STATUS_FIELDS)

    def _make_timers(self, values):
        """Lockstep: the start-up and step-timeout timers; realtime: the wall-clock steps
        at once (gate open) or the start-up timer that opens the gate."""
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timeout_timer = None
        self.realtime_timer = None
        self.stopped_wall = None
        if self.mode == 'lockstep':
            self.startup_timer = self.create_timer(min(0.05, self.republish_period),
                                                   self.on_startup, clock=steady)
            self.timeout_timer = self.create_timer(values['step_timeout'], self.on_timeout,
                                                   clock=steady)
            self.timeout_timer.cancel()
        elif self.gate_open:
            self.startup_timer = None
            self.start_realtime()
        else:   # the wall-clock steps start once the gate opens (on_startup)
            self.startup_timer = self.create_timer(GATE_PERIOD_S, self.on_startup,
                                                   clock=steady)

    # --- Parameters ---
    def configure(self, values):
        """The PlantSetup of `values` (check_parameters)."""
        return check_parameters(values)

    def _set_timing(self, values):
        self.duration = float(values['duration'])
        self.diag_every = max(1, int(round(values['diagnostics_period']
                                           / self.config.control_period)))
        self.start_settle = float(values['start_settle'])
        self.republish_period = float(values['startup_republish_period'])
        self.exit_at_end = bool(values['exit_at_end'])
        self.end_readers = int(values['end_readers'])

    def reconfigure(self, configured, changes):
        """Timeouts and periods from the next step on (the simulation itself is
        read-only)."""
        self._set_timing(self.parameter_values)
        if self.timeout_timer is not None:
            self.timeout_timer.timer_period_ns = seconds_to_ns(
                self.parameter_values['step_timeout'])
            if self.stopped:
                self.timeout_timer.cancel()

    # --- Commands ---
    def on_actuator_bytes(self, data):
        """A serialized actuator_cmd: refused (counted) beyond MAX_COMMAND_BYTES or
        when it is not a JointState, else on_actuator_cmd."""
        if len(data) > MAX_COMMAND_BYTES:
            try:
                stamp = f'{header_stamp_ns(data) * 1e-9:.3f} s'
            except ValueError:
                stamp = '?'
            self.reject(f'ignoring actuator_cmd stamped {stamp}: {len(data)} bytes, more '
                        f'than a command ({MAX_COMMAND_BYTES} bytes at most)')
            return
        try:
            msg = self.read_command(data)
        except Exception as error:  # noqa: BLE001 - ValueError, or rclpy's for other CDR
            self.reject(f'ignoring malformed actuator_cmd: {error}')
            return
        self.on_actuator_cmd(msg)

    def on_actuator_cmd(self, msg):
        try:
            index = {name: i for i, name in enumerate(msg.name)}
            missing = [j for j in itf.ACTUATOR_JOINTS if j not in index]
            if missing:
                raise ValueError(f'actuator_cmd lacks joints {missing}')
            if len(msg.velocity) != len(msg.name) or len(msg.position) != len(msg.name):
                raise ValueError(f'actuator_cmd needs position and velocity for every joint '
                                 f'(name {len(msg.name)}, position {len(msg.position)}, '
                                 f'velocity {len(msg.velocity)})')
            # Every joint's values finite, the ones the plant does not use too (a NaN
            # anywhere is a broken sender: the command is not trusted).
            bad = [name for i, name in enumerate(msg.name)
                   if not (math.isfinite(msg.position[i]) and math.isfinite(msg.velocity[i])
                           and (i >= len(msg.effort) or math.isfinite(msg.effort[i])))]
            if bad:
                raise ValueError(f'actuator_cmd not finite on joints {bad[:4]}')
            command = ActuatorCommand(float(msg.velocity[index[itf.PROPELLER]]),
                                      float(msg.position[index[itf.STERN_PLANE]]),
                                      float(msg.position[index[itf.RUDDER]]))
            problem = self.plant.limits.out_of_range(*command)
            if problem:
                raise ValueError(f'actuator_cmd out of range: {problem}')
        except ValueError as error:
            self.reject(f'ignoring bad actuator_cmd stamped '
                        f'{stamp_to_ns(msg.header.stamp) * 1e-9:.3f} s: {error}')
            return
        self.on_command(stamp_to_ns(msg.header.stamp), command)

    def on_wrench_cmd(self, msg):
        f, t = msg.wrench.force, msg.wrench.torque
        command = WrenchCommand(float(f.x), float(t.y), float(t.z))
        if not all(math.isfinite(v) for v in (command.X, command.M, command.N)):
            self.reject(f'ignoring non-finite wrench_cmd stamped '
                        f'{stamp_to_ns(msg.header.stamp) * 1e-9:.3f} s: {command}')
            return
        self.on_command(stamp_to_ns(msg.header.stamp), command)

    def reject(self, text):
        """A command not used for its content (logged, throttled; counted in plant/status
        and on /diagnostics, WARN)."""
        self.rejected += 1
        self.get_logger().error(text, throttle_duration_sec=1.0)
        self.publish_diagnostics(f'{self.rejected} commands rejected, last: {text}')

    def refuse_stamp(self, stamp_ns, expected_ns):
        """A command stamped after the instant being computed: refused (logged once;
        counted in plant/status and on /diagnostics, WARN)."""
        self.refused_stamps += 1
        text = (f'command stamped {stamp_ns * 1e-9:.3f} s refused: after the instant being '
                f'computed, t = {expected_ns * 1e-9:.3f} s')
        if self.refused_stamps == 1:
            self.get_logger().error(f'{text} (further ones are counted, not logged)')
        self.publish_diagnostics(f'{self.refused_stamps} commands refused for their stamp, '
                                 f'last: {text}')

    def on_path_complete(self, _completion_ns, _distance):
        self.path_complete = True

    def on_command(self, stamp_ns, command):
        if self.stopped:
            return
        if self.path_complete and self.mode == 'lockstep':
            # The path completed at the instant this command answers (t_k): stay at t_k.
            self.stop(f'path complete at t = {self.plant.t:.1f} s')
            return
        expected = self.plant.k * self.period_ns
        # The plant owns the clock: a command for an instant it has not reached is no
        # command (auv_common.stamps, bound 0).
        if classify_stamp(stamp_ns, None, expected, 0) == AHEAD:
            self.refuse_stamp(stamp_ns, expected)
            return
        if self.mode == 'realtime':
            if stamp_ns > self.last_cmd_ns:
                self.last_cmd_ns = stamp_ns
                self.last_command = command
                self.new_command = True
            return
        if stamp_ns != expected:
            return  # older: a duplicate or a late answer to a step already advanced
        if self.startup_timer is not None:
            self.startup_timer.cancel()
            self.destroy_timer(self.startup_timer)
            self.startup_timer = None
        if self.last_hang.startswith(f'no command for t = {self.plant.t:.3f} s '):
            self.get_logger().warning(
                f'the command of t = {self.plant.t:.3f} s came after '
                f'{time.monotonic() - self.waiting_since:.1f} s: going on')
        self.last_command = command
        self.advance(command)

    # --- Timing ---
    def on_startup(self):
        """Before the first command: open the start gate once enough subscribers are
        there (and settled), then re-publish t_0 every startup_republish_period."""
        now = time.monotonic()
        if not self.gate_open:
            if self.pub_odom.get_subscription_count() < self.start_subscribers:
                self.gate_reached = None
                return
            if self.gate_reached is None:
                self.gate_reached = now
            if now - self.gate_reached < self.start_settle:
                return
            self.gate_open = True
            self.get_logger().info(f'{self.pub_odom.get_subscription_count()} subscribers: '
                                   f'starting')
            if self.mode == 'realtime':
                self.startup_timer.cancel()
                self.destroy_timer(self.startup_timer)
                self.startup_timer = None
                self.republish_t0()
                self.start_realtime()
                return
        if self.plant.k == 0 and (self.last_republish is None
                                  or now - self.last_republish >= self.republish_period):
            self.republish_t0()

    def republish_t0(self):
        self.last_republish = time.monotonic()
        self.publish_state(self.plant.output())
        self.publish_status()

    def on_diagnostics(self, msg):
        now = time.monotonic()
        for status in msg.status:
            self.statuses[status.name] = ({kv.key: kv.value for kv in status.values}, now)

    def holder(self):
        """Who holds up the instant being computed (auv_common.liveness.who_holds): the
        nodes of the chain as the graph and their /diagnostics show them."""
        now = time.monotonic()
        present = {name for name, namespace in self.get_node_names_and_namespaces()
                   if namespace == self.get_namespace()}
        views = {}
        for name in liveness.CHAIN:
            values, received = self.statuses.get(liveness.STATUS_NAMES[name], ({}, None))
            views[name] = liveness.NodeView(
                last_instant_ns=liveness.last_instant_ns(values),
                status_age_s=None if received is None else now - received,
                gone='' if name in present else 'is not in the ROS graph (it died or never '
                                                 'started)')
        return liveness.who_holds(self.plant.k * self.period_ns, views,
                                  liveness.silence_bound())

    def on_timeout(self):
        """No command for t_k within step_timeout (and every step_timeout after): the
        instant is held up. Reported (ERROR, naming the node), counted once per instant;
        the plant goes on waiting: simulated time does not advance on a held command."""
        if self.stopped:
            return
        if self.path_complete and self.mode == 'lockstep':
            self.stop(f'path complete at t = {self.plant.t:.1f} s')
            return
        waited = time.monotonic() - (self.waiting_since or time.monotonic())
        first = not self.last_hang.startswith(f'no command for t = {self.plant.t:.3f} s ')
        if first:
            self.hangs += 1
        self.last_hang = (f'no command for t = {self.plant.t:.3f} s for {waited:.1f} s '
                          f'(step_timeout): {self.holder()}')
        self.get_logger().error(f'{self.last_hang}; still waiting')
        self.publish_diagnostics(self.last_hang, level=DiagnosticStatus.ERROR)

    def start_realtime(self):
        """The real-time plant's wall-clock steps, one per control period from now (t_0
        is published): started once the start gate is open, as a lockstep plant's first
        step waits for it."""
        self.realtime_timer = self.create_timer(
            self.config.control_period, self.on_realtime_tick,
            clock=Clock(clock_type=ClockType.STEADY_TIME))

    def on_realtime_tick(self):
        if self.stopped:
            return
        if not self.new_command and self.steps > 0:
            self.missed += 1
            if self.missed == 1:   # named once; the count is on plant/status, /diagnostics
                self.get_logger().warning(
                    f'deadline missed: no command for t = {self.plant.t:.3f} s within one '
                    f'period; advancing on the last one (further ones are counted, '
                    f'missed_deadlines)')
        self.new_command = False
        self.advance(self.last_command)

    def advance(self, command):
        if self.started_wall is None:
            self.started_wall = time.monotonic()
        out = self.plant.step(command)
        self.steps += 1
        self.publish_state(out)
        if self.steps % self.diag_every == 0:
            self.publish_diagnostics()
        if self.duration > 0.0 and out.t >= self.duration - 1e-9:
            self.stop(f'duration {self.duration} s reached')
        elif self.timeout_timer is not None:
            self.waiting_since = time.monotonic()
            self.timeout_timer.reset()

    def stop(self, why):
        """Stop advancing for good (the state of the last instant stays published, the
        status repeated every HELD_STATUS_PERIOD wall s)."""
        self.stopped = True
        self.stopped_wall = time.monotonic()   # the real-time factor is that of the run
        for timer in (self.timeout_timer, self.realtime_timer):
            if timer is not None:
                timer.cancel()
        self.publish_diagnostics()
        # Holding its last instant, the plant repeats its (final) status every
        # HELD_STATUS_PERIOD wall s: a monitor that matched it late, on a loaded machine,
        # still learns how the run ended without waiting for the plant to be stopped.
        self.create_timer(HELD_STATUS_PERIOD, self.publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        counts = (f'{self.missed} missed deadlines' if self.mode == 'realtime'
                  else f'{self.hangs} instants held up beyond step_timeout')
        self.get_logger().info(f'{why} after {self.steps} steps ({counts}): stopped advancing'
                               f'{"; exiting (exit_at_end)" if self.exit_at_end else ""}')
        if self.exit_at_end:   # run_node ends the spin, sends the last status, exits 0
            self.finish(0)

    # --- Output ---
    def real_time_factor(self):
        if self.started_wall is None:
            return 0.0
        wall = (self.stopped_wall or time.monotonic()) - self.started_wall
        return self.plant.t / wall if wall > 0.0 else 0.0

    def publish_state(self, out):
        stamp = ns_to_stamp(out.k * self.period_ns)
        self.msg_clock.clock = stamp
        self.pub_clock.publish(self.msg_clock)
        # With the sensor model, odometry and water_velocity carry the measurement this
        # instant delivers (stamped t_k all the same, docs/sensors.md), the truth goes to
        # truth/*.
        measured = out if self.sensors is None else self.sensors.measure(out)
        self.pub_water.publish(fill_twist(self.msg_water, stamp, measured.nu_r))
        a = self.msg_act
        a.header.stamp = stamp
        a.position = [0.0, out.actuators[1], out.actuators[2]]
        a.velocity = [out.actuators[0], out.actuator_rates[1], out.actuator_rates[2]]
        self.pub_act.publish(a)
        c = self.msg_current
        c.header.stamp = stamp
        c.vector.x, c.vector.y, c.vector.z = out.current_ned
        self.pub_current.publish(c)
        t = self.msg_truth
        t.header.stamp = stamp
        t.position = [out.alpha, out.beta, out.alpha_r, out.beta_r, out.multiplier,
                      out.current_body[0], out.current_body[1], out.current_body[2]]
        self.pub_truth.publish(t)
        if self.sensors is not None:
            self.pub_true_water.publish(fill_twist(self.msg_true_water, stamp, out.nu_r))
            self.pub_true_odom.publish(fill_odometry(self.msg_true_odom, stamp, out.eta,
                                                     out.nu))
        self.pub_odom.publish(fill_odometry(self.msg_odom, stamp, measured.eta, measured.nu))

    def on_shutdown(self):
        """The last status (plant/status and /diagnostics), acknowledged by their
        subscribers (at most 1 s each when stopped by a signal; ACK_WAIT_AT_END s when
        the plant ends by itself, exit_at_end: a sample a loaded reader missed is
        repaired only on the writer's next heartbeat, and never once the writer is
        gone): the counts a run's verdict is made of are complete however the plant
        is stopped."""
        if not self.context.ok():
            return
        if self.exit_code is None:
            self.publish_diagnostics()
            for publisher in (self.pub_status, self.pub_diag):
                publisher.wait_for_all_acked(Duration(seconds=1.0))
            return
        # Ending by itself: a status reader still being discovered (a run this short
        # can end before the runner's reader is matched: on a loaded machine a
        # participant's discovery takes seconds) gets the latched last status only
        # while this writer lives; so wait for end_readers of them (the runner and the
        # recorder say how many they are; 0: one), then for their acknowledgement.
        # /diagnostics is volatile: a reader of the final counts reads both topics, so
        # wait until it has as many readers too (besides the plant's own, lockstep).
        wanted = max(1, self.end_readers)
        own = 1 if self.mode == 'lockstep' else 0   # sub_diag: a reader of pub_diag
        # A stop signal meanwhile (the runner stopping a failed run: its recorder died)
        # ends the wait: the readers there are get the status, as on a signal.
        deadline = time.monotonic() + ACK_WAIT_AT_END
        while time.monotonic() < deadline and not getattr(self, 'stop_signals', None) and not (
                self.pub_status.get_subscription_count() >= wanted
                and self.pub_diag.get_subscription_count() >= wanted + own):
            time.sleep(0.05)
        self.publish_diagnostics()
        for publisher in (self.pub_status, self.pub_diag):
            publisher.wait_for_all_acked(
                Duration(seconds=max(0.1, deadline - time.monotonic())))

    def publish_status(self):
        """plant/status (interfaces.PLANT_STATUS_FIELDS: steps, missed deadlines,
        real-time factor, rejected commands, refused command stamps), at the diagnostics
        period, on every refused command and when the plant stops or shuts down:
        bookkeeping, not needed at every step."""
        s = self.msg_status
        s.header.stamp = ns_to_stamp(self.plant.k * self.period_ns)
        s.position = [float(self.steps), float(self.missed), self.real_time_factor(),
                      float(self.rejected), float(self.refused_stamps)]
        self.pub_status.publish(s)

    def publish_diagnostics(self, problem='', level=None):
        self.publish_status()
        msg = DiagnosticArray()
        msg.header.stamp = ns_to_stamp(self.plant.k * self.period_ns)
        status = DiagnosticStatus()
        status.name = 'auv_dynamics/plant'
        status.hardware_id = 'remus100_sim'
        counts = [f'{n} {what}' for n, what in ((self.missed, 'missed deadlines'),
                                                (self.hangs, 'instants held up'),
                                                (self.rejected, 'commands rejected'),
                                                (self.refused_stamps, 'command stamps refused'))
                  if n]
        status.level = level if level is not None else (
            DiagnosticStatus.WARN if problem or counts else DiagnosticStatus.OK)
        status.message = problem or ', '.join(counts) or (
            'in lockstep' if self.mode == 'lockstep' else 'real time')
        status.values = [KeyValue(key='steps', value=str(self.steps)),
                         KeyValue(key='missed_deadlines', value=str(self.missed)),
                         KeyValue(key='hangs', value=str(self.hangs)),
                         KeyValue(key='last_hang', value=self.last_hang or 'none'),
                         KeyValue(key='rejected_commands', value=str(self.rejected)),
                         KeyValue(key='refused_stamps', value=str(self.refused_stamps)),
                         KeyValue(key='sim_time', value=f'{self.plant.t:.3f}'),
                         KeyValue(key='real_time_factor', value=f'{self.real_time_factor():.2f}'),
                         # The end this plant runs to: what a verdict on its bag judges
                         # the run against (auv_bringup.verdict.scenario_end).
                         KeyValue(key='duration', value=repr(self.duration)),
                         KeyValue(key='stop_at_path_end',
                                  value='true' if self.stop_at_path_end else 'false')]
        msg.status = [status]
        self.pub_diag.publish(msg)


def main(args=None):
    """Entry point `plant` of auv_dynamics."""
    run_node(PlantNode, 'plant', args)


if __name__ == '__main__':
    main()
