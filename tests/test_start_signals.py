"""Ctrl-C at any moment: every node's installed executable, given SIGINT at
0.3, 1, 2 and 5 s after its start (in its imports, its rclpy start, its construction or
its spin), exits 0 with nothing on its output that looks like a traceback. The
executables are written by auv_common.entry_script (each package's setup.py)."""

import os
import signal
import time

import pytest

from auv_bag.bag_schema import QosProfile
from auv_bag.bag_writer import BagWriter, serialize
from auv_bringup.launcher import executable_path
from auv_common import ros_io
from auv_common.entry_script import script_text

NODES = [('auv_dynamics', 'plant'), ('auv_path', 'path'), ('auv_guidance', 'guidance'),
         ('auv_controller', 'autopilot'), ('auv_bag', 'recorder'), ('auv_bag', 'replay'),
         ('auv_bringup', 'enu_view'), ('auv_bringup', 'live_view'), ('auv_ident', 'maneuvers')]
TRACEBACK = ('Traceback', 'KeyboardInterrupt', 'Error:', 'process has died')


def long_bag(bag_dir):
    """A bag of /clock over 120 s: the replay plays it for two minutes."""
    from rosgraph_msgs.msg import Clock
    with BagWriter(str(bag_dir)) as bag:
        clock = bag.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [QosProfile(depth=10)])
        for k in range(13):
            t = k * 10_000_000_000
            bag.write(clock, serialize(Clock(clock=ros_io.ns_to_stamp(t))), t)
    return bag_dir


def test_the_executables_are_the_short_scripts():
    for package, executable in NODES:
        with open(executable_path(package, executable), encoding='utf-8') as stream:
            text = stream.read()
        assert 'auv_common.entry_script' in text, executable
        # The stop handling comes before any import of the node (or of rclpy).
        assert text.index('_signal.signal(_signal.SIGINT') < text.index(f'from {package}.')


def test_a_bad_target_is_refused():
    with pytest.raises(ValueError, match="target 'x' is not 'module:function'"):
        script_text('p', 'e', 'x')


@pytest.mark.parametrize('delay', [0.3, 1.0, 2.0, 5.0])
def test_sigint_at_any_moment_exits_0_without_a_traceback(launcher, tmp_path, delay):
    bag = long_bag(tmp_path / 'long_bag')
    procs = []
    for package, executable in NODES:
        parameters = ({'output': str(tmp_path / executable)}
                      if executable in ('recorder', 'maneuvers') else {})
        if executable == 'replay':
            parameters = {'bag': str(bag), 'start_delay': 0.5}
        if executable == 'live_view':
            parameters = {'port': 0}   # any free port: 8765 may be taken on this machine
        procs.append(launcher.start(package, executable, parameters=parameters))
    for proc in procs:
        # Each from its own start (they were started one after the other).
        time.sleep(max(0.0, proc.started + delay - time.monotonic()))
        os.kill(proc.popen.pid, signal.SIGINT)
    for proc in procs:
        code = proc.popen.wait(60.0)
        text = open(proc.log_path, encoding='utf-8', errors='replace').read()
        assert code == 0, f'{proc.name} at {delay} s: exit {code}\n{text}'
        shown = [word for word in TRACEBACK if word in text]
        assert not shown, f'{proc.name} at {delay} s: {shown}\n{text}'
