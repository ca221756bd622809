"""A recorded run cut before its scenario's end is `incomplete` (docs/faults.md, "The
verdict"): the end it was to reach (the duration, or the path's end when the scenario
stops there) against the bag's last instant, in numbers (auv_bringup.verdict
scenario_end, incompleteness); then real runs through the runner, cut part-way by
SIGTERM, by SIGKILL of the runner, by SIGKILL of every process (the bag reindexed),
judged by `python -m auv_bringup.verdict BAG`, and the same runs uncut: a 40 s run, and
one that stops at its path's end (SIGTERM and uncut)."""

import os
import re
import select
import signal
import subprocess
import sys
import time

import psutil
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from auv_bringup import verdict
from auv_bringup.launcher import ros_environment
from domains import domain_for

S = 1_000_000_000   # ns per s


def runner_section(**values):
    return {'/**/runner': {'ros__parameters': values}}


# --- scenario_end: the end the run was to reach ---

def test_the_end_is_the_scenarios_runner_section():
    assert verdict.scenario_end(runner_section(duration=60.0, stop_at_path_end=False)) \
        == (60.0, False)
    assert verdict.scenario_end({'runner': {'ros__parameters': {
        'duration': 350, 'stop_at_path_end': True}}}) == (350.0, True)
    # The flag as a YAML string (a launch argument's words).
    assert verdict.scenario_end(runner_section(duration='31.5', stop_at_path_end='true')) \
        == (31.5, True)


def test_the_plants_own_status_wins_over_the_scenario():
    scenario = runner_section(duration=350.0, stop_at_path_end=True)
    plant = {'steps': '600', 'duration': '60.0', 'stop_at_path_end': 'false'}
    assert verdict.scenario_end(scenario, plant) == (60.0, False)
    # A status without the keys (or with a duration that is no number): the scenario.
    assert verdict.scenario_end(scenario, {'steps': '600'}) == (350.0, True)
    assert verdict.scenario_end(scenario, {'duration': 'soon'}) == (350.0, True)


def test_no_end_known_is_no_end():
    assert verdict.scenario_end(None) is None
    assert verdict.scenario_end({'/**': {'ros__parameters': {'control_period': 0.1}}}) is None
    assert verdict.incompleteness(None, 3 * S, None) == ''


# --- incompleteness: the bag's last instant against that end ---

def test_a_run_cut_before_its_duration_is_incomplete():
    assert verdict.incompleteness((60.0, False), 24_600_000_000, None) \
        == 'the bag ends at t = 24.6 s of 60 s'
    # One instant short of the end is short.
    assert verdict.incompleteness((60.0, False), 59_900_000_000, None) \
        == 'the bag ends at t = 59.9 s of 60 s'
    assert verdict.incompleteness((31.0, False), 28 * S, None) \
        == 'the bag ends at t = 28.0 s of 31 s'


def test_a_run_that_reached_its_duration_is_complete():
    assert verdict.incompleteness((60.0, False), 60 * S, None) == ''
    # The plant stops at the first instant t >= duration - 1e-9 s: 10.05 s at 0.1 s
    # periods ends at t_101 = 10.1 s; 0.3 s is k = 3 with 3 * 100_000_000 ns exactly.
    assert verdict.incompleteness((10.05, False), 101 * 100_000_000, None) == ''
    assert verdict.incompleteness((0.3, False), 3 * 100_000_000, None) == ''
    assert verdict.incompleteness((0.3, False), 2 * 100_000_000, None) \
        == 'the bag ends at t = 0.2 s of 0.3 s'


