"""The autopilot's reference timeout through the four nodes started by hand: a plant that
stops advancing (the end of a run, a graph being stopped) leaves no instant due, so no
node logs an ERROR. The safe state of a missing reference is tested on the autopilot
alone (tests/test_faults_nodes.py); a lockstep plant waits for a lost guidance and names
it (tests/test_lockstep_load.py)."""

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.ros_io import qos_for, stamp_to_ns

NS = interfaces.NAMESPACE + '/'
# safe.reference_timeout, wall s (the default is 2 s): longer than a hop from the plant to
# the autopilot on a loaded machine, which would otherwise read as the time stopping at
# an earlier instant.
TIMEOUT = 3.0
HEALTH_PERIOD = 1.0       # the autopilot's health_period here, wall s
NODES = (('auv_controller', 'autopilot'), ('auv_guidance', 'guidance'), ('auv_path', 'path'))


def start_graph(launcher, ros_node, tmp_path, duration, plant=None, common=None):
    """Autopilot, guidance, path, then the plant (held at t_0 until the three nodes and
    this test listen to odometry) on a 60 m line; returns (processes, odometry stamps,
    autopilot statuses, actuator commands)."""
    params = tmp_path / 'graph.yaml'
    params.write_text(yaml.safe_dump({
        '/**': {'ros__parameters': common or {}},
        '/**/path': {'ros__parameters': {'path.waypoints': [0.0, 0.0, 5.0, 60.0, 0.0, 5.0],
                                         'path.segment_types': ['line']}},
        '/**/plant': {'ros__parameters': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0],
                                          'duration': duration, 'start_subscribers': 4,
                                          **(plant or {})}},
        '/**/autopilot': {'ros__parameters': {'safe.reference_timeout': TIMEOUT,
                                               'health_period': HEALTH_PERIOD}}}))
    stamps, statuses, commands = [], [], []
    ros_node.create_subscription(Odometry, NS + interfaces.ODOMETRY.name,
                                 lambda m: stamps.append(stamp_to_ns(m.header.stamp)),
                                 qos_for(interfaces.ODOMETRY))
    ros_node.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                 lambda m: statuses.extend(
                                     s for s in m.status if s.name == 'auv_controller/autopilot'),
                                 qos_for(interfaces.DIAGNOSTICS))
    ros_node.create_subscription(JointState, NS + interfaces.ACTUATOR_CMD.name,
                                 commands.append, qos_for(interfaces.ACTUATOR_CMD))
    procs = {exe: launcher.start(pkg, exe, params_files=[params]) for pkg, exe in NODES}
    # Our subscriptions matched (the autopilot publishes diagnostics and commands) before
    # the plant starts; the plant itself waits for every odometry subscriber.
    assert ros_node.spin_until(
        lambda: ros_node.count_publishers(NS + interfaces.ACTUATOR_CMD.name) > 0 and statuses,
        60.0), procs['autopilot'].describe_exit()
    procs['plant'] = launcher.start('auv_dynamics', 'plant', params_files=[params])
    return procs, stamps, statuses, commands


def error_lines(path):
    with open(path, encoding='utf-8', errors='replace') as stream:
        return [line for line in stream if '[ERROR]' in line]


def test_a_plant_that_stops_advancing_is_no_missing_reference(launcher, ros_node, tmp_path):
    procs, stamps, statuses, _commands = start_graph(launcher, ros_node, tmp_path, 5.0)
    # The plant stops at 5 s; the autopilot says, once and at OK, that the time stopped.
    assert ros_node.spin_until(lambda: any(
        'the simulated time stopped' in s.message for s in statuses), 120.0), \
        ([s.message for s in statuses[-3:]], procs['plant'].describe_exit())
    said = next(s for s in statuses if 'the simulated time stopped' in s.message)
    assert said.level == DiagnosticStatus.OK and 'since t = 5.000 s' in said.message
    # Our reader may be behind the autopilot's (a busy test process: its reliable
    # writer repairs what we missed): wait for the last instant, then none beyond it.
    assert ros_node.spin_until(lambda: max(stamps) >= 5_000_000_000, 30.0), max(stamps)
    assert max(stamps) == 5_000_000_000
    # Several timeouts later it still is no error: the autopilot's periodic statuses (one
    # every HEALTH_PERIOD wall s) keep coming, four timeouts' worth after it said so, and
    # none is an ERROR. Then the graph is stopped as the runner stops it (plant first)
    # and no node has logged an ERROR.
    first = next(k for k, s in enumerate(statuses) if s is said)
    later = first + 1 + int(4 * TIMEOUT / HEALTH_PERIOD)
    assert ros_node.spin_until(lambda: len(statuses) > later, 120.0), len(statuses) - first
    assert [s.message for s in statuses[first:] if s.level == DiagnosticStatus.ERROR] == []
    for name in ('plant', 'path', 'guidance', 'autopilot'):
        assert launcher.stop(procs[name]) == 0, name
    for name, proc in procs.items():
        assert error_lines(proc.log_path) == [], name
    with open(procs['autopilot'].log_path, encoding='utf-8') as stream:
        assert stream.read().count('the simulated time stopped') == 1
