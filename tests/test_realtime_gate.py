"""The real-time plant (`mode: realtime`) holds its first instant until its start gate
opens, as a lockstep plant does: its wall-clock steps start once odometry has its
subscribers, so a recorded real-time run holds every instant of every topic from t_0."""

import subprocess
import sys
import time

import yaml
from nav_msgs.msg import Odometry

from auv_bringup import verdict
from auv_bringup.launcher import ros_environment
from auv_common import interfaces as itf
from auv_common.ros_io import qos_for, seconds_to_ns, stamp_to_ns
from domains import domain_for

PERIOD_NS = 100_000_000
ODOMETRY = f'{itf.NAMESPACE}/{itf.ODOMETRY.name}'


def test_the_realtime_plant_holds_t0_until_its_gate_opens(launcher, ros_node):
    plant = launcher.start('auv_dynamics', 'plant', parameters={
        'mode': 'realtime', 'start_subscribers': 2})
    first, second = [], []
    sub = ros_node.create_subscription(Odometry, ODOMETRY,
                                       lambda m: first.append(stamp_to_ns(m.header.stamp)),
                                       qos_for(itf.ODOMETRY))
    # Our reader matched the plant's odometry (reliable: whatever it publishes now comes).
    assert ros_node.spin_until(lambda: sub.get_publisher_count() > 0, 60.0), \
        plant.describe_exit()
    # One subscriber of two: for 3 s the plant publishes nothing, not even t_0.
    held_until = time.monotonic() + 3.0
    ros_node.spin_until(lambda: time.monotonic() > held_until or first, 10.0)
    assert first == [], f'the plant stepped before its gate opened: {first[:5]}'
    assert plant.poll() is None
    ros_node.create_subscription(Odometry, ODOMETRY,
                                 lambda m: second.append(stamp_to_ns(m.header.stamp)),
                                 qos_for(itf.ODOMETRY))
    assert ros_node.spin_until(lambda: len(first) >= 10, 60.0), first
    # t_0 first, then one instant per period: none lost, none before the gate.
    assert first[0] == 0
    assert first == [k * PERIOD_NS for k in range(len(first))]
    with open(plant.log_path, encoding='utf-8', errors='replace') as log:
        assert '2 subscribers: starting' in log.read()


def test_a_recorded_realtime_run_holds_every_instant(tmp_path):
    scenario = tmp_path / 'realtime.yaml'
    scenario.write_text(yaml.safe_dump({
        'runner': {'ros__parameters': {'name': 'realtime', 'duration': 10.0}},
        'plant': {'ros__parameters': {'mode': 'realtime'}}}))
    domain = domain_for('realtime-run')
    runner = subprocess.run(
        [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out', str(tmp_path / 'out'),
         '--domain-id', str(domain)], env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
        timeout=240)
    out = runner.stdout
    status = [line for line in out.splitlines() if line.startswith('realtime: ')][-1]
    # The scenario's time over; a missed deadline (a busy machine) is named, not a loss.
    assert 'scenario time 10.0 s over' in status, out[-2000:]
    assert 'recording lost messages' not in status, status
    assert runner.returncode in (0, verdict.DEGRADED_EXIT), out[-2000:]
    content = verdict.bag_content(tmp_path / 'out' / 'realtime' / 'bag')
    instants = verdict.expected_instants(content.statuses, seconds_to_ns(content.period))
    assert len(instants) == 101   # t_0 .. t_100 (10 s at 0.1 s)
    losses = verdict.recording_losses(None, instants, content=content)
    assert set(losses) == {t.name for t in verdict.INSTANT_TOPICS}
    assert {t: missing for t, (missing, _) in losses.items() if missing} == {}
    others = [r for r in verdict.reasons(content.statuses, losses)
              if 'missed deadlines' not in r]
    assert others == [], others
