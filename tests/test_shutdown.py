"""Clean shutdown of every node (and the view): SIGINT or SIGTERM, once or twice (a
terminal's Ctrl-C under ros2 launch delivers two: the terminal's to the process group,
then launch's own), ends the node with exit code 0 and no traceback; the autopilot's last
act is the safe command (propeller stopped, fins neutral); the recorder closes its bag."""

import os
import signal
import sys

import pytest
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.ros_io import qos_for, seconds_to_ns, stamp_to_ns
from test_controller_node import PERIOD, autopilot_inputs, send_instant

NODES = {'plant': ('auv_dynamics', interfaces.ODOMETRY),
         'path': ('auv_path', interfaces.TARGET),
         'guidance': ('auv_guidance', interfaces.REFERENCE),
         'autopilot': ('auv_controller', interfaces.ACTUATOR_CMD),
         'recorder': ('auv_bag', None),
         'enu_view': ('auv_bringup', interfaces.ENU_ODOMETRY)}
SIGNALS = {'sigint': (signal.SIGINT,), 'sigint_twice': (signal.SIGINT, signal.SIGINT),
           'sigterm': (signal.SIGTERM,), 'sigterm_twice': (signal.SIGTERM, signal.SIGTERM)}


def wait_up(ros_node, proc, name, topic, namespace):
    """Wait until the node is up: its output topic has a publisher (the recorder: it
    logged that it records)."""
    if topic is None:
        assert ros_node.spin_until(lambda: 'recording' in open(proc.log_path).read(), 30.0), \
            proc.describe_exit()
        return
    full = f'{namespace}/{topic.name}'
    assert ros_node.spin_until(lambda: ros_node.count_publishers(full) > 0, 30.0), \
        f'{name} did not come up: {proc.describe_exit()}'


def assert_clean_exit(proc, how):
    code = proc.popen.wait(30.0)
    text = open(proc.log_path, encoding='utf-8').read()
    assert code == 0, f'{proc.name} after {how}: exit {code}\n{text[-2000:]}'
    for bad in ('Traceback', 'KeyboardInterrupt', 'Error'):
        assert bad not in text, f'{proc.name} after {how}: {bad!r} in its log\n{text[-2000:]}'


@pytest.mark.parametrize('how', sorted(SIGNALS))
@pytest.mark.parametrize('name', sorted(NODES))
def test_each_node_stops_cleanly_on_one_or_two_signals(launcher, ros_node, tmp_path, name,
                                                       how):
    package, topic = NODES[name]
    namespace = f'/stop_{name}_{how}'
    parameters = {'output': str(tmp_path / 'bag')} if name == 'recorder' else {}
    proc = launcher.start(package, name, name=f'{name}_{how}', parameters=parameters,
                          remaps={'__ns': namespace})
    wait_up(ros_node, proc, name, topic, namespace)
    for sig in SIGNALS[how]:
        os.killpg(proc.popen.pid, sig)
    assert_clean_exit(proc, how)
    if name == 'recorder':
        assert (tmp_path / 'bag' / 'metadata.yaml').is_file(), 'the bag was not closed'


@pytest.mark.parametrize('how', ['sigint_twice', 'sigterm'])
def test_the_autopilots_last_act_is_the_safe_command(launcher, ros_node, how):
    namespace = f'/last_{how}'
    proc = launcher.start('auv_controller', 'autopilot', name=f'last_{how}',
                          remaps={'__ns': namespace})
    ns = namespace + '/'
    pubs = autopilot_inputs(ros_node, ns)
    commands = []
    ros_node.create_subscription(JointState, ns + interfaces.ACTUATOR_CMD.name,
                                 commands.append, qos_for(interfaces.ACTUATOR_CMD))
    assert ros_node.spin_until(
        lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
        and ros_node.count_publishers(ns + interfaces.ACTUATOR_CMD.name) > 0, 30.0), \
        proc.describe_exit()
    # t_0 until the node answers (its publisher then reaches our subscription), then 1, 2.
    assert ros_node.until_answered(lambda: send_instant(pubs, 0), lambda: commands,
                                   period=5.0), proc.describe_exit()
    for k in (1, 2):   # each answered (by stamp: a late copy of t_0's answer is not it)
        send_instant(pubs, k)
        assert ros_node.spin_until(
            lambda: stamp_to_ns(commands[-1].header.stamp) == seconds_to_ns(k * PERIOD), 30.0)
    moving = dict(zip(commands[-1].name, commands[-1].velocity))['propeller']
    assert moving > 10.0, 'the law was not driving the propeller: nothing to stop'
    count = len(commands)
    for sig in SIGNALS[how]:
        os.killpg(proc.popen.pid, sig)
    assert ros_node.spin_until(lambda: len(commands) > count, 30.0), 'no last command'
    last = commands[-1]
    joints = dict(zip(last.name, zip(last.position, last.velocity)))
    assert joints['propeller'][1] == 0.0
    assert joints['stern_plane'][0] == 0.0 and joints['rudder'][0] == 0.0
    # Instant 2 was answered by the law: the safe command comes just after it.
    assert stamp_to_ns(last.header.stamp) == seconds_to_ns(2 * PERIOD) + 1
    assert_clean_exit(proc, how)
    assert len(commands) == count + 1