def test_a_run_that_stops_at_the_path_end():
    end = (350.0, True)
    # The plant holds the instant the path completed: the bag ends there.
    assert verdict.incompleteness(end, 150_300_000_000, 150_300_000_000) == ''
    assert verdict.incompleteness(end, 151 * S, 150_300_000_000) == ''
    # Cut before the path completed (no path/complete in the bag).
    assert verdict.incompleteness(end, 100 * S, None) \
        == 'the bag ends at t = 100.0 s of 350 s, before the path end'
    # ... or with the path's completion stamped after the last odometry recorded.
    assert verdict.incompleteness(end, 150_200_000_000, 150_300_000_000) \
        == 'the bag ends at t = 150.2 s of 350 s, before the path end'
    # The duration reached first is the end too.
    assert verdict.incompleteness((120.0, True), 120 * S, None) == ''
    # No duration (0: unlimited), only the path end.
    assert verdict.incompleteness((0.0, True), 80 * S, None) \
        == 'the bag ends at t = 80.0 s, before the path end'
    assert verdict.incompleteness((0.0, True), 80 * S, 80 * S) == ''


def test_a_path_end_does_not_end_a_run_that_does_not_stop_there():
    # stop_at_path_end false: the scenario asked for its duration (loiter after the end).
    assert verdict.incompleteness((350.0, False), 200 * S, 150 * S) \
        == 'the bag ends at t = 200.0 s of 350 s'


def test_a_run_with_no_end_was_stopped_and_says_where():
    # duration 0 and stop_at_path_end false (ros2 launch ... end:=loiter): it ran until
    # a Ctrl-C, which is where its bag ends.
    assert verdict.incompleteness((0.0, False), 208_500_000_000, None) == (
        'the bag ends at t = 208.5 s: the run was stopped (it had no end: duration 0, '
        'stop_at_path_end false)')
    assert verdict.incompleteness((0.0, False), 5 * S, 3 * S) == (
        'the bag ends at t = 5.0 s: the run was stopped (it had no end: duration 0, '
        'stop_at_path_end false)')
    assert verdict.incompleteness((0.0, False), None, None) \
        == 'the bag holds no instant of the run (no odometry)'


def test_a_bag_without_odometry():
    assert verdict.incompleteness((60.0, False), None, None) \
        == 'the bag holds no instant of the run (no odometry)'
    assert verdict.incompleteness((0.0, True), None, None) \
        == 'the bag holds no instant of the run (no odometry)'


def test_incomplete_wins_over_degraded():
    both = verdict.Verdict('the bag ends at t = 24.6 s of 60 s', ['autopilot: 2 safe-state '
                                                                   'commands'])
    assert both.line == ('incomplete: the bag ends at t = 24.6 s of 60 s; degraded: '
                         'autopilot: 2 safe-state commands')
    assert both.exit_code == verdict.INCOMPLETE_EXIT == 4
    assert verdict.Verdict('', ['x']).exit_code == verdict.DEGRADED_EXIT == 3
    assert verdict.Verdict().line == 'complete' and verdict.Verdict().exit_code == 0


# --- real runs through the runner ---

DURATION = 40.0   # simulated s: ~3 s of lockstep stepping on this machine
CUT_AT = 10.0     # simulated s the progress shows when the run is cut
# The path-end scenario: a 40 m line from the start, its end reached at ~41 s (the run
# stops there, far before its 350 s).
PATH_END = {'runner': {'duration': 350.0, 'stop_at_path_end': True},
            '/**/path': {'path.waypoints': [0.0, 0.0, 5.0, 40.0, 0.0, 5.0],
                         'path.segment_types': ['line']},
            '/**/plant': {'initial.eta': [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]}}
ENDS = {'duration': ' of 40 s', 'path_end': ' of 350 s, before the path end'}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
PROGRESS = re.compile(rb't = +([0-9.]+) / ')
# The recorder's partial chunks written every 0.2 wall s (a few simulated s here): a
# recorder killed part-way leaves instants of the run on disk.
FLUSH_PERIOD = 0.2


