"""The driver's graph (path, guidance, autopilot on the wall clock, sync_mode latest) against
a driver of the test's own that misbehaves through the public topics: its data stops, is
re-sent with the same stamp, freezes, lacks the water velocity, or is stamped far behind.
The safe state is a stream of commands (docs/faults.md, "The driver's graph"), never a
report only, and the law commands come back only once every input is fresh again."""

import time

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.ros_io import fill_odometry, fill_twist, ns_to_stamp, qos_for, stamp_to_ns

NS = interfaces.NAMESPACE + '/'
S = 1_000_000_000
TIMEOUT = 2.0        # safe.reference_timeout and inputs.timeout.* (config/run.yaml)
PERIOD = 0.1         # control_period
LINE_Y, LINE_Z = 8.0, 5.0


def parameter_file(tmp_path):
    tree = {'/**': {'use_sim_time': False, 'sync_mode': 'latest'},
            '/**/path': {'path': {'waypoints': [0.0, LINE_Y, LINE_Z, 3000.0, LINE_Y, LINE_Z],
                                  'segment_types': ['line']},
                         'target': {'start': 'nearest'}}}
    path = tmp_path / 'driver.yaml'
    path.write_text(yaml.safe_dump({k: {'ros__parameters': v} for k, v in tree.items()}))
    return path


class Driver:
    """A vehicle's driver in the test process: every 50 ms, by `mode`, odometry of a
    vehicle going north at about 1 m/s near the line, and the water velocity every 4th
    time."""

    def __init__(self, node):
        self.node = node
        self.mode = 'off'
        self.k = 0
        self.held = None              # (stamp, eta, nu) of the last sample sent
        self.odometry = node.create_publisher(Odometry, NS + 'odometry',
                                              qos_profile_sensor_data)
        self.water = node.create_publisher(TwistStamped, NS + 'water_velocity',
                                           qos_profile_sensor_data)
        self.commands = []            # (received wall s, stamp ns, propeller, stern, rudder)
        node.create_subscription(JointState, NS + 'actuator_cmd', self.on_command,
                                 qos_for(interfaces.ACTUATOR_CMD))
        self.internals = set()        # stamps of autopilot/internals (law commands only)
        node.create_subscription(JointState, NS + 'autopilot/internals',
                                 lambda msg: self.internals.add(stamp_to_ns(msg.header.stamp)),
                                 qos_for(interfaces.AUTOPILOT_INTERNALS))
        self.statuses = {}
        node.create_subscription(DiagnosticArray, '/diagnostics', self.on_status, 1000)
        node.create_timer(0.05, self.tick)

    def on_command(self, msg):
        joints = dict(zip(msg.name, zip(msg.position, msg.velocity)))
        self.commands.append((time.monotonic(), stamp_to_ns(msg.header.stamp),
                              joints['propeller'][1], joints['stern_plane'][0],
                              joints['rudder'][0]))

    def on_status(self, msg):
        for status in msg.status:
            self.statuses[status.name] = (status.message,
                                          {kv.key: kv.value for kv in status.values})

    def tick(self):
        if self.mode == 'off':
            return
        self.k += 1
        now = time.time_ns()
        t = now * 1e-9
        eta = np.array([t % 1000.0, LINE_Y + 0.5, LINE_Z, 0.0, 0.0, 0.0])
        # A live sensor's values change (noise at least): never bitwise the same twice.
        nu = np.array([1.0 + 0.01 * np.sin(t), 0.0, 0.0, 0.0, 0.0, 0.0])
        water = self.k % 4 == 0
        if self.mode == 'repeat':            # a hung driver: the last message again
            now, eta, nu = self.held
            water = True
        elif self.mode == 'frozen':          # fresh stamps, the held values
            eta, nu = self.held[1], self.held[2]
        elif self.mode == 'behind':          # a driver clock 30 s behind
            now -= 30 * S
        elif self.mode == 'late':            # samples 0.4 s old when they come
            now -= 4 * S // 10
        elif self.mode == 'nan':             # a navigation outage sent as NaN
            eta = np.full(6, np.nan)
        elif self.mode == 'live':
            self.held = (now, eta, nu)
        if self.mode not in ('no_water', 'water_stops') and water:
            self.water.publish(fill_twist(TwistStamped(), ns_to_stamp(now), nu))
        self.odometry.publish(fill_odometry(Odometry(), ns_to_stamp(now), eta, nu))

    # What came
    def since(self, t):
        return [c for c in self.commands if c[0] >= t]

    @staticmethod
    def is_safe(command):
        return command[2:] == (0.0, 0.0, 0.0)    # safe.*: propeller stopped, fins neutral

    def law_commands_after(self, t):
        return [c for c in self.since(t) if not self.is_safe(c)]

    def safe_commands_after(self, t):
        return [c for c in self.since(t) if self.is_safe(c)]


