"""config/methods/field.yaml through the graph when the noise comes from outside the
project: an unmodified plant whose odometry and water velocity go to
tests/noise_relay.py (white noise, one instant of delay, its own random stream), which
hands them on to path, guidance and autopilot as a driver would. The targets of both
cases (0.1 m / 0.1 s, 0.5 m / 0.2 s) on the commands the autopilot published and the
plant's exact pose."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from geometry_msgs.msg import TwistStamped  # noqa: F401  (the relay's types)
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.ros_io import qos_for, read_odometry, stamp_to_ns
from auv_guidance.guidance_node import read_target
from auv_path.error_model import tracking_errors

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(HERE, '..', 'config')
NS = interfaces.NAMESPACE


@pytest.mark.parametrize('position, delay_steps, fin_max, distance_max',
                         [(0.1, 1, 3.0, 0.35), (0.5, 2, 5.0, 0.5)])
def test_field_meets_the_targets_with_noise_from_a_relay(launcher, ros_node, tmp_path, position,
                                                         delay_steps, fin_max, distance_max):
    params = tmp_path / 'field.yaml'
    subprocess.run([sys.executable, '-m', 'auv_bringup.scenario', '--resolve',
                    os.path.join(CONFIG, 'scenarios', 'paper_method1.yaml'),
                    os.path.join(CONFIG, 'methods', 'field.yaml'), '-o', str(params)],
                   check=True)
    truth, targets, commands, complete = {}, {}, {}, []
    # Readers deeper than the run (3100 instants): on a busy machine this process takes
    # its messages seconds late, and a keep-last reader of the graph's depth (1000) would
    # drop what it has not taken yet.
    whole_run = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                           reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(Odometry, f'{NS}/raw/odometry', lambda m: truth.__setitem__(
        stamp_to_ns(m.header.stamp), read_odometry(m)[0]), whole_run)
    ros_node.create_subscription(Odometry, f'{NS}/target', lambda m: targets.__setitem__(
        stamp_to_ns(m.header.stamp), read_target(m)), whole_run)
    ros_node.create_subscription(JointState, f'{NS}/actuator_cmd', lambda m: commands.__setitem__(
        stamp_to_ns(m.header.stamp), (m.velocity[0], m.position[1], m.position[2])),
        whole_run)
    ros_node.create_subscription(JointState, f'{NS}/path/complete', lambda m: complete.append(
        (stamp_to_ns(m.header.stamp), m.position[0])), qos_for(interfaces.PATH_COMPLETE))
    nodes = [launcher.start(package, exe, params_files=[params]) for package, exe in
             (('auv_path', 'path'), ('auv_guidance', 'guidance'),
              ('auv_controller', 'autopilot'))]
    relay = launcher.start_command('relay', [sys.executable, os.path.join(HERE, 'noise_relay.py'),
                                             '--position', str(position),
                                             '--delay-steps', str(delay_steps)])
    # The relay's outputs reach the three nodes (and nothing else publishes them).
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(f'{NS}/odometry') >= 3
                               and ros_node.count_publishers(f'{NS}/odometry') == 1
                               and ros_node.count_subscribers(f'{NS}/raw/odometry') >= 2, 120.0), \
        [n.describe_exit() for n in nodes + [relay]]
    plant = launcher.start('auv_dynamics', 'plant', params_files=[params],
                           parameters={'stop_at_path_end': True},
                           remaps={f'{NS}/odometry': f'{NS}/raw/odometry',
                                   f'{NS}/water_velocity': f'{NS}/raw/water_velocity'})

    def done():
        ends = [s for s, flag in complete if flag > 0.5]
        return bool(ends) and max(commands, default=-1) >= ends[0] \
            and max(targets, default=-1) >= ends[0]
    assert ros_node.spin_until(done, 1200.0), \
        [p.describe_exit() for p in nodes + [relay, plant]] + [len(commands)]
    t_end = next(s for s, flag in complete if flag > 0.5)
    stamps = np.array(sorted(s for s in commands if s <= t_end))
    t = stamps * 1e-9
    assert len(stamps) > 3000 and t[-1] > 300.0          # every instant to the path's end
    cmd = np.array([commands[s] for s in stamps])
    after = t >= 60.0
    span = t[after][-1] - t[after][0]
    stern, rudder = (math.degrees(np.sum(np.abs(np.diff(cmd[after, j]))) / span) for j in (1, 2))
    rpm = cmd[after, 0] * 60.0 / (2.0 * math.pi)
    steps = int(np.sum(np.abs(np.diff(rpm)) >= 500.0))
    late = [s for s in stamps if s * 1e-9 >= 150.0 and s in truth and s in targets]
    assert len(late) > 0.95 * np.sum(t >= 150.0)
    distance = np.mean([math.hypot(*tracking_errors(truth[s], *targets[s][:3])[1:3])
                        for s in late])
    figures = f'fin {stern:.2f} / {rudder:.2f} deg/s, {steps} steps, {distance:.3f} m'
    print(f'relay {position} m, {delay_steps} instants of delay: {figures}')
    assert stern <= fin_max and rudder <= fin_max, figures
    assert steps == 0, figures
    assert distance <= distance_max, figures
