"""One run, one graph; no orphans (docs/faults.md): a run refuses a domain or an output
folder that is not its own and touches nothing of the run that holds it; a second
publisher of a single-publisher topic fails the run and is flagged by a node started by
hand; --domain-id auto skips domains in use; the nodes end with the runner however it
dies, and its bag is finalized."""

import os
import signal
import subprocess
import sys
import time

import psutil
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from auv_bringup import isolation
from auv_bringup.launcher import Launcher, ros_environment
from auv_common.single_publisher import graph_topic_names
from conftest import probe_node
from domains import domain_block, domain_for
from test_launched_graph import without_repeated_start
from test_runner_faults import assert_bag_readable, children_of, start_runner, wait_for_steps

TESTS = os.path.dirname(os.path.abspath(__file__))
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# runner.discovery_time of the runs that must see a participant: two of Fast DDS's 3 s
# announcement periods, so that a first exchange lost on a loaded machine is made up.
DISCOVERY = {'discovery_time': 6.0}


def short_scenario(tmp_path, name, duration=3.0, file_name=None, **runner):
    path = tmp_path / (file_name or f'{name}.yaml')
    path.write_text(yaml.safe_dump({'runner': {'ros__parameters': {
        'name': name, 'duration': duration, 'record': False, **runner}}}))
    return path


def run_cli(args, domain, tmp_path, timeout=120):
    """`python -m auv_bringup.run ARGS` to its end: (exit code, stdout + stderr)."""
    env = ros_environment(domain, log_dir=tmp_path / 'ros-log')
    done = subprocess.run([sys.executable, '-m', 'auv_bringup.run', *map(str, args)], env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          stdin=subprocess.DEVNULL, text=True, timeout=timeout)
    return done.returncode, done.stdout


def start_stray(launcher, topic, node='stray_publisher'):
    return launcher.start_command(node, [sys.executable, os.path.join(TESTS, 'second_publisher.py'),
                                         topic, '--node', node])


def stop_runner(runner, sig=signal.SIGINT, timeout=60):
    runner.send_signal(sig)
    try:
        out, _ = runner.communicate(timeout=timeout)
    finally:
        if runner.poll() is None:
            runner.kill()
    return out


def odometry_stamps(bag):
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic == '/auv/odometry']
        return [TYPESTORE.deserialize_cdr(raw, 'nav_msgs/msg/Odometry').header.stamp
                for _, _, raw in reader.messages(connections=connections)]


def assert_one_run_in(bag):
    """Every odometry of the bag is the graph's: stamps strictly increasing, one per step
    (but the copies of t_0 the plant re-publishes until its first command, on a busy
    machine: plant.startup_republish_period)."""
    stamps = without_repeated_start([s.sec * 1_000_000_000 + s.nanosec
                                     for s in odometry_stamps(bag)])
    assert len(stamps) > 20
    assert all(b > a for a, b in zip(stamps, stamps[1:])), 'odometry of two graphs'


def wait_gone(procs, timeout=30.0):
    """Poll until none of the psutil processes `procs` runs (bounded): those left."""
    deadline = time.monotonic() + timeout
    while children_of(procs) and time.monotonic() < deadline:
        time.sleep(0.1)
    return children_of(procs)


def test_a_second_run_on_the_domain_or_into_the_folder_is_refused(tmp_path):
    domain = domain_for('isolation-first')
    first, bag = start_runner(tmp_path, 'first', domain=domain)
    try:
        wait_for_steps(bag, first)
        # On the same domain, into another folder: refused, naming what it found.
        code, out = run_cli([short_scenario(tmp_path, 'second', **DISCOVERY), '--out',
                             tmp_path / 'other', '--domain-id', domain], domain, tmp_path)
        assert code == 2, out
        lines = out.strip().splitlines()
        assert len(lines) == 1, out
        assert f'second: refused: ROS_DOMAIN_ID {domain} is in use: ' in out
        plant = out.split('/auv/plant publishes ')[1].split(';')[0].split(' (')[0]
        assert plant.split(', ') == ['/auv/actuator_state', '/auv/odometry',
                                     '/auv/plant/status', '/auv/truth/current',
                                     '/auv/truth/state', '/auv/water_velocity', '/clock'], out
        assert '/auv/path publishes /auv/path, /auv/path/complete, /auv/path/errors, ' \
               '/auv/target;' in out, out
        assert not (tmp_path / 'other' / 'second' / 'bag').exists()
        # Into the same folder (the same run name), on another domain: refused.
        other = domain_for('isolation-other-domain')
        code, out = run_cli([short_scenario(tmp_path, 'first', file_name='again.yaml'),
                             '--out', tmp_path / 'out',
                             '--domain-id', other], other, tmp_path)
        assert code == 2, out
        assert out.strip().splitlines() == [
            f'first: refused: output folder {tmp_path / "out" / "first"} is in use by another '
            f'run (pid {first.pid}, folder {tmp_path / "out" / "first"}): choose another '
            '--out or --name, or wait for it to end'], out
        assert first.poll() is None  # the first run goes on
        children = psutil.Process(first.pid).children(recursive=True)
    finally:
        out = stop_runner(first)
    assert first.returncode == 1 and 'first: interrupted: stopped by SIGINT' in out, out[-2000:]
    assert 'second_publisher' not in out
    assert not children_of(children)
    assert (bag / 'metadata.yaml').exists()
    assert_bag_readable(bag)
    assert_one_run_in(bag)


