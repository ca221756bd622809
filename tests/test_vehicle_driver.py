"""A real vehicle's driver in the plant's place: path, guidance and autopilot on the wall
clock (use_sim_time false, sync_mode latest) against a stand-in driver that publishes
best-effort odometry at 20 Hz and water velocity at 5 Hz, not co-stamped, with jitter:
the vehicle converges onto the path. On a loaded machine the test judges what the
software promises under the load it got: the driver measures the gaps (0.5 s or more
without publishing or without a command) and runs on 20 s after the last; the autopilot
may go to its safe state only if there was one, and must have left it. And ROS 2's QoS
overrides reach every subscription: a best-effort publisher in lockstep (exact) mode gets
through once the subscription is overridden, and is refused (incompatible QoS, logged)
without."""

import os
import sys
import time

import numpy as np
import yaml
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data

from auv_common import interfaces
from auv_common.ros_io import fill_odometry, fill_twist, ns_to_stamp, read_odometry, stamp_to_ns

HERE = os.path.dirname(os.path.abspath(__file__))
LINE_Y, LINE_Z = 8.0, 5.0      # the path: a line north at y = 8 m, z = 5 m
DURATION = 40.0                # wall s of the driver; it starts 4 m off, underway


def parameter_file(tmp_path):
    tree = {'/**': {'use_sim_time': False, 'sync_mode': 'latest'},
            '/**/path': {'path': {'waypoints': [0.0, LINE_Y, LINE_Z, 300.0, LINE_Y, LINE_Z],
                                  'segment_types': ['line']},
                         'target': {'start': 'nearest'}}}
    path = tmp_path / 'vehicle.yaml'
    path.write_text(yaml.safe_dump({k: {'ros__parameters': v} for k, v in tree.items()}))
    return path


def test_the_graph_follows_the_path_with_a_real_time_best_effort_driver(launcher, ros_node,
                                                                       tmp_path):
    params = parameter_file(tmp_path)
    nodes = [launcher.start(package, exe, params_files=[params]) for package, exe in
             (('auv_path', 'path'), ('auv_guidance', 'guidance'),
              ('auv_controller', 'autopilot'))]
    track = []
    ros_node.create_subscription(Odometry, interfaces.NAMESPACE + '/odometry',
                                 lambda m: track.append([stamp_to_ns(m.header.stamp) * 1e-9,
                                                         *read_odometry(m)[0][:3]]),
                                 qos_profile_sensor_data)
    # The three nodes listen to odometry before the driver starts.
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(
        interfaces.NAMESPACE + '/odometry') >= 4, 60.0), [n.describe_exit() for n in nodes]
    driver = launcher.start_command('driver', [sys.executable, os.path.join(
        HERE, 'stand_in_driver.py'), '--duration', str(DURATION), '--eta', '0', '4', '5', '0',
        '0', '0', '--nu', '1', '0', '0', '0', '0', '0', '--rpm', '1100'])
    assert ros_node.spin_until(lambda: driver.poll() is not None, 300.0)
    assert driver.poll() == 0, open(driver.log_path).read()[-2000:]
    summary = open(driver.log_path).read().strip().splitlines()[-1]
    print(summary)
    assert summary.startswith('gaps: '), summary
    gaps = int(summary.split()[1].rstrip(','))
    stamp, track = np.array(track)[:, 0], np.array(track)[:, 1:]
    # The driver's stamps (its clock), not a count of what a loaded machine delivered:
    # the samples received span its run, and its last 5 s hold a good share of its 100
    assert stamp[-1] - stamp[0] > DURATION - 5, f'odometry over {stamp[-1] - stamp[0]:.1f} s'
    cross = np.hypot(track[:, 1] - LINE_Y, track[:, 2] - LINE_Z)
    assert cross[0] > 3.5                                 # it started well off the path
    last = cross[stamp >= stamp[-1] - 5.0]                # the driver's last 5 s
    assert len(last) >= 20, f'{len(last)} odometry samples in the last 5 s'
    assert last.max() < 1.0, f'cross-track error over the last 5 s: {last.max():.2f} m'
    assert track[-1, 0] > 15.0                            # and it went along the path
    for node in nodes:
        assert node.poll() is None, node.describe_exit()
        log = open(node.log_path, encoding='utf-8').read()
        assert 'incompatible' not in log, log[-2000:]
        if 'safe state:' in log:
            # The safe state is the promise for a starved stream (it should go there),
            # not for a good one; and it is left once the inputs are good again.
            assert gaps > 0, f'safe state without a starved stream ({summary}): {log[-2000:]}'
            assert log.rindex('safe state left') > log.rindex('safe state:'), log[-2000:]


def test_qos_overrides_reach_the_lockstep_subscriptions(launcher, ros_node):
    """exact mode subscribes odometry reliable: a best-effort publisher is refused (the
    node logs it) until qos_overrides.<topic>.subscription.reliability says best_effort."""
    pubs = {name: ros_node.create_publisher(cls, f'/{name}_ns/{topic}', qos_profile_sensor_data)
            for name in ('plain', 'overridden')
            for cls, topic in ((Odometry, 'odometry'),)}
    water = {name: ros_node.create_publisher(TwistStamped, f'/{name}_ns/water_velocity',
                                             qos_profile_sensor_data)
             for name in ('plain', 'overridden')}
    overrides = {f'qos_overrides./overridden_ns/{t}.subscription.reliability': 'best_effort'
                 for t in ('odometry', 'water_velocity')}
    procs = {'plain': launcher.start('auv_path', 'path', name='plain',
                                     remaps={'__ns': '/plain_ns'}),
             'overridden': launcher.start('auv_path', 'path', name='overridden',
                                          parameters=overrides,
                                          remaps={'__ns': '/overridden_ns'})}
    targets = {name: [] for name in procs}
    for name in procs:
        ros_node.create_subscription(Odometry, f'/{name}_ns/target', targets[name].append,
                                     10)
    log = procs['plain'].log_path
    assert ros_node.spin_until(
        lambda: 'odometry: a publisher offers a QoS incompatible' in open(log).read()
        and pubs['overridden'].get_subscription_count() > 0
        and water['overridden'].get_subscription_count() > 0, 30.0)
    assert pubs['plain'].get_subscription_count() == 0
    eta = [0.0, -20.0, 5.0, 0.0, 0.0, 0.0]
    nu = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]

    def send():
        for name in procs:
            pubs[name].publish(fill_odometry(Odometry(), ns_to_stamp(0), eta, nu))
            water[name].publish(fill_twist(TwistStamped(), ns_to_stamp(0), nu))
    # Best effort may drop a sample: send t_0 until the overridden node answers it (the
    # nodes answer a re-sent t_0 with the same output).
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        send()
        if ros_node.spin_until(lambda: targets['overridden'], 0.2):
            break
    assert targets['overridden'], 'the overridden subscription got nothing'
    assert not targets['plain'], 'a reliable subscription matched a best-effort publisher'
