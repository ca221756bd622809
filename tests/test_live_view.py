"""The live view (live_view, launch argument live:=true, runner.live): a client of the
Foxglove WebSocket protocol (foxglove.sdk.v1, written here on tornado's WebSocket client)
gets the graph's topics advertised with their ROS 2 schema texts, and the published
messages' CDR bytes unchanged; a latched topic reaches a client that subscribes after it
was published; the node stops on SIGINT with exit 0."""

import asyncio
import json
import os
import queue
import re
import signal
import struct
import threading
import time

import pytest
from nav_msgs.msg import Odometry, Path
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message

from auv_bag.bag_schema import full_definition
from auv_bringup.live_view_node import check_parameters, served_topics, subscription_qos
from auv_common import interfaces
from auv_common.params import ConfigError
from auv_common.ros_io import LATCHED, SENSOR

SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01   # server binary opcode: subscription id, log time, payload


class Client:
    """A Foxglove WebSocket client on a thread of its own: text frames (JSON) and binary
    frames arrive in `frames`."""

    def __init__(self, url):
        from tornado.websocket import websocket_connect
        self.frames = queue.Queue()
        self.loop = asyncio.new_event_loop()
        ready = queue.Queue()

        async def connect():
            try:
                self.ws = await websocket_connect(url, subprotocols=[SUBPROTOCOL])
            except Exception as error:   # reported to the test thread
                ready.put(error)
                return
            ready.put(None)
            while True:
                message = await self.ws.read_message()
                self.frames.put(message)
                if message is None:
                    return

        self.thread = threading.Thread(
            target=lambda: self.loop.run_until_complete(connect()), daemon=True)
        self.thread.start()
        error = ready.get(timeout=30.0)
        if error is not None:
            raise error

    def send(self, op):
        async def write():
            await self.ws.write_message(json.dumps(op))
        asyncio.run_coroutine_threadsafe(write(), self.loop).result(10.0)

    def next_json(self, op, timeout=30.0):
        """The next text frame whose op is `op`."""
        deadline = time.monotonic() + timeout
        while True:
            frame = self.frames.get(timeout=max(0.01, deadline - time.monotonic()))
            if isinstance(frame, str) and json.loads(frame).get('op') == op:
                return json.loads(frame)

    def next_data(self, subscription, timeout):
        """(log time, payload) of the next message of `subscription`, or None."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                frame = self.frames.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                return None
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
                if sub_id == subscription:
                    return log_time, frame[13:]
        return None

    def close(self):
        self.loop.call_soon_threadsafe(self.ws.close)
        self.thread.join(10.0)


def test_parameters_are_checked_in_one_line():
    ok = {'host': '127.0.0.1', 'port': 8765, 'topics': []}
    check_parameters(ok)
    check_parameters({**ok, 'topics': None})   # an empty list read from a parameter file
    for bad in ({'port': 70000}, {'port': True}, {'host': ''}, {'topics': ['']}):
        with pytest.raises(ConfigError, match='live_view: '):
            check_parameters({**ok, **bad})
    with pytest.raises(ConfigError, match="'nope' is not a topic of the graph"):
        served_topics(['odometry', 'nope'], '/auv')


def test_every_topic_of_interfaces_by_default_with_its_qos():
    topics = dict(served_topics([], '/auv'))
    assert topics['/auv/odometry'] is interfaces.ODOMETRY
    assert topics['/tf_static'] is interfaces.TF_STATIC
    assert topics['/clock'] is interfaces.CLOCK
    assert '/auv/enu/markers' in topics and '/auv/path/errors' in topics
    assert subscription_qos(interfaces.PATH) is LATCHED
    assert subscription_qos(interfaces.TF_STATIC) is LATCHED
    assert subscription_qos(interfaces.ACTUATOR_CMD) is SENSOR


def server_url(proc, timeout=60.0):
    """ws://host:port from the node's log line (it serves on a free port: port 0)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        match = re.search(r'on (ws://[\d.]+:\d+)', open(proc.log_path).read())
        if match:
            return match.group(1)
        assert proc.poll() is None, open(proc.log_path).read()
        time.sleep(0.05)   # polls the log for the line: the wait ends on the event
    raise AssertionError(f'no server line: {open(proc.log_path).read()}')