def test_a_stale_clock_publisher_is_refused_before_anything_starts(tmp_path, launcher,
                                                                   ros_node, domain_id):
    start_stray(launcher, '/clock', node='stale_clock')
    assert ros_node.spin_until(lambda: ros_node.count_publishers('/clock') == 1, 60.0)
    code, out = run_cli([short_scenario(tmp_path, 'stale', **DISCOVERY), '--out',
                         tmp_path / 'out', '--domain-id', domain_id], domain_id, tmp_path)
    assert code == 2, out
    assert out.strip().splitlines() == [
        f'stale: refused: ROS_DOMAIN_ID {domain_id} is in use: /auv/stale_clock publishes '
        '/clock (another graph or a process left running; pass another --domain-id, or '
        '--domain-id auto)'], out
    run_dir = tmp_path / 'out' / 'stale'
    assert not (run_dir / 'logs').exists() and not (run_dir / 'bag').exists()


def test_a_second_publisher_during_a_run_fails_it(tmp_path):
    domain = domain_for('isolation-intruder')
    runner, bag = start_runner(tmp_path, 'intruded', domain=domain)
    env = ros_environment(domain, log_dir=tmp_path / 'ros-log')
    with Launcher(env, tmp_path / 'stray-logs') as strays:
        try:
            wait_for_steps(bag, runner)
            children = psutil.Process(runner.pid).children(recursive=True)
            start_stray(strays, 'odometry', node='intruder')
            out, _ = runner.communicate(timeout=60)
        finally:
            if runner.poll() is None:
                runner.kill()
    assert runner.returncode == 1, out[-2000:]
    assert ('intruded: second_publisher: topic /auv/odometry has 2 publishers, must have '
            'one: /auv/intruder, /auv/plant (another graph or process on ROS_DOMAIN_ID '
            f'{domain})') in out, out[-2000:]
    assert not children_of(children)
    assert_bag_readable(bag)


