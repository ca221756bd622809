"""The answers' start gate (auv_common.answer_gate) and what it is for: the answers are
offered volatile, so `ros2 topic echo` joining a running graph shows the current instant;
and a recorded graph's bag is still complete, on a loaded machine too.

- A node started by hand with recorded_by holds its odometry subscription (the plant's
  start) until the recorder's subscriptions on its answers have matched on its side, and
  says what it waits for once; stopped (SIGSTOP) while the recorder subscribes, it still
  gives the recorder every instant from t_0.
- The graph as the launch file records it, on a machine loaded beyond its cores (two
  busy processes, the recorder at nice 19): a reader that joins mid-run with the QoS
  ros2cli's echo picks gets as its first message an instant no older than two control
  periods before the /clock it had seen, and the bag holds every instant of every
  answer from t_0.
- The recorder: answers it does not record are refused (their nodes would wait for
  good); with reliability best_effort it still asks the answers reliable."""

import os
import signal
import subprocess
import sys

import rclpy
import yaml
from nav_msgs.msg import Odometry
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from rosgraph_msgs.msg import Clock

from auv_bringup.launch_xml import launch_file_path, read_launch_file, write_values_file
from auv_bringup.scenario import load_scenario
from auv_common import interfaces, ros_io
from test_launched_graph import LINE, stamps, without_repeated_start

NS = interfaces.NAMESPACE
ODOMETRY = f'{NS}/odometry'
PERIOD_NS = 100_000_000   # config/run.yaml control_period


def log_of(proc):
    with open(proc.log_path) as log:
        return log.read()


def test_a_node_holds_odometry_until_the_recorders_subscriptions_matched(launcher,
                                                                           ros_node):
    """The window a loaded machine opens, made on purpose: the node's process does not
    run while the recorder subscribes, so the recorder's side matches the node's writers
    (which it knew already) and the node's writers have not matched the recorder's
    readers. The node listens to odometry only once they have, and the recorder gets
    every instant from t_0, though each is sent only until the test's own reader (matched
    long before) has it. (Without the gate a node resumed here has, so far, always
    matched the recorder before its next odometry: the loss CI saw needs a later
    discovery than a stop makes; this test holds the gate's order, by which the loss
    cannot happen.)"""
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    proc = launcher.start('auv_path', 'path', parameters={**LINE, 'recorded_by': 'recorder'})
    target, errors = f'{NS}/target', f'{NS}/path/errors'
    qos = ros_io.qos_for(interfaces.TARGET)
    answered = set()
    ros_node.create_subscription(Odometry, target, lambda m: answered.add(
        ros_io.stamp_to_ns(m.header.stamp)), qos)
    pub_odom = ros_node.create_publisher(Odometry, ODOMETRY, ros_io.qos_for(interfaces.ODOMETRY))
    pub_water = ros_node.create_publisher(TwistStamped, f'{NS}/water_velocity',
                                          ros_io.qos_for(interfaces.WATER_VELOCITY))
    # Its answers' publishers are there; its odometry subscription is not.
    assert ros_node.spin_until(lambda: ros_node.count_publishers(target) == 1
                               and ros_node.count_publishers(errors) == 1, 60.0), log_of(proc)
    assert ros_node.spin_until(lambda: "waiting for the recorder's subscription on "
                               f'{target} ({NS}/recorder)' in log_of(proc), 30.0)
    assert ros_node.count_subscribers(ODOMETRY) == 0
    recorder = rclpy.create_node('recorder', namespace=NS, context=ros_node.context)
    spin_recorder = SingleThreadedExecutor(context=ros_node.context)
    spin_recorder.add_node(recorder)
    recorded = {target: [], errors: []}

    def recorder_has(condition):
        spin_recorder.spin_once(timeout_sec=0.0)
        return condition()
    os.killpg(proc.popen.pid, signal.SIGSTOP)
    try:
        subscriptions = [recorder.create_subscription(
            msg_type, topic, lambda m, t=topic: recorded[t].append(
                ros_io.stamp_to_ns(m.header.stamp)), qos)
            for topic, msg_type in ((target, Odometry), (errors, JointState))]
        # The recorder's own start gate would open now (auv_bag recorder: its readers
        # have matched a publisher each).
        assert ros_node.spin_until(lambda: all(s.get_publisher_count() == 1
                                               for s in subscriptions), 60.0)
        assert ros_node.count_subscribers(ODOMETRY) == 0
    finally:
        os.killpg(proc.popen.pid, signal.SIGCONT)
    try:
        assert ros_node.spin_until(lambda: ros_node.count_subscribers(ODOMETRY) == 1,
                                   60.0), log_of(proc)
        eta = [0.0, 0.3, 5.0, 0.0, 0.0, 0.0]

        def send(k):
            stamp = ros_io.ns_to_stamp(k * PERIOD_NS)
            pub_water.publish(ros_io.fill_twist(TwistStamped(), stamp, [1.0] + [0.0] * 5))
            pub_odom.publish(ros_io.fill_odometry(Odometry(), stamp, eta, [1.0] + [0.0] * 5))
        for k in range(10):
            assert ros_node.until_answered(lambda: send(k), lambda: k * PERIOD_NS in answered)
        every = [k * PERIOD_NS for k in range(10)]
        assert ros_node.spin_until(lambda: recorder_has(
            lambda: all(sorted(set(v)) == every for v in recorded.values())), 30.0), recorded
        text = log_of(proc)
        assert (f"the recorder's subscriptions matched on {target}, {errors} after "
                in text and ': subscribing to odometry' in text), text
        # Each wait said once.
        assert text.count(f"waiting for the recorder's subscription on {target}") == 1
    finally:
        spin_recorder.remove_node(recorder)
        recorder.destroy_node()
    assert launcher.stop(proc, timeout=30.0) == 0, log_of(proc)


