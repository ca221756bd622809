"""Ctrl-C under ``ros2 launch ... record:=true`` (no runner), as a terminal gives it:
SIGINT to every process of the launch at the same moment (the terminal's foreground
process group; an interactive launch sends none of its own, launch_service.py
_on_sigint with due_to_sigint). Every node of the launch file is started as launch
starts it (tests/test_launched_graph.py) and the Ctrl-C comes during start-up, while
the graph steps, or as the plant reaches its end: every node exits 0 with no traceback
(so launch says no "process has died" and exits 0). The bag of a run cut while
stepping is `incomplete` where it was cut, with no recording loss (the instant the
plant stepped to as the graph stopped has no answers, and is no loss).

Under a noninteractive launch (standard input no terminal) launch sends each process a
SIGINT of its own after the terminal's, and reports a process that ended before it as
"exit code 255" (its poll reaps it first): a node stopped before it runs waits for that
second signal (auv_common.entry_script), which the last tests check with a stand-in
parent in the place of launch."""

import re
import subprocess
import sys

import pytest
from rosgraph_msgs.msg import Clock

from auv_common import interfaces
from auv_common.ros_io import qos_for, stamp_to_ns
from test_launched_graph import start_graph

TRACEBACK = ('Traceback', 'KeyboardInterrupt', 'Error:')


def ctrl_c(procs):
    """The terminal's SIGINT to every process at once (here each node has a process group
    of its own: one killpg each, back to back)."""
    import os
    import signal
    for proc in procs.values():
        try:
            os.killpg(proc.popen.pid, signal.SIGINT)
        except ProcessLookupError:
            pass


def stop_handling_installed(procs, timeout=30.0):
    """Until every process catches SIGTERM (/proc/PID/status SigCgt): the entry script's
    first statement installs its stop handling for SIGINT, then SIGTERM (Python catches
    SIGINT itself from its start; SIGTERM only this script). From then on a Ctrl-C is
    one the node handles; before that is the interpreter's own start (tens of ms)."""
    import time
    deadline = time.monotonic() + timeout
    waiting = dict(procs)
    while waiting and time.monotonic() < deadline:
        for name, proc in list(waiting.items()):
            with open(f'/proc/{proc.popen.pid}/status', encoding='ascii') as status:
                caught = next(int(line.split()[1], 16) for line in status
                              if line.startswith('SigCgt:'))
            if caught & (1 << (15 - 1)):
                del waiting[name]
        time.sleep(0.002)
    assert not waiting, f'no stop handling after {timeout} s: {sorted(waiting)}'


def clock_reaches(ros_node, at_s, timeout=120.0):
    """Spin until /clock (the plant's instants) shows t >= at_s."""
    seen = []
    ros_node.create_subscription(Clock, '/clock', lambda m: seen.append(stamp_to_ns(m.clock)),
                                 qos_for(interfaces.CLOCK))
    assert ros_node.spin_until(lambda: seen and seen[-1] >= at_s * 1e9, timeout), \
        f'/clock did not reach {at_s} s (last {seen[-1:]})'


def log_says(proc, text, timeout=120.0):
    """Until the node's log holds `text` (its own words as it reaches a moment)."""
    import time
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in open(proc.log_path, encoding='utf-8', errors='replace').read():
            return
        time.sleep(0.005)
    raise AssertionError(f'{proc.name} did not say {text!r}: {proc.describe_exit()}')


def assert_all_exit_0(procs, moment):
    for proc in procs.values():
        code = proc.popen.wait(60.0)
        text = open(proc.log_path, encoding='utf-8', errors='replace').read()
        assert code == 0, f'{proc.name} (Ctrl-C {moment}): exit {code}\n{text[-3000:]}'
        shown = [word for word in TRACEBACK if word in text]
        assert not shown, f'{proc.name} (Ctrl-C {moment}): {shown}\n{text[-3000:]}'