def start_graph(launcher, ros_node, tmp_path):
    params = parameter_file(tmp_path)
    nodes = {exe: launcher.start(package, exe, params_files=[params]) for package, exe in
             (('auv_path', 'path'), ('auv_guidance', 'guidance'),
              ('auv_controller', 'autopilot'))}
    driver = Driver(ros_node)
    assert ros_node.spin_until(
        lambda: driver.odometry.get_subscription_count() >= 3
        and driver.water.get_subscription_count() >= 3
        and ros_node.count_publishers(NS + 'actuator_cmd') >= 1, 60.0), \
        [n.describe_exit() for n in nodes.values()]
    return nodes, driver


def log_of(node):
    return open(node.log_path, encoding='utf-8').read()


def fly_until_law(ros_node, driver, nodes, what):
    """Live data until law commands come (the safe state left, if it was entered)."""
    driver.mode = 'live'
    t = time.monotonic()
    assert ros_node.spin_until(lambda: len(driver.law_commands_after(t)) >= 5, 60.0), (
        what, log_of(nodes['autopilot'])[-3000:])


def expect_safe_stream(ros_node, driver, nodes, t, what, count=10):
    """From `t` on: safe commands come, at least `count` of them with increasing stamps,
    and no law command after the first safe one."""
    assert ros_node.spin_until(lambda: len(driver.safe_commands_after(t)) >= count, 60.0), (
        what, log_of(nodes['autopilot'])[-3000:])
    safe = driver.safe_commands_after(t)
    first = safe[0][0]
    stamps = [c[1] for c in safe]
    assert stamps == sorted(set(stamps)), what          # one command a stamp, increasing
    late_law = driver.law_commands_after(first + 1e-9)
    assert not late_law, (what, late_law[:3])
    # A driver tells them apart: a law command has its autopilot/internals, a safe one none.
    assert not [c for c in safe if c[1] in driver.internals], what
    return safe


def misbehave(ros_node, driver, nodes, mode, what, named, node='autopilot'):
    """The driver in `mode`: the safe stream, `named` in `node`'s log from now on (not a
    line of an earlier case), then live data until law commands come again."""
    start = len(log_of(nodes[node]))
    driver.mode = mode
    expect_safe_stream(ros_node, driver, nodes, time.monotonic(), what)
    assert ros_node.spin_until(lambda: named in log_of(nodes[node])[start:], 30.0), (
        what, log_of(nodes[node])[start:][-3000:])
    fly_until_law(ros_node, driver, nodes, f'after: {what}')


