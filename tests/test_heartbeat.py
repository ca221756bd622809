"""Long commands say what they do (auv_common.heartbeat): a line naming the current step
every period while they run; compare and field_table use it, --help does not.
A fake clock and stream for the helper; compare on synthetic runs (no bag, no ROS)."""

import io
import subprocess
import sys
import threading
from concurrent.futures import Future

import numpy as np

from auv_bag.bag_reader import RunData, Series
from auv_batch import field_table
from auv_common.heartbeat import Heartbeat
from auv_eval import compare


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_line_every_period_with_the_current_status():
    clock, stream, doing = Clock(), io.StringIO(), ['reading bag 1 of 3']
    beat = Heartbeat('compare', lambda: doing[0], period=10.0, stream=stream, clock=clock)
    assert beat.tick()                       # the first line at once
    clock.now += 9.9
    assert not beat.tick()                   # not before the period
    clock.now += 0.2
    doing[0] = 'reading bag 2 of 3'
    assert beat.tick()
    clock.now += 3.0
    beat.say()                               # a step's line resets the period
    clock.now += 8.0
    assert not beat.tick()
    assert stream.getvalue().splitlines() == ['compare: reading bag 1 of 3 (0 s)',
                                              'compare: reading bag 2 of 3 (10 s)',
                                              'compare: reading bag 2 of 3 (13 s)']


class Lines(io.StringIO):
    """A stream that tells a waiting test how many lines it got."""

    def __init__(self):
        super().__init__()
        self.got = threading.Condition()

    def flush(self):
        with self.got:
            self.got.notify_all()

    def count(self):
        return self.getvalue().count('\n')


def test_the_thread_beats_while_a_step_runs():
    stream, doing = Lines(), ['one long step']
    with Heartbeat('field_table', lambda: doing[0], period=0.05, stream=stream):
        with stream.got:  # a line at the start, then two from the thread
            assert stream.got.wait_for(lambda: stream.count() >= 3, timeout=30)
    lines = stream.getvalue().splitlines()
    assert all(line.startswith('field_table: one long step (') for line in lines)


def synthetic_run(name):
    t = np.arange(0.0, 120.0, 0.5)
    zero = 0 * t
    errors = Series((t * 1e9).astype(np.int64), {'x_e': zero, 'y_e': 5 * np.exp(-t / 10),
                                                 'z_e': zero, 'theta_e': zero,
                                                 'psi_e': zero})
    return RunData(name=name, bag_dir=f'/bags/{name}', series={'path/errors': errors})


def test_compare_names_each_step(tmp_path, monkeypatch, capsys):
    from auv_common import heartbeat
    seen = []

    class Recording(heartbeat.Heartbeat):
        def tick(self):   # what a line would say at each step (the thread's ticks too)
            if not seen or seen[-1] != self.status():
                seen.append(self.status())
            return False

    monkeypatch.setattr(heartbeat, 'Heartbeat', Recording)
    monkeypatch.setattr(compare, 'read_run', lambda bag: synthetic_run(bag.split('/')[-1]))
    compare.compare(['/bags/a', '/bags/b'], str(tmp_path / 'out'), progress=True)
    assert seen == ['reading bag 1 of 2: /bags/a', 'reading bag 2 of 2: /bags/b',
                    'computing the metrics of run 1 of 2: a',
                    'computing the metrics of run 2 of 2: b',
                    'drawing the figures of 2 runs', 'writing report.md and metrics.json']
    seen.clear()
    compare.compare(['/bags/a'], str(tmp_path / 'quiet'))
    assert seen == [] and capsys.readouterr().err == ''   # silent unless asked


def test_no_line_before_the_period_without_announce():
    clock, stream = Clock(), io.StringIO()
    beat = Heartbeat('compare', lambda: 'reading', period=10.0, stream=stream, clock=clock,
                     announce=False)
    assert not beat.tick()
    clock.now += 10.0
    assert beat.tick() and stream.getvalue() == 'compare: reading (10 s)\n'


def test_field_table_status_counts_the_runs():
    jobs = [('s.yaml', 'methods/m1.yaml', 'sensors/off.yaml'),
            ('s.yaml', 'methods/m2.yaml', 'sensors/off.yaml'),
            ('s.yaml', 'methods/m2.yaml', 'sensors/white_0.1m.yaml')]
    futures = [Future() for _ in jobs]
    futures[0].set_result(None)
    assert field_table._status(jobs, futures) == (
        '1 of 3 batch runs done; not yet done: m2.yaml with off.yaml and 1 more')
    for f in futures[1:]:
        f.set_result(None)
    assert field_table._status(jobs, futures) == '3 of 3 batch runs done'


def test_help_does_no_work_and_prints_no_progress():
    for module in ('auv_eval.compare', 'auv_batch.field_table'):
        done = subprocess.run([sys.executable, '-m', module, '--help'], capture_output=True,
                              text=True, timeout=60)
        assert done.returncode == 0 and 'usage' in done.stdout
        assert done.stderr == ''