@pytest.mark.parametrize('moment', ['start-up', 'stepping', 'the end'])
def test_ctrl_c_at_any_time_ends_every_node_with_exit_0(launcher, ros_node, tmp_path,
                                                        moment):
    arguments = {'end': 'loiter'}          # no end: it steps until the Ctrl-C
    if moment == 'the end':
        arguments['duration'] = '3.0'      # the plant stops at t = 3 s and exits
    procs, bag = start_graph(launcher, tmp_path, arguments)
    if moment == 'start-up':
        stop_handling_installed(procs)     # each in its imports (site, rclpy, numpy)
    elif moment == 'stepping':
        clock_reaches(ros_node, 3.0)
    elif moment == 'the end':
        log_says(procs['plant'], 'duration 3.0 s reached')   # as it stops and exits
    ctrl_c(procs)
    assert_all_exit_0(procs, moment)
    if moment != 'stepping':
        return
    done = subprocess.run([sys.executable, '-m', 'auv_bringup.verdict', str(bag)],
                          capture_output=True, text=True, timeout=120)
    line = done.stdout.strip()
    # Cut where the bag ends, and nothing lost (no '; degraded: recording lost ...').
    assert re.fullmatch(r'incomplete: the bag ends at t = [0-9.]+ s: the run was stopped '
                        r'\(it had no end: duration 0, stop_at_path_end false\)', line), \
        (line, done.stderr)
    assert done.returncode == 4
    ended = float(re.search(r't = ([0-9.]+) s', line).group(1))
    assert ended >= 3.0


# A noninteractive launch's second SIGINT (auv_common.entry_script._launch_signals_too).

PARENT = r"""
import os, signal, subprocess, sys, threading, time
signal.signal(signal.SIGINT, signal.SIG_IGN)    # the group's SIGINT is for the child
executable, second, marker = sys.argv[1], float(sys.argv[2]), sys.argv[3]
child = subprocess.Popen([executable, '--ros-args'], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
said = []
threading.Thread(target=lambda: said.extend(child.stderr), daemon=True).start()
def ready():
    if marker:                                  # a line of the running node
        return any(marker.encode() in line for line in said)
    with open(f'/proc/{child.pid}/status') as status:     # its stop handling in force
        mask = next(int(l.split()[1], 16) for l in status if l.startswith('SigCgt:'))
    return mask & (1 << 14)
deadline = time.monotonic() + 60
while not ready() and time.monotonic() < deadline:
    time.sleep(0.002)
was_ready = bool(ready())
start = time.monotonic()
os.killpg(0, signal.SIGINT)                     # the terminal's Ctrl-C
alive = None
if second >= 0:
    time.sleep(second)
    alive = child.poll() is None                # still there for launch's own signal
    child.send_signal(signal.SIGINT)
code = child.wait(30)
print(code, alive, round(time.monotonic() - start, 3), was_ready)
"""


@pytest.mark.parametrize('phase', ['before it runs', 'running'])
@pytest.mark.parametrize('second', [0.3, -1.0])
def test_a_stopped_node_waits_for_a_noninteractive_launchs_own_signal(phase, second):
    from auv_bringup.launcher import executable_path
    from auv_common.entry_script import LAUNCH_SIGNAL_HOLD, LAUNCH_SIGNAL_HOLD_RUNNING
    # The parent as ros2 launch has it: the child in its process group, its standard
    # input no terminal (a new session: the group is the parent's alone). Running: the
    # path node has said its path (run_node spins).
    marker = 'path of' if phase == 'running' else ''
    done = subprocess.run([sys.executable, '-c', PARENT, executable_path('auv_path', 'path'),
                           str(second), marker], stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, timeout=120, start_new_session=True)
    code, alive, took, ready = done.stdout.split()
    assert (code, ready) == ('0', 'True'), done
    hold = LAUNCH_SIGNAL_HOLD if phase == 'before it runs' else LAUNCH_SIGNAL_HOLD_RUNNING
    if second >= 0:
        # Alive when launch's SIGINT comes 0.3 s later, and gone soon after it.
        assert alive == 'True'
        assert second <= float(took) < hold + 0.5
    else:
        # One signal only (as when launch stops on a node's end: its own SIGINT alone):
        # it goes after the hold.
        assert hold <= float(took) < hold + 1.0
