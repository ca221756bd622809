"""The runner meets a deployment's faults: a console that is gone (stdout or stderr a
pipe closed early), a recorder that cannot write its bag (a file-size limit, an
immutable folder), a short run whose plant ends by itself on a loaded machine."""

import contextlib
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


def test_a_closed_stderr_ends_nothing(tmp_path):
    """stderr a pipe whose reader is gone from the start (`2>&1 | ...` cut, a log
    collector that died): the run goes on and says its status on stdout as usual."""
    name = 'console_stderr'
    scenario = write_scenario(tmp_path, name, {'duration': 5.0})
    domain = domain_for(f'deploy-{name}')
    runner = subprocess.Popen(
        runner_command(scenario, tmp_path / 'out', domain),
        env=ros_environment(domain, log_dir=tmp_path / 'ros-log'), stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    runner.stderr.close()
    try:
        out, _ = runner.communicate(timeout=240)
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait(30)
    lines = [line for line in out.splitlines() if line.startswith(f'{name}: ')]
    assert lines[-1] == f'{name}: duration: scenario time 5.0 s over', out
    assert runner.returncode == 0
    run_dir = tmp_path / 'out' / name
    assert not tracebacks(run_dir)
    assert verdict.judge_bag(run_dir / 'bag').line == 'complete'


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


def limited_launch_file(tmp_path, prefix):
    """The project's launch file with the recorder started under `prefix` (a command
    that makes the fault as root meets it: `prlimit --fsize=N`)."""
    from auv_bringup.launch_xml import launch_file_path
    text = open(launch_file_path(), encoding='utf-8').read()
    marked = 'launch-prefix="$(var recorder_prefix)"'
    assert marked in text
    path = tmp_path / 'limited.launch.xml'
    path.write_text(text.replace(marked, f'launch-prefix="{prefix}"'))
    return path


def test_a_recorder_under_a_file_size_limit(tmp_path):
    """The recorder's bag meets RLIMIT_FSIZE (EFBIG; what a full disk gives as ENOSPC):
    one ERROR line naming it, no traceback, the recorder ends (WRITE_FAILED_EXIT); the
    runner's status names the error and the command that repairs the bag elsewhere, and
    writes nothing into the bag's folder; that command recovers what was flushed."""
    from auv_bag import reindex
    from auv_bag.recorder_node import WRITE_FAILED_EXIT
    name = 'fsize'
    # Small chunks: many are on disk when the limit is met (a lockstep run at x30 fills
    # a flush_period's chunk with seconds of its time).
    scenario = write_scenario(tmp_path, name, {'duration': 30.0},
                              {'recorder': {'chunk_size': 8192}})
    domain = domain_for(f'deploy-{name}')
    limit = 150_000
    done = subprocess.run(
        runner_command(scenario, tmp_path / 'out', domain)
        + ['--launch-file', str(limited_launch_file(tmp_path, f'prlimit --fsize={limit}'))],
        env=ros_environment(domain, log_dir=tmp_path / 'ros-log'), stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=240)
    run_dir = tmp_path / 'out' / name
    bag = run_dir / 'bag'
    status = [line for line in done.stdout.splitlines() if line.startswith(f'{name}: ')][-1]
    assert status.startswith(
        f'{name}: node_died: node recorder exited with code {WRITE_FAILED_EXIT}'), status
    assert 'the bag could not be written (a write failed: File too large (errno 27))' \
        in status, status
    assert f'python -m auv_bag.reindex {bag} --out NEW_FOLDER' in status, status
    assert done.returncode == 1
    assert not tracebacks(run_dir), tracebacks(run_dir)
    recorder_log = (run_dir / 'logs' / 'recorder.log').read_text(encoding='utf-8')
    errors = [line for line in recorder_log.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and 'bag not written: ' in errors[0], errors
    assert 'FATAL' not in recorder_log
    # Nothing was written there after the fault: the one file, at the limit.
    assert sorted(p.name for p in bag.iterdir()) == ['bag_0.mcap']
    assert (bag / 'bag_0.mcap').stat().st_size == limit
    repaired = tmp_path / 'elsewhere'
    assert reindex.main([str(bag), '--out', str(repaired)]) == 0
    assert sorted(p.name for p in bag.iterdir()) == ['bag_0.mcap']   # still untouched
    content = verdict.bag_content(repaired)
    assert content.counts['/auv/odometry'] >= 10
    assert verdict.judge_bag(repaired).incomplete   # it ends before the scenario's end


def immutable(path, on=True):
    """chattr +i (or -i) on `path`: a folder root cannot write into (EPERM), whose
    files already open for writing stay writable."""
    subprocess.run(['chattr', '+i' if on else '-i', str(path)], check=True)


def test_an_immutable_run_folder_is_refused_in_one_line(tmp_path):
    run_dir = tmp_path / 'out' / 'frozen'
    run_dir.mkdir(parents=True)
    scenario = write_scenario(tmp_path, 'frozen', {'duration': 3.0})
    domain = domain_for('deploy-frozen')
    immutable(run_dir)
    try:
        done = subprocess.run(runner_command(scenario, tmp_path / 'out', domain),
                              env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=120)
    finally:
        immutable(run_dir, on=False)
    assert done.stdout.splitlines() == [
        f'frozen: refused: lock file {run_dir}/run.lock: cannot be opened: Operation not '
        f'permitted'], done.stdout
    assert done.returncode == 2
    assert list(run_dir.iterdir()) == []


def test_a_bag_folder_made_immutable_while_recording(tmp_path):
    """The bag's folder made immutable mid-run: the MCAP (open) is finished, its
    metadata.yaml cannot be created: one ERROR line, the recorder exits
    WRITE_FAILED_EXIT, the runner names it and the command that repairs the bag into
    another folder (it tries nothing there), no traceback; the MCAP holds the whole run."""
    import time

    from auv_bag import reindex
    name = 'frozen_bag'
    scenario = write_scenario(tmp_path, name, {'duration': 200.0, 'stop_at_path_end': False})
    domain = domain_for(f'deploy-{name}')
    run_dir = tmp_path / 'out' / name
    bag = run_dir / 'bag'
    runner = subprocess.Popen(runner_command(scenario, tmp_path / 'out', domain),
                              env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    frozen = False
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and runner.poll() is None and not (
                (bag / 'bag_0.mcap').is_file() and (bag / 'bag_0.mcap').stat().st_size > 0):
            time.sleep(0.05)
        immutable(bag)
        frozen = True
        out, _ = runner.communicate(timeout=240)
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait(30)
        if frozen:
            immutable(bag, on=False)
    status = [line for line in out.splitlines() if line.startswith(f'{name}: ')][-1]
    assert status.startswith(f'{name}: degraded: scenario time 200.0 s over; the bag could '
                             f'not be written (metadata.yaml cannot be written: Operation '
                             f'not permitted (errno 1))'), status
    assert f'python -m auv_bag.reindex {bag} --out NEW_FOLDER' in status
    assert runner.returncode == verdict.DEGRADED_EXIT
    assert not tracebacks(run_dir), tracebacks(run_dir)
    assert sorted(p.name for p in bag.iterdir()) == ['bag_0.mcap']
    repaired = tmp_path / 'elsewhere'
    assert reindex.main([str(bag), '--out', str(repaired)]) == 0
    found = verdict.judge_bag(repaired)
    assert found.line == 'complete', found.line   # every instant of the 200 s


@contextlib.contextmanager
def tmpfs(mount, size):
    """A tmpfs of `size` (mount's -o size=) mounted at `mount` (a disk that fills; root in
    a container that may mount, as CI's does: a machine where it may not fails the test,
    naming why), unmounted after."""
    mount.mkdir()
    made = subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={size}', 'tmpfs', str(mount)],
                          capture_output=True, text=True)
    assert made.returncode == 0, f'cannot mount a tmpfs here: {made.stderr.strip()}'
    try:
        yield mount
    finally:
        subprocess.run(['umount', str(mount)], check=True)


@pytest.fixture
def small_disk(tmp_path):
    """A 2 MB tmpfs for the test."""
    with tmpfs(tmp_path / 'disk', '2m') as mount:
        yield mount


def test_a_disk_full_before_the_graph_starts(tmp_path):
    """Room for the run's scenario.yaml and little more: the nodes' files cannot be
    written; status `startup` naming it, exit 1, no traceback, nothing left running."""
    from auv_bringup.scenario import load_scenario
    name = 'no_room'
    scenario = write_scenario(tmp_path, name, {'duration': 3.0})
    resolved = tmp_path / 'resolved.yaml'
    load_scenario(str(scenario)).write(str(resolved))
    page = 4096   # tmpfs gives whole pages: run.lock, scenario.yaml, one more
    size = (1 + -(-resolved.stat().st_size // page) + 1) * page
    domain = domain_for(f'deploy-{name}')
    with tmpfs(tmp_path / 'disk', str(size)) as disk:
        done = subprocess.run(runner_command(scenario, disk, domain),
                              env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=240)
    assert 'Traceback' not in done.stdout, done.stdout
    status = [line for line in done.stdout.splitlines() if line.startswith(f'{name}: ')][-1]
    assert status == (f'{name}: startup: the graph could not be started: No space left on '
                      f'device'), done.stdout
    assert done.returncode == 1


def test_a_run_whose_disk_fills(tmp_path):
    """A run into a 400 kB disk: the bag fills it (ENOSPC). One ERROR line of the
    recorder, no traceback in any log, the runner's status names the error and the
    command that repairs the bag into another folder; the bag as the fault left it."""
    name = 'full'
    scenario = write_scenario(tmp_path, name, {'duration': 30.0},
                              {'recorder': {'chunk_size': 8192}})
    domain = domain_for(f'deploy-{name}')
    with tmpfs(tmp_path / 'disk', '400k') as disk:
        done = subprocess.run(runner_command(scenario, disk, domain),
                              env=ros_environment(domain, log_dir=tmp_path / 'ros-log'),
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=240)
        run_dir = disk / name
        bag = run_dir / 'bag'
        status = [line for line in done.stdout.splitlines()
                  if line.startswith(f'{name}: ')][-1]
        assert 'No space left on device (errno 28)' in status, status
        assert f'python -m auv_bag.reindex {bag} --out NEW_FOLDER' in status, status
        assert done.returncode in (1, verdict.DEGRADED_EXIT), done.stdout[-2000:]
        assert not tracebacks(run_dir), tracebacks(run_dir)
        log = (run_dir / 'logs' / 'recorder.log').read_text(encoding='utf-8')
        errors = [line for line in log.splitlines() if '[ERROR]' in line]
        assert len(errors) == 1 and 'bag not written: ' in errors[0], errors
        assert sorted(p.name for p in bag.iterdir()) == ['bag_0.mcap']
        repaired = tmp_path / 'elsewhere'
        from auv_bag import reindex
        assert reindex.main([str(bag), '--out', str(repaired)]) == 0
    assert verdict.bag_content(repaired).counts['/auv/odometry'] >= 10


def test_a_killed_recorders_bag_on_a_full_disk_is_not_rewritten_there(small_disk, tmp_path):
    """A recorder killed on a full disk: the runner does not reindex the bag in place
    (the rewrite needs the bag's size again), it names the command that repairs it
    elsewhere; a rewrite in place that fails removes its partial file."""
    import os

    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from auv_bag import reindex
    from auv_bag.bag_schema import QosProfile
    from auv_bag.bag_writer import BagWriter
    from auv_bringup.run import repair_bag
    bag_dir = small_disk / 'bag'
    writer = BagWriter(str(bag_dir), chunk_size=4096, compression='none')
    channel = writer.add_topic('/auv/note', 'std_msgs/msg/String', [QosProfile(depth=10)])
    for k in range(400):   # 400 kB of messages that do not compress, never closed
        writer.write(channel, serialize_message(String(data=os.urandom(500).hex())),
                     k * 1000)
    writer.flush()
    writer.abandon()   # what a SIGKILL leaves: no summary, no metadata.yaml
    size = (bag_dir / 'bag_0.mcap').stat().st_size
    filler = small_disk / 'filler'
    with open(filler, 'wb') as stream:   # the disk fills, but for 100 kB
        stream.write(b'\0' * (os.statvfs(small_disk).f_bavail * 4096 - 100_000))
    note = repair_bag(str(bag_dir), -9)
    assert note.startswith('the bag was not reindexed in place ('), note
    assert note.endswith(f'python -m auv_bag.reindex {bag_dir} --out NEW_FOLDER'), note
    assert sorted(p.name for p in bag_dir.iterdir()) == ['bag_0.mcap']
    # By hand, in place all the same: ENOSPC, one line, nothing left behind.
    assert reindex.main([str(bag_dir)]) == 1
    assert sorted(p.name for p in bag_dir.iterdir()) == ['bag_0.mcap']
    assert (bag_dir / 'bag_0.mcap').stat().st_size == size
    # Into another folder (another disk): every message.
    metadata, rewritten, _ = reindex.reindex(str(bag_dir), str(tmp_path / 'elsewhere'))
    assert rewritten and metadata['message_count'] == 400
