"""The recorder as a process (like `ros2 bag record`): messages of several types, a
latched message published before it started, sim-time log times, clean stop on SIGINT,
and a SIGKILLed recorder's bag made readable by reindex. Bags are read back with the
independent `rosbags` library.

No step waits for time to pass: the recorder's volatile readers are best effort, and a
best-effort reader drops what comes before it has matched the writer, which the writer's
side (get_subscription_count) does not show. So step 0 is published again and again
until the recorder has flushed one of each topic to disk (flush_period 0.2 s), and the
recorder is stopped once every message of the run is on disk."""

import os
import signal

from rclpy.duration import Duration
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from auv_common import interfaces, ros_io

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')
N = 60
STEP_NS = 100_000_000  # 0.1 s of sim time per step
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def full(topic):
    return topic.name if topic.name.startswith('/') else f'{interfaces.NAMESPACE}/{topic.name}'


def read_bag(bag_dir):
    """{topic: [(log_time_ns, message)]} and the reader's connections, via rosbags."""
    out = {}
    with Reader(bag_dir) as reader:
        connections = {c.topic: c for c in reader.connections}
        for con, log_ns, raw in reader.messages():
            message = TYPESTORE.deserialize_cdr(raw, con.msgtype)
            out.setdefault(con.topic, []).append((log_ns, message))
        return out, connections, reader.message_count


class Publishers:
    """The test's publishers on a few topics of the graph, one of each kind."""

    def __init__(self, node):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        self.node = node
        self.types = (Clock, Odometry, JointState, WrenchStamped, String)
        self.scenario = node.create_publisher(String, full(interfaces.SCENARIO),
                                              ros_io.qos_for(interfaces.SCENARIO))
        self.clock = node.create_publisher(Clock, '/clock', ros_io.qos_for(interfaces.CLOCK))
        self.odometry = node.create_publisher(Odometry, full(interfaces.ODOMETRY),
                                              ros_io.qos_for(interfaces.ODOMETRY))
        self.actuator = node.create_publisher(JointState, full(interfaces.ACTUATOR_CMD),
                                              ros_io.qos_for(interfaces.ACTUATOR_CMD))
        self.wrench = node.create_publisher(WrenchStamped, full(interfaces.WRENCH_CMD),
                                            ros_io.qos_for(interfaces.WRENCH_CMD))
        self.all = (self.scenario, self.clock, self.odometry, self.actuator, self.wrench)

    def step(self, k):
        """Publish step k: /clock first, then the three stamped messages, all at t_k."""
        Clock, Odometry, JointState, WrenchStamped, _ = self.types
        stamp = ros_io.ns_to_stamp(k * STEP_NS)
        self.clock.publish(Clock(clock=stamp))
        odom = Odometry()
        ros_io.fill_odometry(odom, stamp, [0.5 * k, -k, 2.0, 0.0, 0.0, 0.01 * k],
                             [1.5, 0.0, 0.0, 0.0, 0.0, 0.0])
        self.odometry.publish(odom)
        joints = JointState(name=list(interfaces.ACTUATOR_JOINTS),
                            position=[0.0, -0.01 * k, 0.02 * k], velocity=[100.0 + k, 0.0, 0.0])
        joints.header.stamp = stamp
        self.actuator.publish(joints)
        wrench = WrenchStamped()
        wrench.header.stamp = stamp
        wrench.wrench.force.x = 3.0 * k
        wrench.wrench.torque.z = -0.25 * k
        self.wrench.publish(wrench)


def start_recorder(launcher, bag_dir, **extra):
    """The recorder into `bag_dir`; it waits 60 s for our /clock (its default, 10 s, can
    pass before a busy test has matched and sent one: it would then log on wall time)."""
    return launcher.start('auv_bag', 'recorder', name='recorder',
                          params_files=[os.path.join(CONFIG, 'run.yaml')],
                          parameters={'output': str(bag_dir), 'flush_period': 0.2,
                                      'clock_wait': 60.0, **extra})


VOLATILE = ('/clock', full(interfaces.ODOMETRY), full(interfaces.ACTUATOR_CMD),
            full(interfaces.WRENCH_CMD))


