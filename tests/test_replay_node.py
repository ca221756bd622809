"""Replay (like `ros2 bag play`) as a process: a bag written here is played into the
test's subscribers: every message, in order, with its contents; /clock from the bag's log
times; the rate factor; a latched topic; topic selection and remapping; bad options."""

import re
import sys
import time

import pytest

from auv_bag import playback
from auv_bag.bag_schema import QosProfile
from auv_bag.bag_writer import BagWriter, serialize
from auv_common import interfaces, ros_io

from replay_gate import open_gate

N = 20
STEP_NS = 100_000_000
RELIABLE = QosProfile(depth=100)
LATCHED = QosProfile(depth=1, durability='transient_local')


def write_bag(bag_dir):
    """N steps of /clock, odometry and wrench at 0.1 s, and a latched path at t = 0."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry, Path
    from rosgraph_msgs.msg import Clock
    with BagWriter(str(bag_dir)) as bag:
        clock = bag.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [QosProfile(depth=10)])
        path = bag.add_topic('/auv/path', 'nav_msgs/msg/Path', [LATCHED])
        odom = bag.add_topic('/auv/odometry', 'nav_msgs/msg/Odometry', [RELIABLE])
        wrench = bag.add_topic('/auv/wrench_cmd', 'geometry_msgs/msg/WrenchStamped', [RELIABLE])
        p = Path()
        p.header.frame_id = 'world_ned'
        bag.write(path, serialize(p), 0)
        for k in range(N):
            t = (k + 10) * STEP_NS          # the bag starts at t = 1 s
            stamp = ros_io.ns_to_stamp(t)
            bag.write(clock, serialize(Clock(clock=stamp)), t)
            o = Odometry()
            ros_io.fill_odometry(o, stamp, [k, 2.0 * k, 5.0, 0.0, 0.0, 0.0], [1.5] + [0.0] * 5)
            bag.write(odom, serialize(o), t)
            w = WrenchStamped()
            w.header.stamp = stamp
            w.wrench.force.x = 10.0 + k
            bag.write(wrench, serialize(w), t)


class Inbox:
    """Subscribers of the test node that keep what arrives, with its wall time."""

    def __init__(self, node, topics):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        self.got = {name: [] for name in topics}
        self.subscriptions = []
        for name, type_name in topics.items():
            latched = name.endswith('/path')
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                             else DurabilityPolicy.VOLATILE)
            self.subscriptions.append(node.create_subscription(
                ros_io.msg_class(type_name), name,
                lambda msg, n=name: self.got[n].append((time.monotonic(), msg)), qos))


def run_replay(launcher, args):
    proc = launcher.start_command('replay', [sys.executable, '-m', 'auv_bag.replay', *args])
    return proc


def test_replay_plays_every_message_in_order_with_clock(launcher, ros_node, tmp_path):
    from rosgraph_msgs.msg import Clock
    write_bag(tmp_path / 'bag')
    inbox = Inbox(ros_node, {'/clock': 'rosgraph_msgs/msg/Clock',
                             '/auv/odometry': 'nav_msgs/msg/Odometry',
                             '/auv/wrench_cmd': 'geometry_msgs/msg/WrenchStamped',
                             '/auv/path': 'nav_msgs/msg/Path'})
    # It plays once every subscription of the test has matched both ways (the gate on
    # /clock: tests/replay_gate.py), not after a guess.
    proc = run_replay(launcher, [str(tmp_path / 'bag'), '--rate', '5', '--clock',
                                 '--start-delay', '60', '--wait-for', '/clock:=2',
                                 '/auv/odometry:=1', '/auv/wrench_cmd:=1', '/auv/path:=1'])
    gate = open_gate(ros_node, inbox.subscriptions, '/clock', Clock)
    done = ros_node.spin_until(lambda: proc.poll() is not None and
                               len(inbox.got['/auv/wrench_cmd']) >= N and
                               len(inbox.got['/auv/odometry']) >= N and
                               inbox.got['/auv/path'] and len(inbox.got['/clock']) >= N + 1,
                               timeout=30.0)
    log = open(proc.log_path, encoding='utf-8').read()
    assert done and proc.poll() == 0, log
    got = inbox.got
    # Nothing more than these: the replay's own count of what it sent (not a window of
    # silence), and what came.
    assert f'replayed {2 * N + 1} messages' in log, log
    assert [len(got[t]) for t in ('/auv/odometry', '/auv/wrench_cmd', '/auv/path')] == [N, N, 1]
    # Order and contents.
    assert [m.pose.pose.position.y for _, m in got['/auv/odometry']] == [2.0 * k for k in range(N)]
    assert [m.wrench.force.x for _, m in got['/auv/wrench_cmd']] == [10.0 + k for k in range(N)]
    assert got['/auv/path'][0][1].header.frame_id == 'world_ned'
    # /clock follows the bag's log times (each once: the recorded /clock is dropped).
    clocks = [ros_io.stamp_to_ns(m.clock) for _, m in got['/clock']]
    assert clocks == [0] + [(k + 10) * STEP_NS for k in range(N)]
    # Rate 5: the 1.9 s between the first and last step take at least 1.9 / 5 s of wall,
    # counted from the gate's creation (before the replay's first message: a busy test
    # process may take the first one late, never the last one early).
    wall = got['/auv/odometry'][-1][0] - gate.created
    assert wall >= (N - 1) * STEP_NS * 1e-9 / 5


def test_replay_selects_and_remaps_topics(launcher, ros_node, tmp_path):
    from nav_msgs.msg import Odometry
    write_bag(tmp_path / 'bag')
    inbox = Inbox(ros_node, {'/replayed/odometry': 'nav_msgs/msg/Odometry',
                             '/auv/odometry': 'nav_msgs/msg/Odometry',
                             '/auv/wrench_cmd': 'geometry_msgs/msg/WrenchStamped'})
    # It plays once the test's subscription has matched both ways (the gate), not
    # after a guess.
    proc = run_replay(launcher, [str(tmp_path / 'bag'), '--rate', 'max', '--topics',
                                 '/auv/odometry', '--remap', '/auv/odometry:=/replayed/odometry',
                                 '--start-delay', '60', '--wait-for', '/replayed/odometry:=2'])
    open_gate(ros_node, inbox.subscriptions[:1], '/replayed/odometry', Odometry)
    ros_node.spin_until(lambda: proc.poll() is not None and
                        len(inbox.got['/replayed/odometry']) >= N, timeout=30.0)
    log = open(proc.log_path, encoding='utf-8').read()
    assert proc.poll() == 0, log
    assert f'replayed {N} messages' in log, log   # what it sent: the selected topic only
    assert [m.pose.pose.position.x for _, m in inbox.got['/replayed/odometry']] == \
        [float(k) for k in range(N)]
    assert inbox.got['/auv/odometry'] == [] and inbox.got['/auv/wrench_cmd'] == []


def test_replay_options_and_bad_input(tmp_path):
    assert playback.parse_rate('max') == 0.0 and playback.parse_rate('2.5') == 2.5
    for bad in ('-1', 'fast', 'inf'):
        with pytest.raises(ValueError, match='rate'):
            playback.parse_rate(bad)
    assert playback.parse_remaps(['/a:=/b']) == {'/a': '/b'}
    with pytest.raises(ValueError, match='remap'):
        playback.parse_remaps(['/a=/b'])
    with pytest.raises(ValueError, match=r"\['/nope'\]"):
        playback.select_topics({'/a': None}, ['/nope'])
    assert playback.wall_offset(3 * STEP_NS, STEP_NS, 2.0) == pytest.approx(0.1)
    # Publishers report history 'unknown', depth 0: play with a usable history.
    offered = (QosProfile(history='unknown', depth=0, durability='transient_local'),)
    profile = playback.playback_profile(offered)
    assert (profile.history, profile.depth, profile.durability) == \
        ('keep_last', 1, 'transient_local')
    with pytest.raises(ValueError, match='no bag'):
        playback.BagReader(str(tmp_path / 'missing'))
    write_bag(tmp_path / 'bag')
    reader = playback.BagReader(str(tmp_path / 'bag'))
    assert reader.topics['/auv/path'].offered_qos_profiles[0].durability == 'transient_local'
    times = [t for _, t, _ in reader.messages()]
    assert times == sorted(times) and len(times) == 3 * N + 1
    assert interfaces.CLOCK.name in reader.topics


def test_replay_waits_for_the_named_subscribers_or_fails_naming_them(launcher, ros_node,
                                                                     tmp_path):
    """wait_for: with the test's one subscriber and two asked for, nothing is played and
    the replay exits 3 naming the topic and the counts; with the test's subscription and
    the gate asked for, it plays."""
    from nav_msgs.msg import Odometry
    write_bag(tmp_path / 'bag')
    inbox = Inbox(ros_node, {'/auv/odometry': 'nav_msgs/msg/Odometry'})
    proc = run_replay(launcher, [str(tmp_path / 'bag'), '--rate', 'max', '--topics',
                                 '/auv/odometry', '--start-delay', '3',
                                 '--wait-for', '/auv/odometry:=2'])
    ros_node.spin_until(lambda: proc.poll() is not None, timeout=30.0)
    log = open(proc.log_path).read()
    assert proc.poll() == 3, log
    # 1 of 2, or 0 of 2 when the test's subscription was not discovered in those 3 s.
    assert re.search(r'/auv/odometry has [01] of 2', log) and 'nothing was played' in log, log
    assert inbox.got['/auv/odometry'] == []
    # The second replay plays once the test's subscription has matched it both ways
    # (the first replay's publisher gone first, then the gate).
    assert ros_node.spin_until(lambda: inbox.subscriptions[0].get_publisher_count() == 0, 30.0)
    proc = run_replay(launcher, [str(tmp_path / 'bag'), '--rate', 'max', '--topics',
                                 '/auv/odometry', '--start-delay', '60',
                                 '--wait-for', '/auv/odometry:=2'])
    open_gate(ros_node, inbox.subscriptions, '/auv/odometry', Odometry)
    ros_node.spin_until(lambda: proc.poll() is not None and
                        len(inbox.got['/auv/odometry']) >= N, timeout=60.0)
    assert proc.poll() == 0, open(proc.log_path).read()
    assert len(inbox.got['/auv/odometry']) == N
    # A topic it does not play is a configuration error.
    proc = run_replay(launcher, [str(tmp_path / 'bag'), '--topics', '/auv/odometry',
                                 '--wait-for', '/auv/wrench_cmd:=1'])
    ros_node.spin_until(lambda: proc.poll() is not None, timeout=30.0)
    log = open(proc.log_path).read()
    assert proc.poll() == 2 and "does not play: ['/auv/wrench_cmd']" in log, log


def test_wait_for_items_are_checked():
    assert playback.parse_wait_for(['/a:=2', '/b:=1']) == {'/a': 2, '/b': 1}
    for bad in ('/a', '/a:=0', 'a:=1', '/a:=two'):
        with pytest.raises(ValueError, match='wait_for'):
            playback.parse_wait_for([bad])