def odometry_message():
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = 'world_ned', 'base_link_frd'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 250_000_000
    msg.pose.pose.position.x, msg.pose.pose.position.y = 40.0, -12.5
    msg.twist.twist.linear.x = 1.5
    msg.pose.pose.orientation.w = 1.0
    return msg


def test_a_foxglove_client_gets_the_graph_topics_and_their_cdr_bytes(launcher, ros_node):
    namespace = '/live_test'
    proc = launcher.start('auv_bringup', 'live_view', parameters={'port': 0},
                          remaps={'__ns': namespace})
    url = server_url(proc)
    # A latched path, published before any client connects.
    path = Path()
    path.header.frame_id = 'world_ned'
    for x in (0.0, 25.0, 50.0):
        pose = PoseStamped()
        pose.pose.position.x = x
        path.poses.append(pose)
    path_pub = ros_node.create_publisher(Path, f'{namespace}/{interfaces.PATH.name}', LATCHED)
    path_pub.publish(path)
    odometry_pub = ros_node.create_publisher(
        Odometry, f'{namespace}/{interfaces.ODOMETRY.name}', SENSOR)
    assert ros_node.spin_until(lambda: odometry_pub.get_subscription_count() > 0
                               and path_pub.get_subscription_count() > 0, 60.0), \
        open(proc.log_path).read()

    client = Client(url)
    try:
        assert client.next_json('serverInfo')['name'] == 'auv live_view'
        channels = {c['topic']: c for c in client.next_json('advertise')['channels']}
        assert set(dict(served_topics([], namespace))) <= set(channels)
        odometry = channels[f'{namespace}/odometry']
        assert (odometry['encoding'], odometry['schemaEncoding'], odometry['schemaName']) == (
            'cdr', 'ros2msg', 'nav_msgs/msg/Odometry')
        assert odometry['schema'] == full_definition('nav_msgs/msg/Odometry')
        assert channels['/tf']['schemaName'] == 'tf2_msgs/msg/TFMessage'
        client.send({'op': 'subscribe', 'subscriptions': [
            {'id': 11, 'channelId': odometry['id']}]})
        sent = odometry_message()
        got = None
        deadline = time.monotonic() + 60.0
        while got is None and time.monotonic() < deadline:
            odometry_pub.publish(sent)   # again until the subscription is in place
            got = client.next_data(11, 0.5)
        assert got is not None, 'no odometry frame'
        _, payload = got
        # The CDR of the message as published (alignment padding may differ: its bytes
        # are not specified), decoded to the values sent.
        assert len(payload) == len(serialize_message(sent))
        back = deserialize_message(payload, Odometry)
        assert (back.pose.pose.position.x, back.pose.pose.position.y) == (40.0, -12.5)
        assert back.twist.twist.linear.x == 1.5 and back.header.stamp.nanosec == 250_000_000
    finally:
        client.close()

    # A client that subscribes to the latched path later still gets it (published once).
    late = Client(url)
    try:
        late.next_json('serverInfo')
        channels = {c['topic']: c for c in late.next_json('advertise')['channels']}
        late.send({'op': 'subscribe', 'subscriptions': [
            {'id': 3, 'channelId': channels[f'{namespace}/path']['id']}]})
        got = late.next_data(3, 30.0)
        assert got is not None, 'the latched path did not reach a late client'
        back = deserialize_message(got[1], Path)
        assert [p.pose.position.x for p in back.poses] == [0.0, 25.0, 50.0]
    finally:
        late.close()

    os.killpg(proc.popen.pid, signal.SIGINT)
    code = proc.popen.wait(30.0)
    text = open(proc.log_path, encoding='utf-8').read()
    assert code == 0, text[-2000:]
    assert 'Traceback' not in text, text[-2000:]


def test_a_port_in_use_is_one_line_and_exit_2(launcher, tmp_path):
    import socket
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = launcher.start('auv_bringup', 'live_view', parameters={'port': port},
                              remaps={'__ns': '/live_busy'})
        code = proc.popen.wait(60.0)
    text = open(proc.log_path, encoding='utf-8').read()
    assert code == 2, text
    assert f'live_view: configuration error: live_view: cannot serve on 127.0.0.1:{port}' \
        in text, text
    assert 'Traceback' not in text, text