def start_run(tmp_path, name, end='duration'):
    """The runner on a recorded run `name` (progress every 0.05 wall s) of DURATION s
    (`end` 'duration') or to the end of PATH_END's line ('path_end'), in a session of
    its own, on the test domain of 'verdict-<name>': (Popen, run folder)."""
    sections = {'runner': {'duration': DURATION, 'stop_at_path_end': False},
                **(PATH_END if end == 'path_end' else {})}
    sections['runner'] = {**sections['runner'], 'name': name, 'progress_period': 0.05}
    sections['recorder'] = {'flush_period': FLUSH_PERIOD}
    scenario = tmp_path / f'{name}.yaml'
    scenario.write_text(yaml.safe_dump({k: {'ros__parameters': v}
                                        for k, v in sections.items()}))
    domain = domain_for(f'verdict-{name}')
    runner = subprocess.Popen(
        [sys.executable, '-m', 'auv_bringup.run', str(scenario), '--out',
         str(tmp_path / 'out'), '--domain-id', str(domain)],
        env=ros_environment(domain, log_dir=tmp_path / 'ros-log'), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True)
    return runner, tmp_path / 'out' / name


def read_until_progress(runner, at, timeout=180.0):
    """The runner's output until a progress line shows t >= `at` s (a run that ends or
    says nothing for `timeout` wall s fails the test)."""
    seen = b''
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([runner.stdout], [], [], 1.0)
        if not ready:
            continue
        chunk = os.read(runner.stdout.fileno(), 65536)
        if not chunk:
            break
        seen += chunk
        steps = PROGRESS.findall(seen[-4096:])
        if steps and float(steps[-1]) >= at:
            return seen
    raise AssertionError(f'no progress to t = {at} s: {seen[-2000:]!r}')


def wait_for_flushed_odometry(bag, runner, least=20, timeout=60.0):
    """Until the chunks the recorder has written to disk hold more than `least`
    odometry messages (auv_bag.reindex.scan reads a file being written up to its last
    whole record)."""
    from auv_bag.reindex import scan
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and runner.poll() is None:
        for path in bag.glob('*.mcap'):
            found = scan(str(path))
            odometry = {i for i, c in found.channels.items() if c.topic == '/auv/odometry'}
            if sum(1 for m in found.messages if m.channel_id in odometry) > least:
                return
        time.sleep(0.05)
    raise AssertionError(f'{bag}: no {least} odometry messages written before the end')


def end_all(procs, timeout=60.0):
    """Until every process of `procs` has ended (the nodes end with their runner:
    PR_SET_PDEATHSIG); those left then are killed, and the test fails."""
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    for proc in alive:
        try:
            proc.kill()
        except psutil.Error:
            pass
    assert not alive, f'processes left running: {alive}'


def judge_cli(bag):
    done = subprocess.run([sys.executable, '-m', 'auv_bringup.verdict', str(bag)],
                          capture_output=True, text=True, timeout=120)
    return done.returncode, done.stdout.strip(), done.stderr


def last_odometry_s(bag):
    """The last odometry stamp (s) in the bag, read by rosbags (not the verdict's
    reader)."""
    with Reader(bag) as reader:
        odometry = [c for c in reader.connections if c.topic == '/auv/odometry']
        last = max(TYPESTORE.deserialize_cdr(data, c.msgtype).header.stamp.sec * S
                   + TYPESTORE.deserialize_cdr(data, c.msgtype).header.stamp.nanosec
                   for c, _t, data in reader.messages(connections=odometry))
    return last / S


def assert_incomplete(bag, end='duration', degraded=False):
    """The verdict CLI on `bag` says `incomplete: the bag ends at t = X s` of the end
    `end` asked for, exit 4, X the bag's last odometry (s, returned); `degraded`: it may
    say why it is degraded too (`; degraded: ...`)."""
    code, line, err = judge_cli(bag)
    found = re.fullmatch(r'incomplete: the bag ends at t = ([0-9.]+) s' + re.escape(ENDS[end])
                         + (r'(; degraded: .+)?' if degraded else ''), line)
    assert found, (line, err)
    assert code == verdict.INCOMPLETE_EXIT, (code, line, err)
    ended = float(found.group(1))
    assert 0.0 < ended < 35.0, line   # cut at CUT_AT: far before either end
    assert ended == pytest.approx(last_odometry_s(bag), abs=0.051), line
    return ended


