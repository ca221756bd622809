"""The runner meets a deployment's faults: a console that is gone (stdout or stderr a
pipe closed early), a recorder that cannot write its bag (a file-size limit, an
immutable folder), a short run whose plant ends by itself on a loaded machine."""

import subprocess
import sys

import pytest
import yaml

from auv_bringup import verdict
from auv_bringup.launcher import ros_environment
from domains import domain_for


def write_scenario(tmp_path, name, runner=None, sections=None):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'runner': {'ros__parameters': {'name': name,
                                                                   **(runner or {})}},
                                    **{k: {'ros__parameters': v}
                                       for k, v in (sections or {}).items()}}))
    return path


def runner_command(scenario, out, domain):
    return [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out', str(out),
            '--domain-id', str(domain)]


def tracebacks(run_dir):
    """The log files of a run folder that hold a Python traceback."""
    return [str(p) for p in run_dir.rglob('*.log')
            if 'Traceback' in p.read_text(encoding='utf-8', errors='replace')]


@pytest.mark.parametrize('closed', ['stdout', 'stdout_and_stderr'])
def test_a_closed_console_ends_nothing(tmp_path, closed):
    """`python -m auv_bringup.run ... | head -1`: the pipe's reader goes after the first
    line; the run goes on as configured, its status in logs/runner.log, the bag whole."""
    name = f'console_{closed}'
    scenario = write_scenario(tmp_path, name, {'duration': 30.0, 'progress_period': 0.05})
    domain = domain_for(f'deploy-{name}')
    runner = subprocess.Popen(
        runner_command(scenario, tmp_path / 'out', domain),
        env=ros_environment(domain, log_dir=tmp_path / 'ros-log'), stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT if closed == 'stdout_and_stderr' else subprocess.DEVNULL)
    try:
        first = runner.stdout.readline()
        runner.stdout.close()   # what `head -1` does after its line
        code = runner.wait(240)
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait(30)
    assert first.startswith(f'{name}: ROS_DOMAIN_ID {domain}'.encode()), first
    assert code == 0
    run_dir = tmp_path / 'out' / name
    log = (run_dir / 'logs' / 'runner.log').read_text(encoding='utf-8').splitlines()
    assert log[0].startswith(f'{name}: ROS_DOMAIN_ID {domain}')
    assert any(line.startswith('console gone: a write failed: Broken pipe') for line in log), log
    assert log[-1] == f'{name}: duration: scenario time 30.0 s over', log
    assert not tracebacks(run_dir)
    bag = run_dir / 'bag'
    assert (bag / 'metadata.yaml').is_file()
    assert verdict.judge_bag(bag).line == 'complete'
    content = verdict.bag_content(bag)
    assert content.counts['/auv/odometry'] >= 301   # t_0 .. t_300, nothing cut


def test_a_plant_ending_by_itself_waits_for_its_end_readers(launcher, ros_node):
    """exit_at_end: the plant's process lives until `end_readers` readers of plant/status
    and /diagnostics have matched it and have its last status (a runner matched late, on
    a loaded machine, still learns how the run ended)."""
    import time

    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    from auv_common import interfaces as itf
    from auv_common.ros_io import qos_for
    status_topic = f'{itf.NAMESPACE}/{itf.PLANT_STATUS.name}'
    first, second, diagnostics = [], [], []

    def steps(into):
        return lambda m: into.append(dict(zip(m.name, m.position))['steps'])
    ros_node.create_subscription(JointState, status_topic, steps(first),
                                 qos_for(itf.PLANT_STATUS))
    ros_node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS.name, lambda m: None,
                                 qos_for(itf.DIAGNOSTICS))
    plant = launcher.start('auv_dynamics', 'plant', parameters={
        'mode': 'realtime', 'duration': 0.5, 'exit_at_end': True, 'end_readers': 2})

    def log():
        with open(plant.log_path, encoding='utf-8', errors='replace') as stream:
            return stream.read()
    assert ros_node.spin_until(lambda: 'stopped advancing' in log(), 60.0), log()
    # One reader of two: the plant holds on (3 s here; ACK_WAIT_AT_END at most).
    held = time.monotonic() + 3.0
    ros_node.spin_until(lambda: time.monotonic() > held, 5.0)
    assert plant.poll() is None, log()
    ros_node.create_subscription(JointState, status_topic, steps(second),
                                 qos_for(itf.PLANT_STATUS))
    ros_node.create_subscription(
        DiagnosticArray, itf.DIAGNOSTICS.name,
        lambda m: diagnostics.extend(s.name for s in m.status), qos_for(itf.DIAGNOSTICS))
    assert ros_node.spin_until(lambda: plant.poll() is not None, 30.0)
    ros_node.spin_until(lambda: second and 'auv_dynamics/plant' in diagnostics, 5.0)
    assert plant.poll() == 0, log()
    assert second and second[-1] == 5.0, second   # t_5 = 0.5 s: the final status
    assert first[-1] == 5.0, first
    assert 'auv_dynamics/plant' in diagnostics


def test_short_runs_are_complete_beside_busy_processes(tmp_path):
    """A run of 30 steps (0.2 s of stepping) whose plant ends by itself, with two busy
    processes on the machine's cores: each run says `duration`, exit 0, and its bag
    holds the whole run (not `node_died: node plant exited with code 0`, nor `no status
    from auv_dynamics/plant`: the plant's exit waits for the runner's reader)."""
    name = 'short_loaded'
    scenario = write_scenario(tmp_path, name, {'duration': 3.0})
    busy = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            for _ in range(2)]
    try:
        for run in range(3):
            domain = domain_for(f'deploy-{name}-{run}')
            out = tmp_path / f'out{run}'
            done = subprocess.run(runner_command(scenario, out, domain),
                                  env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
                                  stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True, timeout=240)
            lines = [line for line in done.stdout.splitlines() if line.startswith(f'{name}: ')]
            assert lines[-1] == f'{name}: duration: scenario time 3.0 s over', done.stdout
            assert done.returncode == 0
            assert verdict.judge_bag(out / name / 'bag').line == 'complete'
    finally:
        for process in busy:
            process.kill()
            process.wait()