def test_a_recorder_told_of_answers_it_does_not_record_is_refused(launcher, tmp_path):
    # Their nodes would wait for its subscriptions for good: refused at start, one line.
    proc = launcher.start('auv_bag', 'recorder', parameters={
        'output': str(tmp_path / 'bag'), 'topics': [ODOMETRY],
        'graph_answers': ['target', 'guidance/reference']})
    assert proc.popen.wait(60.0) == 2, log_of(proc)
    assert ("recorder: topics leaves out the graph's answers ['/auv/target', "
            "'/auv/guidance/reference']: their nodes wait for the recorder's subscriptions "
            'to them before the graph starts; add them to topics or leave topics empty'
            in log_of(proc)), log_of(proc)
    assert not (tmp_path / 'bag').exists()


def test_a_best_effort_recorder_still_asks_the_answers_reliable(launcher, ros_node, tmp_path):
    from sensor_msgs.msg import JointState
    from rclpy.qos import ReliabilityPolicy as R
    ros_node.create_publisher(JointState, f'{NS}/actuator_cmd',
                              ros_io.offered_qos(interfaces.ACTUATOR_CMD))
    ros_node.create_publisher(JointState, f'{NS}/actuator_state',
                              ros_io.qos_for(interfaces.ACTUATOR_STATE))
    proc = launcher.start('auv_bag', 'recorder', parameters={
        'output': str(tmp_path / 'bag'), 'reliability': 'best_effort'})

    def asked(topic):
        return [i.qos_profile.reliability for i in ros_node.get_subscriptions_info_by_topic(
            f'{NS}/{topic}') if i.node_name == 'recorder']
    assert ros_node.spin_until(lambda: asked('actuator_cmd') and asked('actuator_state'),
                               60.0), log_of(proc)
    assert (asked('actuator_cmd'), asked('actuator_state')) == ([R.RELIABLE],
                                                                [R.BEST_EFFORT])
    assert launcher.stop(proc, timeout=30.0) == 0, log_of(proc)


def echo_qos(node, topic):
    """The QoS `ros2 topic echo TOPIC` subscribes with (ros2cli jazzy,
    ros2topic/verb/echo.py EchoVerb.choose_qos, no --qos-* option): the sensor_data
    preset (keep last 5), reliable if every publisher offers reliable (else best
    effort), transient local if every publisher offers transient local (else
    volatile)."""
    offers = [i.qos_profile for i in node.get_publishers_info_by_topic(topic)]
    reliable = bool(offers) and all(q.reliability == ReliabilityPolicy.RELIABLE
                                    for q in offers)
    latched = bool(offers) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                   for q in offers)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


