"""The graph as ``ros2 launch ... record:=true`` runs it, without the runner:
every node of the launch file started with its parameters; the plant ends by itself at
the mission's end (exit 0) and, as launch's on_exit="shutdown" does, every other node
then gets SIGINT at once. Each exits 0 and the bag is complete: every instant of every
answer topic, the commands at t = 0 and the autopilot's final safe command (the
recorder stops last by itself), and `python -m auv_bringup.verdict BAG` says complete."""

import subprocess
import sys

import pytest
import yaml

from auv_bringup.launch_xml import launch_file_path, read_launch_file, write_values_file
from auv_bringup.scenario import load_scenario
from auv_common import interfaces

LINE = {'path.waypoints': [0.0, 0.0, 5.0, 40.0, 0.0, 5.0], 'path.segment_types': ['line']}


def stamps(bag_dir, topic):
    from rosbags.rosbag2 import Reader
    from auv_common.cdr import clock_ns
    with Reader(str(bag_dir)) as reader:
        wanted = [c for c in reader.connections if c.topic == topic]
        return [clock_ns(raw) for _, _, raw in reader.messages(connections=wanted)]


def without_repeated_start(values):
    """`values` (stamps, ns) with the copies of a leading t_0 = 0 dropped but one."""
    repeats = 0
    while repeats + 1 < len(values) and values[repeats + 1] == 0 == values[0]:
        repeats += 1
    return values[repeats:]


def start_graph(launcher, tmp_path, arguments):
    """Every node of the launch file with `arguments` and record:=true on a 40 m line, as
    launch starts them: ({name: NodeProcess}, bag folder)."""
    bag = tmp_path / 'bag'
    source = tmp_path / 'line.yaml'
    source.write_text(yaml.safe_dump({
        '/**/path': {'ros__parameters': LINE},
        '/**/plant': {'ros__parameters': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]}},
        '/**/recorder': {'ros__parameters': {'output': str(bag)}}}))
    scenario = tmp_path / 'scenario.yaml'
    load_scenario(source).write(scenario)       # resolved, as rcl reads it
    nodes = read_launch_file(launch_file_path(), {'scenario': str(scenario), 'record': 'true',
                                                  **arguments})
    return {n.name: launcher.start_launched(
        n, lambda node, values: write_values_file(tmp_path / 'launch', node, values))
        for n in nodes}, bag


@pytest.mark.parametrize('arguments,ends', [
    ({}, 'complete'),                                  # end:=stop: at the path's end
    ({'end': 'loiter', 'duration': '60.0'}, 'duration'),  # loiter until the duration
])
def test_a_launched_recording_ends_by_itself_and_is_complete(launcher, tmp_path, arguments,
                                                              ends):
    procs, bag = start_graph(launcher, tmp_path, arguments)
    plant = procs['plant']
    assert plant.popen.wait(300.0) == 0, open(plant.log_path).read()
    # What launch does when a node with on_exit="shutdown" ends: SIGINT to the others at
    # once (then SIGTERM after 5 s, which the nodes only note).
    others = [p for name, p in procs.items() if name != 'plant']
    codes = launcher.stop_together(others, timeout=30.0)
    assert codes == [0] * len(others), [(p.name, open(p.log_path).read()) for p in others]
    plant_log = open(plant.log_path).read()
    assert ('path complete at' if ends == 'complete' else 'duration 60.0 s reached') in plant_log
    verdict = subprocess.run([sys.executable, '-m', 'auv_bringup.verdict', str(bag)],
                             capture_output=True, text=True, timeout=120)
    assert (verdict.returncode, verdict.stdout.strip()) == (0, 'complete'), verdict.stderr
    # The plant re-publishes t_0 until its first command (startup_republish_period), and
    # each node answers a repeated t_0 again: copies of t_0 are the only repeats.
    odometry = without_repeated_start(stamps(bag, '/auv/odometry'))
    last = max(odometry)
    assert odometry == sorted(set(odometry)) and odometry[0] == 0
    assert odometry == [k * 10**8 for k in range(len(odometry))]   # every instant, in order
    if ends == 'duration':
        assert last == 60 * 10**9
    for topic in ('target', 'path/errors', 'guidance/reference'):
        assert without_repeated_start(stamps(bag, f'{interfaces.NAMESPACE}/{topic}')) \
            == odometry, topic
    for topic in ('actuator_cmd', 'wrench_cmd'):
        # Every instant, then the final safe command, stamped 1 ns after the last.
        assert without_repeated_start(stamps(bag, f'{interfaces.NAMESPACE}/{topic}')) \
            == odometry + [last + 1], topic
