"""A truncated or garbage bag given to replay or compare: a clear message, no
traceback, and what is readable is still used (docs/faults.md)."""

import shutil
import subprocess
import sys

import pytest
from nav_msgs.msg import Odometry

from auv_bag.reindex import scan
from auv_bag.playback import BagReader
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from replay_gate import open_gate
from test_compare_bags import N, synthetic_run, write_bag


@pytest.fixture(scope='module')
def damaged(tmp_path_factory):
    """{'good', 'cut', 'garbage'}: bag folders (the cut one: its .mcap halved; the
    garbage one: its .mcap replaced by bytes that are not MCAP)."""
    root = tmp_path_factory.mktemp('damaged')
    good = write_bag(root / 'good' / 'bag', synthetic_run(1.0, 'good'))
    bags = {'good': good}
    for kind in ('cut', 'garbage'):
        bag = root / kind / 'bag'
        shutil.copytree(good, bag)
        mcap = next(bag.glob('*.mcap'))
        data = mcap.read_bytes()
        mcap.write_bytes(data[:len(data) // 2] if kind == 'cut'
                         else bytes((i * 37 + 11) % 256 for i in range(len(data) // 4)))
        bags[kind] = bag
    return bags


def run_cli(module, *args, env=None):
    return subprocess.run([sys.executable, '-m', module, *map(str, args)],
                          capture_output=True, text=True, timeout=120, env=env)


def test_reader_plays_what_a_truncated_file_holds(damaged):
    reader = BagReader(damaged['cut'])
    assert reader.lost and 'whatever followed is lost' in reader.lost
    odometry = [m for m in reader.messages(['/auv/odometry'])]
    assert 0 < len(odometry) < N
    times = [t for _topic, t, _data in reader.messages()]
    assert times == sorted(times)
    assert len(times) == len(scan(next(damaged['cut'].glob('*.mcap'))).messages)
    intact = BagReader(damaged['good'])
    assert not intact.lost and intact.message_count > len(times)
    with pytest.raises(ValueError, match='not a playable MCAP bag'):
        BagReader(damaged['garbage'])


def test_replay_cli_truncated_plays_and_says_what_was_lost(damaged, launcher, ros_node):
    expected = sum(1 for _ in BagReader(damaged['cut']).messages(['/auv/odometry']))
    got = []
    # A history deeper than the bag: at rate max the replay only waits for the DDS
    # acknowledgements, and a keep-last reader drops what the test has not taken yet.
    every = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1000, 2 * expected),
                       reliability=ReliabilityPolicy.RELIABLE)
    sub = ros_node.create_subscription(Odometry, '/auv/odometry', got.append, every)
    # It plays once the subscription has matched both ways (tests/replay_gate.py).
    proc = launcher.start_command('replay', [
        sys.executable, '-m', 'auv_bag.replay', str(damaged['cut']), '--rate', 'max',
        '--topics', '/auv/odometry', '--start-delay', '60', '--wait-for', '/auv/odometry:=2'])
    open_gate(ros_node, [sub], '/auv/odometry', Odometry)
    done = ros_node.spin_until(lambda: proc.poll() is not None and len(got) >= expected,
                               timeout=60.0)
    # No window of silence: the replay has exited, and it exits once every reader has
    # acknowledged what it sent, so anything more would be here already, and its own
    # count (below) says what it sent.
    log = open(proc.log_path, encoding='utf-8').read()
    assert done, (f'replay exit {proc.poll()}, {len(got)} of {expected} odometry '
                  f'received; its log: {log[-2000:]}')
    assert proc.poll() == 0, log[-2000:]
    assert len(got) == expected
    assert 'replay: warning:' in log and 'whatever followed is lost' in log
    assert f'replayed {expected} messages' in log and 'Traceback' not in log


def test_replay_cli_garbage_fails_with_one_line(damaged):
    result = run_cli('auv_bag.replay', damaged['garbage'], '--rate', 'max')
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith('replay: error:') and 'not a playable MCAP bag' in lines[0]
    assert 'Traceback' not in result.stderr
    missing = run_cli('auv_bag.replay', damaged['garbage'].parent / 'nothing')
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1
    assert 'no bag at' in missing.stderr


def test_compare_cli_uses_what_a_truncated_bag_holds(damaged, tmp_path):
    result = run_cli('auv_eval.compare', damaged['cut'], damaged['good'],
                     '--out', tmp_path / 'cmp')
    assert result.returncode == 0, result.stderr[-2000:]
    assert 'Traceback' not in result.stderr
    warnings = [line for line in result.stderr.splitlines() if 'compare: warning:' in line]
    assert warnings and any('of the' in w and 'messages that metadata.yaml announces' in w
                            for w in warnings), result.stderr
    report = (tmp_path / 'cmp' / 'report.md').read_text()
    assert 'stopped at the first unreadable record' in report


def test_compare_cli_garbage_fails_with_one_line(damaged, tmp_path):
    result = run_cli('auv_eval.compare', damaged['garbage'], '--out', tmp_path / 'cmp')
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith('compare: error:') and 'no message could be read' in lines[0]
    assert 'Traceback' not in result.stderr