@pytest.mark.parametrize('end', ['duration', 'path_end'])
def test_the_uncut_run_is_complete(tmp_path, end):
    runner, run_dir = start_run(tmp_path, f'uncut_{end}', end)
    try:
        out, _ = runner.communicate(timeout=240)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait(30)
    text = out.decode(errors='replace')
    assert runner.returncode == 0, text[-2000:]
    assert judge_cli(run_dir / 'bag')[:2] == (0, 'complete')
    content = verdict.bag_content(run_dir / 'bag')
    # The plant says on /diagnostics the end it ran to: what the verdict reads first (a
    # graph started by the launch file gets its duration from a launch argument).
    plant = content.statuses[verdict.PLANT]
    if end == 'duration':
        assert 'uncut_duration: duration: scenario time 40.0 s over' in text, text[-2000:]
        assert last_odometry_s(run_dir / 'bag') == pytest.approx(DURATION)
        assert (plant['duration'], plant['stop_at_path_end']) == ('40.0', 'false')
    else:
        ended = re.search(r'uncut_path_end: complete: path complete at t = ([0-9.]+) s', text)
        assert ended, text[-2000:]
        # The bag ends at the instant the path completed, well before the 350 s.
        assert last_odometry_s(run_dir / 'bag') == pytest.approx(float(ended.group(1)))
        assert content.completion_ns == content.run_end_ns < 100 * S
        assert (plant['duration'], plant['stop_at_path_end']) == ('350.0', 'true')


@pytest.mark.parametrize('end', ['duration', 'path_end'])
def test_a_run_interrupted_by_sigterm_is_incomplete(tmp_path, end):
    """The runner says `interrupted` (exit 1) and closes the bag; the verdict on that
    bag says how far it got, and of which end."""
    runner, run_dir = start_run(tmp_path, f'sigterm_{end}', end)
    nodes = []
    try:
        seen = read_until_progress(runner, CUT_AT)
        nodes = psutil.Process(runner.pid).children(recursive=True)
        runner.send_signal(signal.SIGTERM)
        out, _ = runner.communicate(timeout=180)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait(30)
        end_all(nodes)
    text = (seen + out).decode(errors='replace')
    assert runner.returncode == 1, text[-2000:]
    assert f'sigterm_{end}: interrupted: stopped by SIGTERM' in text, text[-2000:]
    assert (run_dir / 'bag' / 'metadata.yaml').is_file()
    assert assert_incomplete(run_dir / 'bag', end) >= CUT_AT - 1.0


@pytest.mark.parametrize('victims', ['runner', 'everything'])
def test_a_run_killed_is_incomplete(tmp_path, victims):
    """SIGKILL of the runner's process group: its nodes end with it (their death
    signal) and the recorder closes the bag. SIGKILL of every process as well (a machine
    that lost power): the bag is left without metadata.yaml and reindexed as
    docs/recording.md says (`python -m auv_bag.reindex BAG`). Either way the verdict is
    incomplete."""
    runner, run_dir = start_run(tmp_path, f'kill_{victims}')
    nodes = []
    try:
        read_until_progress(runner, CUT_AT)
        if victims == 'everything':
            wait_for_flushed_odometry(run_dir / 'bag', runner)
        nodes = psutil.Process(runner.pid).children(recursive=True)
        os.killpg(runner.pid, signal.SIGKILL)
        if victims == 'everything':
            for proc in nodes:
                try:
                    proc.kill()
                except psutil.Error:
                    pass
        runner.wait(30)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait(30)
        end_all(nodes)
    bag = run_dir / 'bag'
    assert nodes, 'no node process under the runner'
    if victims == 'everything':
        assert not (bag / 'metadata.yaml').exists()
        code, line, err = judge_cli(bag)   # the bag as it was left: cut, and no summary
        assert code == verdict.INCOMPLETE_EXIT, (code, line, err)
        assert line.startswith('incomplete: the bag ends at t = ') and 'no metadata.yaml' in line
        done = subprocess.run([sys.executable, '-m', 'auv_bag.reindex', str(bag)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
    else:
        assert (bag / 'metadata.yaml').is_file()
    # Every process killed at once: the bag may lack a node's status (the nodes send
    # theirs every health_period, 1 wall s, and as they stop), a degraded reason too.
    assert_incomplete(bag, degraded=victims == 'everything')