def test_a_node_started_by_hand_flags_a_second_publisher_of_its_input(launcher, ros_node,
                                                                      tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from auv_common import interfaces
    from auv_common.ros_io import qos_for
    statuses = []
    ros_node.create_subscription(
        DiagnosticArray, '/diagnostics', lambda m: statuses.extend(m.status),
        qos_for(interfaces.DIAGNOSTICS))
    path = launcher.start('auv_path', 'path', parameters={'health_period': 0.3})
    assert ros_node.spin_until(lambda: ros_node.count_subscribers('/auv/odometry') == 1, 60.0)
    assert ros_node.spin_until(lambda: any(s.name == 'auv_path/path' for s in statuses), 60.0)
    start_stray(launcher, 'odometry', node='driver_a')
    start_stray(launcher, 'odometry', node='driver_b')

    def flagged():
        return [s for s in statuses if s.name == '/auv/path: single publishers']
    # Discovery may give a publisher before its node's name: the watch flags it as
    # 'unknown node' at once, then again with the name.
    assert ros_node.spin_until(lambda: any(
        s.level == DiagnosticStatus.ERROR and '/auv/driver_a, /auv/driver_b' in s.message
        for s in flagged()), 60.0), [s.message for s in flagged()]
    # While only one of them has been seen, it is not flagged: one publisher is right.
    assert all('2 publishers' in s.message for s in flagged()), [s.message for s in flagged()]
    message = flagged()[-1].message
    assert message == ('topic /auv/odometry has 2 publishers, must have one: /auv/driver_a, '
                       '/auv/driver_b'), message
    assert path.poll() is None  # flagged, not stopped
    launcher.stop(path)
    log = open(path.log_path, encoding='utf-8').read()
    assert f'second publisher: {message}' in log and 'ERROR' in log, log[-2000:]


def test_domain_auto_takes_the_first_domain_not_in_use(tmp_path):
    from auv_bringup.run import run_scenario
    from auv_bringup.scenario import load_scenario
    base = domain_block('isolation-auto', 3)
    # base: a node is there; base + 1: another run holds it (its nodes not up yet).
    env = ros_environment(base, log_dir=tmp_path / 'ros-log')
    with Launcher(env, tmp_path / 'logs') as strays, \
            probe_node(base, tmp_path / 'ros-log') as probe:
        start_stray(strays, 'odometry', node='someone_else')
        assert probe.spin_until(lambda: probe.count_publishers('/auv/odometry') == 1, 60.0)
        held, _ = isolation.claim_domain(base + 1, 'a test')
        try:
            result = run_scenario(load_scenario(str(short_scenario(
                tmp_path, 'auto', 2.0, **DISCOVERY))), tmp_path / 'out', 'auto',
                progress=False, domain_range=(base, 3))
        finally:
            held.release()
    assert result.status == 'duration', result.message
    assert result.domain_id == base + 2
    # The domain is free again once the run is over.
    lock, _ = isolation.claim_domain(base + 2, 'a test')
    assert lock is not None
    lock.release()


def test_domain_auto_refused_names_what_holds_each_domain(tmp_path):
    from auv_bringup.run import run_scenario
    from auv_bringup.scenario import load_scenario
    base = domain_block('isolation-auto-none', 2)
    held = [isolation.claim_domain(base + i, f'held-{i}')[0] for i in range(2)]
    try:
        assert all(held)
        result = run_scenario(load_scenario(str(short_scenario(
            tmp_path, 'none', 2.0, **DISCOVERY))), tmp_path / 'out', 'auto',
            progress=False, domain_range=(base, 2))
    finally:
        for lock in held:
            lock.release()
    pid = os.getpid()
    assert result.status == 'refused'
    assert result.message == (
        f'--domain-id auto: no free ROS_DOMAIN_ID in {base}..{base + 1} (2 in use: '
        f'{base} held by another run (pid {pid}, folder held-0); '
        f'{base + 1} held by another run (pid {pid}, folder held-1))')


def test_a_second_publisher_not_yet_named_is_waited_for():
    from auv_common.single_publisher import UNKNOWN_NODE, describe, names_unknown
    assert names_unknown({'/auv/odometry': [UNKNOWN_NODE, '/auv/plant']})
    assert not names_unknown({'/auv/odometry': ['/auv/intruder', '/auv/plant']})
    assert describe({'/auv/odometry': ['/auv/intruder', '/auv/plant']}) == \
        'topic /auv/odometry has 2 publishers, must have one: /auv/intruder, /auv/plant'


def test_domain_ids_out_of_range_are_refused_in_one_line(tmp_path):
    for text, why in (('-1', 'ROS_DOMAIN_ID must be in 0..232 on Linux, got -1'),
                      ('300', 'ROS_DOMAIN_ID must be in 0..232 on Linux, got 300'),
                      ('two', "expected an integer in 0..232 or auto, got 'two'")):
        code, out = run_cli([short_scenario(tmp_path, 'bad'), '--out', tmp_path / 'out',
                             '--domain-id', text], 1, tmp_path)
        assert (code, out) == (2, f'error: --domain-id: {why}\n')
    assert not (tmp_path / 'out').exists()


def test_a_discovery_time_of_zero_is_refused(tmp_path):
    from auv_bringup.scenario import load_scenario
    from auv_common.params import ConfigError
    path = short_scenario(tmp_path, 'nodiscovery', discovery_time=0.0)
    try:
        load_scenario(str(path))
    except ConfigError as error:
        assert str(error) == f'{path}: runner.discovery_time: must be > 0, got 0.0'
    else:
        raise AssertionError('discovery_time 0 accepted')


def test_make_run_refuses_an_output_folder_in_use(tmp_path):
    out = tmp_path / 'latest'
    held = isolation.claim_folder(str(out))
    (out / 'report.md').write_text('the first run\'s report')
    try:
        done = subprocess.run([sys.executable, '-m', 'auv_bringup.paper_run', '--out', str(out)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              timeout=60)
    finally:
        held.release()
    assert done.returncode == 2, done.stdout
    assert done.stdout == (f'error: output folder {out} is in use by another run (pid '
                           f'{os.getpid()}, folder {out}): choose another --out or --name, or '
                           'wait for it to end\n')
    assert sorted(os.listdir(out)) == ['report.md', 'run.lock']


def run_and_kill(tmp_path, name, sig):
    """A run sent `sig` once it steps: (runner, its output, its psutil children (the
    nodes), bag folder)."""
    runner, bag = start_runner(tmp_path, name)
    try:
        wait_for_steps(bag, runner)
        children = psutil.Process(runner.pid).children(recursive=True)
        assert len(children) >= 5  # recorder, autopilot, guidance, path, plant
        runner.send_signal(sig)
        out, _ = runner.communicate(timeout=60)
    finally:
        if runner.poll() is None:
            runner.kill()
    return runner, out, children, bag


def test_sigkill_of_the_runner_leaves_no_node_and_a_finished_bag(tmp_path):
    runner, _, children, bag = run_and_kill(tmp_path, 'killed', signal.SIGKILL)
    assert runner.returncode == -signal.SIGKILL
    assert not wait_gone(children), 'node processes left running'
    # The recorder got SIGTERM from the kernel and closed its bag itself.
    assert (bag / 'metadata.yaml').exists()
    assert_bag_readable(bag)
    lock, _ = isolation.claim_domain(domain_for('runner-killed'), 'a test')
    assert lock is not None  # the kernel released the dead runner's locks
    lock.release()


def test_sighup_stops_the_run_like_sigterm(tmp_path):
    runner, out, children, bag = run_and_kill(tmp_path, 'hangup', signal.SIGHUP)
    assert runner.returncode == 1
    assert 'hangup: interrupted: stopped by SIGHUP' in out, out[-2000:]
    assert not wait_gone(children), 'node processes left running'
    assert (bag / 'metadata.yaml').exists()
    assert_bag_readable(bag)


def test_every_single_publisher_topic_is_checked():
    names = graph_topic_names('/auv')
    for topic in ('/clock', '/auv/odometry', '/auv/water_velocity', '/auv/wrench_cmd',
                  '/auv/actuator_cmd', '/auv/path', '/auv/target', '/auv/guidance/reference'):
        assert topic in names
    assert '/diagnostics' not in names and '/parameter_events' not in names


class PtyRunner:
    """The runner on the slave of a pseudo-terminal (its controlling terminal, as in a
    terminal window); the test holds the master and keeps it drained."""

    def __init__(self, tmp_path, name):
        import pty
        import threading
        domain = domain_for(f'runner-{name}')
        scenario = tmp_path / f'{name}.yaml'
        scenario.write_text(yaml.safe_dump({'runner': {'ros__parameters': {
            # Outlasts the test (~100 s wall at x30): the test closes the terminal.
            'name': name, 'duration': 3000.0, 'stop_at_path_end': False}}}))
        env = ros_environment(domain, log_dir=tmp_path / 'ros-log')
        self.stderr = tmp_path / 'runner.err'
        err = os.open(self.stderr, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        argv = [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out',
                str(tmp_path / 'out'), '--domain-id', str(domain)]
        self.pid, self.master = pty.fork()
        if self.pid == 0:  # the child: stderr to the file, then the runner
            os.dup2(err, 2)
            os.execve(sys.executable, argv, env)
        os.close(err)
        self.code = None
        self.output = b''
        self._reading = True
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()
        self.bag = tmp_path / 'out' / name / 'bag'

    def _drain(self):
        import select
        while self._reading:
            if select.select([self.master], [], [], 0.1)[0]:
                try:
                    self.output += os.read(self.master, 4096)
                except OSError:
                    return

    def poll(self):
        if self.code is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.code = os.waitstatus_to_exitcode(status)
        return self.code

    def close_terminal(self):
        """What closing the terminal window does: the master side goes away (the
        kernel sends SIGHUP to the runner, its writes to the terminal fail)."""
        self._reading = False
        self._reader.join()
        os.close(self.master)

    def wait(self, timeout=60.0):
        deadline = time.monotonic() + timeout
        while self.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        if self.poll() is None:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
            raise AssertionError('the runner did not end after its terminal closed')
        return self.code


def test_closing_the_runners_terminal_stops_the_run(tmp_path):
    runner = PtyRunner(tmp_path, 'terminal')
    try:
        wait_for_steps(runner.bag, runner)
        children = psutil.Process(runner.pid).children(recursive=True)
        assert len(children) >= 5
        assert b'terminal: t =' in runner.output  # it printed its progress there
    finally:
        runner.close_terminal()
        code = runner.wait()
    assert code == 1  # interrupted
    assert 'Traceback' not in runner.stderr.read_text(), runner.stderr.read_text()
    assert not wait_gone(children), 'node processes left running'
    assert (runner.bag / 'metadata.yaml').exists()
    assert_bag_readable(runner.bag)