def test_under_load_a_late_echo_gets_the_current_instant_and_the_bag_is_complete(
        launcher, ros_node, tmp_path):
    from sensor_msgs.msg import JointState
    from geometry_msgs.msg import WrenchStamped
    types = {'target': Odometry, 'path/errors': JointState, 'guidance/reference': JointState,
             'actuator_cmd': JointState, 'wrench_cmd': WrenchStamped,
             'enu/odometry': Odometry}
    assert set(types) == {t.name for topics in interfaces.ANSWERS.values() for t in topics}
    bag = tmp_path / 'bag'
    source = tmp_path / 'line.yaml'
    source.write_text(yaml.safe_dump({
        '/**/path': {'ros__parameters': LINE},
        '/**/plant': {'ros__parameters': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]}},
        '/**/recorder': {'ros__parameters': {'output': str(bag), 'clock_wait': 120.0}}}))
    scenario = tmp_path / 'scenario.yaml'
    load_scenario(source).write(scenario)
    nodes = read_launch_file(launch_file_path(), {
        'scenario': str(scenario), 'record': 'true', 'view': 'true',
        'recorder_prefix': 'nice -n 19'})
    clock = []
    ros_node.create_subscription(Clock, '/clock', lambda m: clock.append(
        ros_io.stamp_to_ns(m.clock)), ros_io.qos_for(interfaces.CLOCK))
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                             stdin=subprocess.DEVNULL) for _ in range(2)]
    try:
        procs = {n.name: launcher.start_launched(
            n, lambda node, values: write_values_file(tmp_path / 'launch', node, values))
            for n in nodes}
        plant = procs['plant']
        # Mid-run (3 s of simulated time: 30 instants, far fewer than the history of
        # 1000 a transient-local offer would hand over), echo joins each answer.
        assert ros_node.spin_until(lambda: clock and clock[-1] >= 3_000_000_000, 300.0), \
            log_of(plant)
        joined, first = {}, {}
        for name, msg_type in types.items():
            topic = f'{NS}/{name}'
            qos = echo_qos(ros_node, topic)
            assert qos.durability == DurabilityPolicy.VOLATILE, topic   # every offer volatile
            joined[name] = clock[-1]
            ros_node.create_subscription(
                msg_type, topic, lambda m, n=name: first.setdefault(
                    n, ros_io.stamp_to_ns(m.header.stamp)), qos)
        assert ros_node.spin_until(lambda: len(first) == len(types), 120.0), (first, joined)
        for name in types:
            # The current instant: not older than two control periods before the /clock
            # seen as it joined (the old transient-local offer gave t = 0 first).
            assert first[name] >= joined[name] - 2 * PERIOD_NS, (name, first[name],
                                                                 joined[name])
        assert plant.popen.wait(300.0) == 0, log_of(plant)
        others = [p for name, p in procs.items() if name != 'plant']
        codes = launcher.stop_together(others, timeout=30.0)
        assert codes == [0] * len(others), [(p.name, log_of(p)) for p in others]
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    verdict = subprocess.run([sys.executable, '-m', 'auv_bringup.verdict', str(bag)],
                             capture_output=True, text=True, timeout=120)
    assert (verdict.returncode, verdict.stdout.strip()) == (0, 'complete'), verdict.stderr
    odometry = without_repeated_start(stamps(bag, ODOMETRY))
    assert odometry == [k * PERIOD_NS for k in range(len(odometry))] and len(odometry) > 300
    for name in ('target', 'path/errors', 'guidance/reference'):
        assert without_repeated_start(stamps(bag, f'{NS}/{name}')) == odometry, name
    # The view takes odometry best effort (it never holds the graph back): from t_0 on,
    # but a loaded view may drop an instant.
    view = without_repeated_start(stamps(bag, f'{NS}/enu/odometry'))
    assert view[0] == 0 and set(view) <= set(odometry), view[:5]
    for name in ('actuator_cmd', 'wrench_cmd'):   # then the final safe command
        assert without_repeated_start(stamps(bag, f'{NS}/{name}')) == \
            odometry + [odometry[-1] + 1], name
    # Every node with answers passed its gate, having waited for the recorder.
    for name in interfaces.ANSWERS:
        assert "the recorder's subscriptions matched on " in log_of(procs[name]), name