def on_disk(bag_dir):
    """{topic: set of steps} of the messages the recorder has flushed to its MCAP file so
    far (read with auv_bag.reindex.scan, which stops at a record being written)."""
    from auv_bag.reindex import scan
    files = sorted(bag_dir.glob('*.mcap'))
    if not files:
        return {}
    found = scan(str(files[0]))
    steps = {}
    for record in found.messages:
        channel = found.channels.get(record.channel_id)
        schema = found.schemas.get(channel.schema_id) if channel else None
        if channel is None or schema is None or channel.topic not in VOLATILE:
            continue
        msg = TYPESTORE.deserialize_cdr(record.data, schema.name)
        stamp = msg.clock if channel.topic == '/clock' else msg.header.stamp
        steps.setdefault(channel.topic, set()).add(
            (stamp.sec * 10**9 + stamp.nanosec) // STEP_NS)
    return steps


def warm_up(ros_node, pubs, bag_dir):
    """Step 0 again and again until the recorder has flushed one of each volatile topic:
    its readers have matched our writers."""
    assert ros_node.spin_until(lambda: all(p.get_subscription_count() > 0
                                           for p in pubs.all[1:]), timeout=60.0), \
        'recorder never subscribed'
    assert ros_node.until_answered(
        lambda: pubs.step(0), lambda: len(on_disk(bag_dir)) == len(VOLATILE), timeout=60.0), \
        f'the recorder wrote nothing of step 0: {on_disk(bag_dir)}'


def publish_run(ros_node, pubs, bag_dir):
    """Steps 1..N, then until all of them are on disk."""
    for k in range(1, N + 1):
        pubs.step(k)
        # One step at a time, as a lockstep graph goes: the next once the recorder's
        # readers have acknowledged this one (reliable writers know when they have).
        for pub in pubs.all[1:]:
            assert pub.wait_for_all_acked(Duration(seconds=30.0)), (k, pub.topic_name)
    run = set(range(1, N + 1))
    assert ros_node.spin_until(lambda: all(run <= on_disk(bag_dir).get(t, set())
                                           for t in VOLATILE), timeout=60.0), \
        {t: len(run - s) for t, s in on_disk(bag_dir).items()}


def run_part(messages, topic):
    """The messages of steps 1..N of a topic (step 0 was the warm-up)."""
    def step(msg):
        stamp = msg.clock if topic == '/clock' else msg.header.stamp
        return (stamp.sec * 10**9 + stamp.nanosec) // STEP_NS
    return [(t, m) for t, m in messages[topic] if step(m) > 0]


def test_recorder_records_every_message_and_finalizes_on_sigint(launcher, ros_node, tmp_path):
    from std_msgs.msg import String
    pubs = Publishers(ros_node)
    pubs.scenario.publish(String(data='name: test_scenario\nvalue: 42\n'))  # before the recorder
    bag_dir = tmp_path / 'bag'
    proc = start_recorder(launcher, bag_dir)
    warm_up(ros_node, pubs, bag_dir)
    publish_run(ros_node, pubs, bag_dir)
    assert launcher.stop(proc, timeout=30.0) == 0, open(proc.log_path).read()

    messages, connections, total = read_bag(str(bag_dir))
    odom, joints, wrench = (full(t) for t in (interfaces.ODOMETRY, interfaces.ACTUATOR_CMD,
                                               interfaces.WRENCH_CMD))
    scenario = full(interfaces.SCENARIO)
    assert set(messages) == {'/clock', odom, joints, wrench, scenario}
    assert {t: len(run_part(messages, t)) for t in VOLATILE} == {t: N for t in VOLATILE}
    assert len(messages[scenario]) == 1
    assert total == sum(len(v) for v in messages.values())
    # Contents round-trip.
    assert messages[scenario][0][1].data == 'name: test_scenario\nvalue: 42\n'
    for k, (_, msg) in enumerate(run_part(messages, odom), start=1):
        assert msg.header.stamp.sec * 10 + msg.header.stamp.nanosec // STEP_NS == k
        assert msg.pose.pose.position.x == 0.5 * k and msg.pose.pose.position.y == -k
        assert msg.header.frame_id == 'world_ned' and msg.child_frame_id == 'base_link_frd'
    for k, (_, msg) in enumerate(run_part(messages, joints), start=1):
        assert list(msg.name) == list(interfaces.ACTUATOR_JOINTS)
        assert msg.position[2] == 0.02 * k and msg.velocity[0] == 100.0 + k
    for k, (_, msg) in enumerate(run_part(messages, wrench), start=1):
        assert msg.wrench.force.x == 3.0 * k and msg.wrench.torque.z == -0.25 * k
    # Log times are sim time (from /clock): the clock's own messages at their value, the
    # latched one (before any clock) at the first clock, each stamped message at its step
    # (a different topic may overtake /clock by one step, never more).
    assert [t for t, _ in run_part(messages, '/clock')] == [k * STEP_NS for k in range(1, N + 1)]
    assert {t for t, _ in messages['/clock']} - {t for t, _ in run_part(messages, '/clock')} \
        == {0}
    assert messages[scenario][0][0] == 0
    for topic in (odom, joints, wrench):
        lags = [ros_io.stamp_to_ns(m.header.stamp) - t for t, m in messages[topic]]
        assert all(0 <= lag <= STEP_NS for lag in lags), lags
        assert sum(lag == 0 for lag in lags) >= 0.8 * len(lags)
    # Types, hashes and recorded QoS (latched stays transient local).
    assert connections[odom].msgtype == 'nav_msgs/msg/Odometry'
    assert connections[odom].digest.startswith('RIHS01_')
    qos_scenario = connections[scenario].ext.offered_qos_profiles
    assert len(qos_scenario) == 1 and qos_scenario[0].durability.name == 'TRANSIENT_LOCAL'
    assert connections[odom].ext.offered_qos_profiles[0].durability.name == 'VOLATILE'
    log = open(proc.log_path).read()
    assert f'{total} messages on 5 topics' in log


def test_reindex_makes_a_killed_recorders_bag_readable(launcher, ros_node, tmp_path):
    from auv_bag import reindex
    pubs = Publishers(ros_node)
    bag_dir = tmp_path / 'killed'
    proc = start_recorder(launcher, bag_dir)
    warm_up(ros_node, pubs, bag_dir)
    publish_run(ros_node, pubs, bag_dir)     # every message on disk, then killed
    os.killpg(proc.popen.pid, signal.SIGKILL)
    proc.popen.wait(30.0)
    assert not (bag_dir / 'metadata.yaml').exists()

    metadata, rewritten, found = reindex.reindex(str(bag_dir))
    assert rewritten and not found.complete
    messages, connections, total = read_bag(str(bag_dir))
    assert total == metadata['message_count'] == sum(len(v) for v in messages.values())
    assert set(messages) == set(VOLATILE)
    assert {t: len(run_part(messages, t)) for t in VOLATILE} == {t: N for t in VOLATILE}
    last = messages[full(interfaces.WRENCH_CMD)][-1][1]
    assert last.wrench.force.x == 3.0 * N
    assert os.path.exists(str(bag_dir / 'killed_0.mcap.truncated'))
    # A complete bag is left as it is: only metadata.yaml is rewritten.
    again, rewritten_again, _ = reindex.reindex(str(bag_dir))
    assert not rewritten_again and again['message_count'] == total



def test_recorder_start_gate_holds_odometry_until_its_answers_have_publishers(
        launcher, ros_node, tmp_path):
    """start_after: the recorder subscribes to the plant's odometry (and so lets a
    lockstep plant start) only once the topics listed have a matched publisher."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState
    odom, joints, state = (full(t) for t in (interfaces.ODOMETRY, interfaces.ACTUATOR_CMD,
                                              interfaces.ACTUATOR_STATE))
    ros_node.create_publisher(Odometry, odom, ros_io.qos_for(interfaces.ODOMETRY))
    proc = start_recorder(launcher, tmp_path / 'bag', start_after=[joints])
    # Its other subscriptions are there (an answer's waits for a publisher, to ask for what
    # it offers), the odometry one is not.
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(state) == 1, timeout=60.0), \
        open(proc.log_path).read()
    assert ros_node.count_subscribers(odom) == 0 and ros_node.count_subscribers(joints) == 0
    # A driver's volatile publisher of an answer: the recorder matches it as it is.
    ros_node.create_publisher(JointState, joints, ros_io.qos_for(interfaces.ACTUATOR_CMD))
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(joints) == 1
                               and ros_node.count_subscribers(odom) == 1, timeout=60.0), \
        open(proc.log_path).read()
    assert launcher.stop(proc, timeout=30.0) == 0
    assert f'publishers of {joints} matched: recording {odom}' in open(proc.log_path).read()


def test_recorder_start_gate_on_a_topic_it_does_not_record_is_refused(launcher, tmp_path):
    proc = start_recorder(launcher, tmp_path / 'bag', topics=['/auv/odometry'],
                          start_after=['/auv/target'])
    assert proc.popen.wait(60.0) == 2
    log = open(proc.log_path).read()
    assert "start_after names topics it does not record: ['/auv/target']" in log, log
    assert not (tmp_path / 'bag').exists()


def test_recorder_graph_answers_with_an_empty_name_is_refused(launcher, tmp_path):
    given = tmp_path / 'answers.yaml'     # a file: `-p name:=[target,]` loses the ''
    given.write_text("/**:\n  ros__parameters:\n    graph_answers: [target, '']\n")
    proc = launcher.start('auv_bag', 'recorder', name='recorder',
                          params_files=[os.path.join(CONFIG, 'run.yaml'), str(given)],
                          parameters={'output': str(tmp_path / 'bag'), 'clock_wait': 60.0})
    assert proc.popen.wait(60.0) == 2
    log = open(proc.log_path).read()
    assert "graph_answers has an empty topic name: ['target', '']" in log, log
    assert not (tmp_path / 'bag').exists()
