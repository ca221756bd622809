"""The nodes' executables (install/<pkg>/lib/<pkg>/<exe>, what ``ros2 run`` and
``ros2 launch`` start): a short script that handles SIGINT and SIGTERM before it imports
anything, then calls the node's ``main``.

Before a console script of setuptools runs its first line, Python imports `site`
(the site-packages and their .pth files: the ROS wheels' bootstrapper, 0.3-1 s on a
loaded machine); the script then searches the installed distributions
(importlib.metadata, 0.2-0.5 s) and imports the node (rclpy, numpy: seconds). A Ctrl-C
in that time printed a KeyboardInterrupt traceback and exited 1: ``ros2 launch`` said
"process has died" for every node. The script written here runs with
``python -S``: it installs its handling, then imports `site` itself (``site.main()``,
as Python would have), then the node, directly. Until the node's ``main`` installs its
own handling (auv_common.graph_node.run_node; the replay's main) a stop signal exits 0
at once: nothing is open before that (no participant, no file). The handling is the
script's first statement and imports nothing (the built-in _signal, posix and time).
Left: the interpreter's own start before it (about 40 ms here: a SIGINT then ends the
process by the signal, or with a KeyboardInterrupt once Python has installed its
handler).

One exception to "at once": under a noninteractive ``ros2 launch`` (its standard input
no terminal: a script, CI, an IDE), a Ctrl-C to the process group is followed by
launch's own SIGINT to each process, and launch's Popen.poll() before that signal
reaps a process that has already ended, so asyncio reports it as "exit code 255"
("Unknown child process pid N, will report returncode 255") and launch says "process
has died" (7 of 40 such Ctrl-Cs during start-up, with Jazzy's launch). A process in its
parent's process group whose parent's standard input is no terminal therefore waits
for that second signal (at most LAUNCH_SIGNAL_HOLD s) before it exits 0.

Used by the node packages' setup.py (``cmdclass=node_scripts('plant')``): after
setuptools has written the console scripts (``develop``: colcon --symlink-install;
``install_scripts``: a plain install), the named ones are rewritten. Standard library
only: it runs at build time.
"""

import inspect
import os
import posix
import sys

TEMPLATE = '''#!{python} -S
# Executable {name} of {package} ({target}), written by auv_common.entry_script:
# a stop signal before the node runs exits 0 (nothing is open yet). -S: the
# site-packages and their .pth files (0.3-1 s on a loaded machine) come after that.
# _signal, posix and time are built in (loaded with the interpreter): `import signal`
# would first import enum (25 ms) with Python's KeyboardInterrupt in force.
import _signal
import posix
import time

_stops = []


{launch_signals_too}


def _stop_before_start(signum, _frame):
    _stops.append(signum)
    if len(_stops) > 1:
        return   # the first one's wait (below) ends with it
    if launch_signals_too():   # then wait for launch's (at most {hold} s)
        deadline = time.monotonic() + {hold}
        while len(_stops) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    posix._exit(0)


_signal.signal(_signal.SIGINT, _stop_before_start)
_signal.signal(_signal.SIGTERM, _stop_before_start)

import site  # noqa: E402
import sys  # noqa: E402

site.main()

from {module} import {function}  # noqa: E402

sys.exit({function}())
'''

# s: how long a process started by a noninteractive ros2 launch waits, after a stop
# signal before its node runs, for launch's own signal (launch sends it within ms; its
# SIGTERM would come after sigterm_timeout, 5 s). A running node (graph_node.run_node)
# holds its exit until LAUNCH_SIGNAL_HOLD_RUNNING s after the first signal: its stop
# takes 0.2-1 s anyway, and when launch's SIGINT was the only one (a noninteractive
# launch ending with the plant) that is what the hold costs.
LAUNCH_SIGNAL_HOLD = 2.0
LAUNCH_SIGNAL_HOLD_RUNNING = 0.5


def launch_signals_too():
    """Whether a stop signal from the terminal is followed by one from this process's
    parent: a noninteractive ros2 launch (its standard input no terminal: ros2 launch's
    --noninteractive default) sends each process a SIGINT of its own after a Ctrl-C,
    and a process that has ended by then is reaped by launch's Popen.poll() and
    reported as 'exit code 255'. Launch's processes share its process group (the
    runner's and the tests' nodes have sessions of their own: False). Built-ins only:
    the executables run this before any import (its source is in the TEMPLATE)."""
    try:
        parent = posix.getppid()
        if posix.getpgid(0) != posix.getpgid(parent):
            return False
        return not posix.readlink(f'/proc/{parent}/fd/0').startswith(('/dev/pts/',
                                                                      '/dev/tty'))
    except OSError:
        return False


def script_text(package, name, target, python=None):
    """The executable `name` of `package` for the console-script target 'module:function'."""
    module, _, function = target.partition(':')
    if not module or not function.isidentifier():
        raise ValueError(f'{package}: console script {name}: target {target!r} is not '
                         "'module:function'")
    return TEMPLATE.format(python=python or sys.executable, name=name, package=package,
                           target=target, module=module, function=function,
                           hold=LAUNCH_SIGNAL_HOLD,
                           launch_signals_too=inspect.getsource(launch_signals_too).strip())


def console_scripts(distribution):
    """{name: 'module:function'} of a setuptools distribution's console scripts."""
    entries = (distribution.entry_points or {}).get('console_scripts', [])
    scripts = {}
    for entry in entries:
        name, _, target = entry.partition('=')
        scripts[name.strip()] = target.strip()
    return scripts


def rewrite(distribution, directory, names):
    """Rewrite the console scripts `names` of `distribution` in `directory`."""
    scripts = console_scripts(distribution)
    unknown = sorted(set(names) - set(scripts))
    if unknown:
        raise ValueError(f'{distribution.get_name()}: no console script {unknown}')
    for name in names:
        path = os.path.join(directory, name)
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(script_text(distribution.get_name(), name, scripts[name]))
        os.chmod(path, 0o755)


def node_scripts(*names):
    """setup(cmdclass=...) that writes the console scripts `names` (the package's nodes)
    as the scripts above."""
    from setuptools.command.develop import develop  # noqa: PLC0415 (build time only: setup.py)
    from setuptools.command.install_scripts import install_scripts  # noqa: PLC0415 (the same)

    class Develop(develop):
        def install_wrapper_scripts(self, dist):
            super().install_wrapper_scripts(dist)
            if not self.exclude_scripts:
                rewrite(self.distribution, self.script_dir, names)

    class InstallScripts(install_scripts):
        def run(self):
            super().run()
            rewrite(self.distribution, self.install_dir, names)

    return {'develop': Develop, 'install_scripts': InstallScripts}