# A reliable reader in a process of its own (the test stops it with SIGSTOP: a reader
# that cannot acknowledge, as a recorder starved of CPU). It says when the first message
# reached it: the writer has matched it (matching is per side, so the graph's count of
# subscribers does not show that).
READER = '''
import sys, rclpy
from sensor_msgs.msg import JointState
from auv_common.ros_io import RELIABLE, use_dds_profile
def first(msg, said=[]):
    if not said:
        print('received', flush=True)
        said.append(True)
use_dds_profile()
rclpy.init()
node = rclpy.create_node('slow_reader')
node.create_subscription(JointState, sys.argv[1], first, RELIABLE)
rclpy.spin(node)
'''


def test_a_stopping_node_waits_for_its_readers_acknowledgement_and_names_what_was_not(
        launcher, ros_node):
    """The autopilot's last commands go to a reader that cannot acknowledge them: the
    node still stops (bounded by graph_node.FLUSH_ACK_LIMIT), exit 0, and its log names
    the topic a subscriber may have missed; the live reader got the safe command."""
    namespace = '/ack_wait'
    ns = namespace + '/'
    topic = ns + interfaces.ACTUATOR_CMD.name
    proc = launcher.start('auv_controller', 'autopilot', name='ack_wait',
                          remaps={'__ns': namespace})
    reader = launcher.start_command('slow_reader', [sys.executable, '-c', READER, topic])
    pubs = autopilot_inputs(ros_node, ns)
    commands = []
    ros_node.create_subscription(JointState, topic, commands.append,
                                 qos_for(interfaces.ACTUATOR_CMD))
    assert ros_node.spin_until(
        lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
        and ros_node.count_publishers(topic) > 0, 30.0), proc.describe_exit()
    # The answer to t_0 reached both readers, ours and the other process's: the
    # autopilot's writer has matched each of them.
    assert ros_node.until_answered(
        lambda: send_instant(pubs, 0),
        lambda: commands and 'received' in open(reader.log_path).read(), period=5.0), \
        f'{proc.describe_exit()} / {reader.describe_exit()}'
    os.kill(reader.popen.pid, signal.SIGSTOP)
    try:
        os.killpg(proc.popen.pid, signal.SIGINT)
        # The safe command is stamped 1 ns after t_0, the last instant answered (a copy
        # of t_0's answer, re-sent above, may still be on its way).
        assert ros_node.spin_until(lambda: stamp_to_ns(commands[-1].header.stamp) == 1,
                                   30.0), 'no safe command'
        assert_clean_exit(proc, 'sigint with a stopped reader')
    finally:
        os.kill(reader.popen.pid, signal.SIGCONT)
    text = open(proc.log_path, encoding='utf-8').read()
    assert 'not acknowledged' in text and interfaces.ACTUATOR_CMD.name in text, text[-2000:]
    joints = dict(zip(commands[-1].name, commands[-1].velocity))
    assert joints['propeller'] == 0.0


def test_the_profile_fast_dds_loads_has_a_short_heartbeat(tmp_path, domain_id):
    """config/dds/fastdds.xml, the profile every node points Fast DDS at: a reliable
    writer's heartbeat at most 0.1 s (Fast DDS's default is 3 s), and Fast DDS parses it
    without an error; a profile the environment names already is kept."""
    import subprocess
    import xml.etree.ElementTree as ET
    from auv_common.ros_io import DDS_PROFILE_ENV, use_dds_profile
    saved = os.environ.pop(DDS_PROFILE_ENV, None)
    try:
        path = use_dds_profile()
        assert os.path.isfile(path) and path.endswith(os.path.join('dds', 'fastdds.xml'))
        os.environ[DDS_PROFILE_ENV] = str(tmp_path / 'mine.xml')
        assert use_dds_profile() == str(tmp_path / 'mine.xml')
    finally:
        os.environ.pop(DDS_PROFILE_ENV, None)
        if saved is not None:
            os.environ[DDS_PROFILE_ENV] = saved
    ns = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    writer = ET.parse(path).getroot().find('f:data_writer', ns)
    assert writer.get('is_default_profile') == 'true'
    period = writer.find('f:times/f:heartbeatPeriod', ns)
    seconds = int(period.find('f:sec', ns).text) + int(period.find('f:nanosec', ns).text) * 1e-9
    assert 0 < seconds <= 0.1
    probe = subprocess.run(
        [sys.executable, '-c', 'import rclpy; rclpy.init(); '
         'n = rclpy.create_node("profile_probe"); '
         'n.create_publisher(__import__("std_msgs.msg").msg.Empty, "x", 1); print("up")'],
        env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id), **{DDS_PROFILE_ENV: path}),
        capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0 and 'up' in probe.stdout, probe.stderr
    assert 'XMLPARSER' not in probe.stderr and 'Error' not in probe.stderr, probe.stderr