def test_every_topic_of_the_shipped_layout_is_served():
    """docs/foxglove_layout.json works on the live view unchanged: each topic it shows is
    one the view serves by default (under /auv)."""
    layout = open(os.path.join(os.path.dirname(__file__), '..', 'docs', 'foxglove_layout.json'),
                  encoding='utf-8').read()
    used = set(re.findall(r'"(/[a-z_/]+)[".\[]', layout))
    assert {'/auv/enu/odometry', '/auv/path/errors', '/diagnostics'} <= used
    assert used <= set(dict(served_topics([], interfaces.NAMESPACE)))


def test_the_runner_starts_it_with_runner_live(tmp_path):
    """runner.live: true: the runner starts live_view from the launch file; a client that
    connects during the run gets the vehicle's odometry at the run's instants and the
    latched path, and the run stays complete (the bag loses nothing: the plant counts the
    view among its odometry listeners)."""
    import yaml
    from auv_bringup.run import run_scenario
    from auv_bringup.scenario import load_scenario
    from domains import domain_for
    path = tmp_path / 'live.yaml'
    path.write_text(yaml.safe_dump({
        '/**/runner': {'ros__parameters': {'name': 'live', 'duration': 20.0, 'live': True}},
        '/**/live_view': {'ros__parameters': {'port': 0}}}))
    log = tmp_path / 'live' / 'logs' / 'live_view.log'
    got = {'odometry': [], 'path': []}
    done = threading.Event()
    failure = []

    def watch():
        try:
            deadline = time.monotonic() + 120.0
            url = None
            while url is None and not done.is_set() and time.monotonic() < deadline:
                text = log.read_text() if log.exists() else ''
                match = re.search(r'on (ws://[\d.]+:\d+)', text)
                url = match.group(1) if match else None
                time.sleep(0.05)   # polls the log for the line: ends on the event
            if url is None:
                failure.append('no server line')
                return
            client = Client(url)
            channels = {c['topic']: c['id'] for c in client.next_json('advertise')['channels']}
            client.send({'op': 'subscribe', 'subscriptions': [
                {'id': 1, 'channelId': channels['/auv/odometry']},
                {'id': 2, 'channelId': channels['/auv/path']}]})
            while True:
                try:
                    frame = client.frames.get(timeout=1.0)
                except queue.Empty:
                    if done.is_set():
                        break
                    continue
                if frame is None:
                    break
                if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                    sub_id, _ = struct.unpack_from('<IQ', frame, 1)
                    got['odometry' if sub_id == 1 else 'path'].append(frame[13:])
        except Exception as error:   # reported by the test thread
            failure.append(repr(error))

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        result = run_scenario(load_scenario(path), tmp_path, domain_for('live-runner'),
                              progress=False)
    finally:
        done.set()
        watcher.join(30.0)
    assert result.ok, result.message
    assert not failure, failure
    assert 'live_view' in result.cpu_seconds
    assert got['path'], 'no path for a client that subscribed after it was published'
    poses = deserialize_message(got['path'][0], Path).poses
    assert len(poses) >= 2
    assert got['odometry'], 'no odometry during the run'
    stamps = [deserialize_message(m, Odometry).header.stamp for m in got['odometry']]
    # Each is one of the run's instants (control period 0.1 s), in order.
    ns = [s.sec * 1_000_000_000 + s.nanosec for s in stamps]
    assert all(n % 100_000_000 == 0 and 0 <= n <= 20_000_000_000 for n in ns), ns[:5]
    assert ns == sorted(ns)


def test_sigterm_stops_it_with_exit_0_and_help_lists_its_parameters(launcher):
    import subprocess
    from auv_bringup.launcher import executable_path
    proc = launcher.start('auv_bringup', 'live_view', parameters={'port': 0},
                          remaps={'__ns': '/live_term'})
    url = server_url(proc)
    os.killpg(proc.popen.pid, signal.SIGTERM)
    code = proc.popen.wait(30.0)
    text = open(proc.log_path, encoding='utf-8').read()
    assert code == 0 and 'Traceback' not in text, text[-2000:]
    with pytest.raises(OSError):   # the server is gone with the node
        import socket
        host, port = url[len('ws://'):].rsplit(':', 1)
        socket.create_connection((host, int(port)), timeout=5.0).close()
    shown = subprocess.run([executable_path('auv_bringup', 'live_view'), '--help'],
                           capture_output=True, text=True, timeout=60)
    assert shown.returncode == 0
    assert "host = '127.0.0.1'" in shown.stdout and 'port = 8765' in shown.stdout
