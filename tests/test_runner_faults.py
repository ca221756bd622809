"""The runner ends every process it started, says which node died and how, and still
closes the bag: on a node's death and on Ctrl-C (SIGINT)."""

import signal
import subprocess
import sys
import time

import psutil
import pytest
import yaml
from rosbags.rosbag2 import Reader

from auv_bag.reindex import scan
from auv_bringup.launcher import ros_environment
from domains import domain_for


def start_runner(tmp_path, name, domain=None, out=None, runner_params=None):
    """The runner on a long run called `name` into <out>/<name> (default <tmp_path>/out)
    on `domain` (default: the test domain of 'runner-<name>'), with `runner_params` added
    to the scenario's runner section: (Popen, bag folder). The run goes on past the
    path's end to 3000 s (~100 s wall at x30): the tests stop or kill it, and a fast
    machine never ends it before they act."""
    scenario = tmp_path / f'{name}.yaml'
    scenario.write_text(yaml.safe_dump({'runner': {'ros__parameters': {
        'name': name, 'duration': 3000.0, 'stop_at_path_end': False,
        **(runner_params or {})}}}))
    domain = domain_for(f'runner-{name}') if domain is None else domain
    out = tmp_path / 'out' if out is None else out
    env = ros_environment(domain, log_dir=tmp_path / 'ros-log')
    runner = subprocess.Popen(
        [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out', str(out),
         '--domain-id', str(domain)], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True)
    return runner, out / name / 'bag'


def end_runner(runner):
    """A runner still running after a failed check: it and every node it started end
    (SIGKILL of the runner alone would leave its nodes on the test's domain, where they
    would disturb the next test's graph)."""
    if runner.poll() is not None:
        return
    nodes = psutil.Process(runner.pid).children(recursive=True)
    runner.kill()
    runner.wait(30)
    for proc in nodes:
        try:
            proc.kill()
        except psutil.Error:
            pass


def node_process(runner, executable, timeout=120.0):
    """The child process of the runner that runs `executable`, once the run steps."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for child in psutil.Process(runner.pid).children(recursive=True):
            try:
                cmd = child.cmdline()
            except psutil.Error:
                continue
            if any(part.endswith(f'/lib/{executable.split("/")[0]}/{executable.split("/")[1]}')
                   for part in cmd):
                return child
        time.sleep(0.1)
    raise AssertionError(f'no {executable} process under the runner')


# The rebuilt or closed bag holds more odometry than this: the run was going when it
# was cut.
MIN_ODOMETRY = 20


def flushed_odometry(path):
    """How many /auv/odometry messages the chunks already on disk in the MCAP at `path`
    hold (a file the recorder is still writing: auv_bag.reindex.scan stops at the chunk
    being written)."""
    found = scan(str(path))
    odometry = {i for i, c in found.channels.items() if c.topic == '/auv/odometry'}
    return sum(1 for m in found.messages if m.channel_id in odometry)


def wait_for_steps(bag_dir, runner, timeout=180.0):
    """Until the recorder has flushed more than MIN_ODOMETRY odometry messages to disk
    (the graph is running, and a recorder killed now leaves them in its chunks; a file
    size is not enough: under load the first chunks are the nodes' start-up
    /parameter_events)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and runner.poll() is None:
        files = list(bag_dir.glob('*.mcap')) if bag_dir.is_dir() else []
        if files and flushed_odometry(files[0]) > MIN_ODOMETRY:
            return
        time.sleep(0.2)
    raise AssertionError('the run did not get going')


def children_of(runner_pid_children):
    return [p for p in runner_pid_children if p.is_running()
            and p.status() != psutil.STATUS_ZOMBIE]


def assert_bag_readable(bag_dir):
    with Reader(bag_dir) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts.get('/auv/odometry', 0) > MIN_ODOMETRY
        # Every message can be read back.
        n = sum(1 for _ in reader.messages())
        assert n == sum(counts.values())


@pytest.mark.parametrize('victim', ['auv_dynamics/plant', 'auv_path/path',
                                    'auv_guidance/guidance', 'auv_controller/autopilot',
                                    'auv_bag/recorder'])
def test_a_dead_node_is_named_and_the_bag_closed(tmp_path, victim):
    runner, bag = start_runner(tmp_path, 'dies')
    try:
        wait_for_steps(bag, runner)
        children = psutil.Process(runner.pid).children(recursive=True)
        node_process(runner, victim).send_signal(signal.SIGKILL)
        out, _ = runner.communicate(timeout=180)
    finally:
        end_runner(runner)
    assert runner.returncode == 1
    exe = victim.split('/')[1]
    assert f'node {exe} killed by SIGKILL' in out, out[-2000:]
    assert not children_of(children), 'processes left running'
    if exe == 'recorder':
        # Killed before closing its bag: the runner rebuilt it from the flushed chunks.
        assert 'bag reindexed:' in out and 'MCAP rewritten' in out, out[-2000:]
        assert list(bag.glob('*.mcap.truncated'))
    else:
        assert 'reindexed' not in out
    assert_bag_readable(bag)


def test_ctrl_c_stops_the_graph_and_closes_the_bag(tmp_path):
    runner, bag = start_runner(tmp_path, 'ctrlc')
    try:
        wait_for_steps(bag, runner)
        children = psutil.Process(runner.pid).children(recursive=True)
        runner.send_signal(signal.SIGINT)
        out, _ = runner.communicate(timeout=180)
    finally:
        end_runner(runner)
    assert runner.returncode == 1
    assert 'interrupted: stopped by SIGINT' in out, out[-2000:]
    assert not children_of(children), 'processes left running'
    assert_bag_readable(bag)