def test_the_safe_state_is_commanded_when_the_driver_misbehaves(launcher, ros_node, tmp_path):
    nodes, driver = start_graph(launcher, ros_node, tmp_path)

    # 0. Before the driver sends anything: safe commands at the control rate already.
    expect_safe_stream(ros_node, driver, nodes, 0.0, 'before any input')
    assert driver.statuses.get('auv_controller/autopilot', ('', {}))[1].get(
        'safe_commands', '0') == '0'                    # waiting is not a fault

    # 1. Water velocity never sent: named in the log and on /diagnostics, and the safe
    #    command goes on (the first instant cannot be computed).
    driver.mode = 'no_water'
    t = time.monotonic()
    named = '/auv/water_velocity: none received in 2 s'
    assert ros_node.spin_until(lambda: named in log_of(nodes['autopilot']), 30.0), \
        log_of(nodes['autopilot'])
    assert ros_node.spin_until(lambda: named in driver.statuses.get(
        'auv_controller/autopilot', ('',))[0], 30.0), driver.statuses
    expect_safe_stream(ros_node, driver, nodes, t, 'no water velocity ever')
    assert ros_node.spin_until(lambda: '/auv/water_velocity: none received' in
                               driver.statuses.get('auv_path/path', ('',))[0], 30.0), \
        driver.statuses
    fly_until_law(ros_node, driver, nodes, 'after the water velocity came')

    # 2. The driver dies: within the timeout (+ a control period) the safe stream.
    driver.mode = 'off'
    last_sent = driver.held[0]
    t = time.monotonic()
    safe = expect_safe_stream(ros_node, driver, nodes, t, 'driver silent', count=15)
    waited = (safe[0][1] - last_sent) * 1e-9
    # Each input has its bound: the water velocity (every 4th tick, 0.2 s) may be named
    # missing first, up to 0.15 s before the odometry's; the upper bound has 1 s for a
    # busy machine beside the promised control period.
    print(f'driver silent: first safe command {waited:.3f} s after the last odometry')
    assert TIMEOUT - 0.2 < waited < TIMEOUT + PERIOD + 1.0, waited
    assert ros_node.spin_until(lambda: driver.statuses.get('auv_controller/autopilot', (
        '', {}))[1].get('safe') == 'true', 30.0)
    fly_until_law(ros_node, driver, nodes, 'after the driver came back')

    # 2b. The water velocity alone stops (the odometry goes on): named, and safe.
    misbehave(ros_node, driver, nodes, 'water_stops', 'water velocity stopped',
              '/auv/water_velocity: none received for ')

    # 3. A hung driver re-sending its last message: no law command is sent again.
    driver.mode = 'repeat'
    held_stamp = driver.held[0]
    t = time.monotonic()
    expect_safe_stream(ros_node, driver, nodes, t, 'repeats')
    answers = [c for c in driver.commands if c[1] == held_stamp]
    assert len(answers) <= 1, answers                   # answered once, never again
    fly_until_law(ros_node, driver, nodes, 'after the repeats')

    # 4. Frozen navigation: fresh stamps, bitwise the same pose and twist.
    misbehave(ros_node, driver, nodes, 'frozen', 'frozen odometry',
              '/auv/odometry: frozen, the same value for')

    # 5. A driver clock 30 s behind: refused like a stamp ahead, and the safe state.
    misbehave(ros_node, driver, nodes, 'behind', 'stamps behind', 'stamp behind, 30.',
              node='path')

    # 6. A navigation outage sent as NaN for 3 s: the safe state, and a few lines, not one
    #    ERROR per message (60 odometry messages).
    driver.mode = 'nan'
    t = time.monotonic()
    expect_safe_stream(ros_node, driver, nodes, t, 'NaN odometry', count=25)
    ros_node.spin_until(lambda: time.monotonic() - t > 3.0, 10.0)   # the outage's length
    assert not driver.law_commands_after(t), 'a law command during the NaN outage'
    fly_until_law(ros_node, driver, nodes, 'after the NaN outage')

    # 7. Samples 0.4 s old when they come (within max_stamp_jump): the lag is named.
    driver.mode = 'late'
    assert ros_node.spin_until(lambda: 'overload: instant' in log_of(nodes['path']), 30.0), \
        log_of(nodes['path'])[-2000:]
    fly_until_law(ros_node, driver, nodes, 'after the late samples')

    for name, node in nodes.items():
        assert node.poll() is None, node.describe_exit()
        log = log_of(node)
        # Refusals in runs are told once per run and summarised, not a line each.
        assert log.count('stamp behind') <= 3, (name, log[-2000:])
        assert log.count('rejected') <= 4, (name, log[-3000:])
        assert log.count('overload: instant') <= 3, (name, log[-3000:])
    log = log_of(nodes['autopilot'])
    assert log.count('safe state left') >= 5, log[-3000:]


def test_a_dead_graph_is_told_by_the_commands_deadline(launcher, ros_node, tmp_path):
    """The driver asks actuator_cmd for the deadline the autopilot offers (reference
    timeout + 2 control periods): never missed while the graph lives, whatever its state;
    missed once the autopilot is killed (SIGKILL: no last command)."""
    nodes, driver = start_graph(launcher, ros_node, tmp_path)
    missed, received = [], []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     deadline=Duration(seconds=TIMEOUT + 2 * PERIOD + 0.3))
    ros_node.create_subscription(
        JointState, NS + 'actuator_cmd', received.append, qos,
        event_callbacks=SubscriptionEventCallbacks(
            deadline=lambda event: missed.append(event.total_count)))
    fly_until_law(ros_node, driver, nodes, 'at the start')
    driver.mode = 'off'                                   # the safe stream keeps it alive
    t = time.monotonic()
    expect_safe_stream(ros_node, driver, nodes, t, 'driver silent', count=30)
    assert not missed and len(received) >= 30, (missed, len(received))   # matched, on time
    nodes['autopilot'].popen.kill()
    assert ros_node.spin_until(lambda: bool(missed), 30.0), 'no deadline missed'
