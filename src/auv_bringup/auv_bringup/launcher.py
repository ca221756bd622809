"""Start and stop node processes: what `ros2 run` and a launch file do, for machines
without ros2cli (ROS2_ON_PYPI.md). Each node is its installed executable
(install/<pkg>/lib/<pkg>/<exe>) in a process group of its own, so that stopping it ends
everything it started.

No orphans: each child gets SIGTERM when the process that started it dies, however it
dies (SIGKILL included): `child_setup` sets Linux's parent-death signal
(prctl(PR_SET_PDEATHSIG, SIGTERM)) in the child before exec; it survives the exec of the
node's executable (and of a launch-prefix such as `nice`). The kernel sends it when the
*thread* that started the child ends: start nodes from a thread that outlives them (the
main thread, as the runner and the tests do). A node started by hand has none."""

import ctypes
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field

from ament_index_python.packages import get_package_prefix

from auv_common.files import FileProblem, check_regular
from auv_common.params import MAX_FILE_BYTES


def executable_path(package, executable):
    """install/<package>/lib/<package>/<executable>, as `ros2 run` finds it."""
    path = os.path.join(get_package_prefix(package), 'lib', package, executable)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'no executable {executable!r} in package {package!r} ({path})')
    return path


def check_launchable(node, written=()):
    """LookupError in one line naming the node unless the executable of `node` (an
    auv_bringup.launch_xml.NodeLaunch) and the program of its launch-prefix are
    installed and each parameter file it is given is a regular file of at most
    auv_common.params.MAX_FILE_BYTES (a FIFO would block the node; `written`: files the
    caller writes before it starts the node): what a run checks of every node before it
    starts any."""
    for kind, path in node.parameters:
        if kind == 'file' and path not in written:
            try:
                check_regular(path, MAX_FILE_BYTES, 'a parameter file')
            except FileProblem as error:
                raise LookupError(f'node {node.name}: {error}') from None
    try:
        executable_path(node.package, node.executable)
    except (LookupError, OSError, ValueError) as error:
        text = error.args[0] if isinstance(error, KeyError) and error.args else error
        text = str(text).split(', searching:')[0]   # ament's: not the whole search path
        raise LookupError(f'node {node.name}: {text}') from None
    if node.prefix and shutil.which(node.prefix[0]) is None:
        raise LookupError(f'node {node.name}: launch-prefix {node.prefix[0]!r}: no such '
                          f'program')


PR_SET_PDEATHSIG = 1  # linux/prctl.h
_LIBC = ctypes.CDLL(None, use_errno=True)  # resolved here, not between fork and exec


def child_setup(nice=0, death_signal=signal.SIGTERM):
    """A preexec_fn for subprocess.Popen: the child gets `death_signal` when its parent
    (thread) dies, and ends at once if the parent died before that was set; then the
    niceness increment `nice`."""
    parent = os.getpid()
    prctl = _LIBC.prctl

    def setup():
        if prctl(PR_SET_PDEATHSIG, int(death_signal), 0, 0, 0) != 0:
            os._exit(127)
        if os.getppid() != parent:  # the parent died between fork and prctl
            os._exit(128 + int(death_signal))
        if nice:
            os.nice(nice)
    return setup


def ros_environment(domain_id, log_dir=None, base=None, discovery='LOCALHOST'):
    """A copy of the environment for a graph on its own ROS_DOMAIN_ID, discovering
    `discovery` (ROS_AUTOMATIC_DISCOVERY_RANGE; localhost by default: the tests' private
    graphs, and a run unless its user set another, isolation.discovery_choice)."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(int(domain_id))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery
    env['PYTHONUNBUFFERED'] = '1'
    if log_dir is not None:
        env['ROS_LOG_DIR'] = str(log_dir)
    return env


@dataclass
class NodeProcess:
    """One running node."""

    name: str
    popen: subprocess.Popen
    log_path: str = ''
    started: float = field(default_factory=time.monotonic)

    def poll(self):
        """The exit code, or None while it runs."""
        return self.popen.poll()

    def describe_exit(self):
        """'exited with code N' or 'killed by SIGNAME' (None while running)."""
        code = self.popen.poll()
        if code is None:
            return None
        if code < 0:
            return f'killed by {signal.Signals(-code).name}'
        return f'exited with code {code}'


class Launcher:
    """Starts nodes and guarantees they all end (use as a context manager)."""

    def __init__(self, env, log_dir):
        self.env = env
        self.log_dir = str(log_dir)
        os.makedirs(self.log_dir, exist_ok=True)
        self.processes = []

    def start(self, package, executable, name=None, params_files=(), parameters=None,
              remaps=None, extra_args=(), nice=0):
        """Start `package executable` with --ros-args; its output goes to <log_dir>/<name>.log.
        nice: a niceness increment for the process (0-19: lower CPU priority)."""
        name = name or executable
        cmd = [executable_path(package, executable), *extra_args, '--ros-args']
        for path in params_files:
            cmd += ['--params-file', str(path)]
        for key, value in (parameters or {}).items():
            cmd += ['-p', f'{key}:={_param_text(value)}']
        for src, dst in (remaps or {}).items():
            cmd += ['-r', f'{src}:={dst}']
        log_path = os.path.join(self.log_dir, f'{name}.log')
        with open(log_path, 'wb') as log:
            popen = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     preexec_fn=child_setup(nice))
        proc = NodeProcess(name, popen, log_path)
        self.processes.append(proc)
        return proc

    def start_launched(self, node, values_file_for):
        """Start a node of a launch file (an auv_bringup.launch_xml.NodeLaunch) as
        ros2 launch does: its launch-prefix, the executable, its --ros-args;
        `values_file_for(node, values)` writes a group of name/value parameters to a
        file and returns its path. The log is <log_dir>/<node name>.log."""
        cmd = [*node.prefix, executable_path(node.package, node.executable),
               *node.ros_arguments(values_file_for)]
        return self.start_command(node.name, cmd)

    def start_command(self, name, cmd):
        """Start an arbitrary command (a Python module, say) under the same rules."""
        log_path = os.path.join(self.log_dir, f'{name}.log')
        with open(log_path, 'wb') as log:
            popen = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     preexec_fn=child_setup())
        proc = NodeProcess(name, popen, log_path)
        self.processes.append(proc)
        return proc

    def dead(self):
        """The processes that have ended."""
        return [p for p in self.processes if p.poll() is not None]

    def stop(self, proc, timeout=5.0):
        """SIGINT, then SIGTERM, then SIGKILL, to the node's whole process group."""
        return self.stop_together([proc], timeout)[0]

    def stop_together(self, procs, timeout=5.0):
        """`stop` for several nodes at once: each signal goes to every one still running,
        then each gets the same time to end. Returns their exit codes."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            running = [p for p in procs if p.poll() is None]
            for proc in running:
                try:
                    os.killpg(proc.popen.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            for proc in running:
                try:
                    proc.popen.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        # Anything left in the groups (children) goes too.
        for proc in procs:
            try:
                os.killpg(proc.popen.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        return [proc.popen.poll() for proc in procs]

    def stop_all(self, timeout=5.0):
        """Stop every process started, last started first."""
        for proc in reversed(self.processes):
            self.stop(proc, timeout)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_all()
        return False


def _param_text(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_param_text(v) for v in value) + ']'
    return str(value)
