"""The ROS side every node of the graph shares: its parameters and its start and stop.

Parameters (`GraphNode`):
- Every parameter is declared with its description and its default from config/ (the one
  place of defaults, `auv_common.params.node_defaults`); `use_sim_time` too, unless the
  command line or a parameter file sets it.
- An integer given for a parameter declared as a double (``-p basmc.k13:=2``, or
  ``ros2 param set ... 2``) is taken as that number; any other wrong type is refused in
  one line naming the parameter (at start: a ConfigError, exit code 2).
- Each parameter is either **read-only** (the node's `READ_ONLY`: a name or a ``prefix.``
  with the reason; also ``use_sim_time`` and rclpy's ``qos_overrides.*``): declared
  read-only, and a change is refused with a reason that says why; or **dynamic**: a change
  is checked with the node's start-up rules (`configure`, the same function the node's
  constructor and the scenario loader use), refused with its error, or applied from the
  next callback on (`reconfigure`, between two instants), logged, and visible to tools
  and in the bag on /parameter_events.
- Run-time changes are **bounded**: at most CHANGES_PER_SECOND requests to set
  parameters are checked and applied in any wall second (each costs the start-up checks,
  1-3 ms); the ones beyond are refused at once, cheaply, with the reason (`busy: ...`),
  logged once a second. So a flood of SetParameters requests (2000 at once) costs the
  node's lockstep steps a bounded share of its time, and the graph steps on between
  them (docs/lockstep.md).

Start and stop (`run_node`): SIGINT and SIGTERM, once or twice (a terminal's Ctrl-C
under a noninteractive ``ros2 launch`` delivers two: the terminal's and launch's, for
which the process waits before it exits), end the node's spin; the node's
`on_shutdown` runs (the autopilot's last safe command, the recorder's bag) and the
process exits 0 with no traceback. A configuration error exits 2 with one line.

One publisher (`auv_common.single_publisher.SinglePublisherWatch`, created here for every
node): a second publisher of a topic the node uses that must have one is logged as an
ERROR naming the topic and the publishers, and reported on /diagnostics.
"""

import array
import collections
import cProfile
import gc
import os
import signal
import sys
import time

import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from auv_common import interfaces
from auv_common.cli import node_help
from auv_common.entry_script import LAUNCH_SIGNAL_HOLD_RUNNING, launch_signals_too
from auv_common.params import ConfigError, node_defaults
from auv_common.schema import Schema, number
from auv_common.ros_io import node_options, use_dds_profile
from auv_common.single_publisher import SinglePublisherWatch

# Parameters every node has (declared by rclpy) that must not change while it runs.
BUILTIN_READ_ONLY = {
    'use_sim_time': 'the node\'s clock (sim time from /clock, or the wall clock) is chosen '
                    'at start: stamps and timers would jump; restart the node to change it',
    'qos_overrides.': 'a QoS is fixed when its publisher or subscription is created; '
                      'restart the node with the override',
}


# Run-time parameter changes a node checks and applies in any wall second (the rest are
# refused as busy): far above a person's or a tuning script's rate, and at 1-3 ms each at
# most a few % of a node's time.
CHANGES_PER_SECOND = 20


def read_only_reason(name, table):
    """Why parameter `name` cannot change at run time (from `table`: names and
    'prefix.' entries, then BUILTIN_READ_ONLY), or None when it is dynamic."""
    for entries in (table, BUILTIN_READ_ONLY):
        if name in entries:
            return entries[name]
        for key, why in entries.items():
            if key.endswith('.') and name.startswith(key):
                return why
    return None


def plain(value):
    """A parameter value as plain Python (arrays as lists)."""
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value


def _is_integral(value):
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _command_line_overrides(node):
    """{name: Parameter} given to the node by --params-file / -p (rcl's overrides).
    rclpy 7 keeps them in Node._parameter_overrides and offers no public getter."""
    return node._parameter_overrides


def as_declared_type(value, default):
    """`value` converted to the type of `default` where that loses nothing: an integer
    (or a list of integers) for a double (list of doubles). Other values unchanged."""
    if isinstance(default, float) and _is_integral(value):
        return float(value)
    if (isinstance(default, list) and default and isinstance(default[0], float)
            and isinstance(value, (list, tuple, array.array))
            and all(_is_integral(v) for v in value)):
        return [float(v) for v in value]
    return value


def _type_name(value):
    if isinstance(value, bool):
        return 'bool'
    if _is_integral(value):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, (list, tuple, array.array)):
        return 'array'
    return type(value).__name__


def declare_parameters(node, descriptions, read_only=None, kind=None):
    """Declare the node's parameters of `descriptions` (an auv_common.schema.Schema, or
    {name: description}) with their descriptors (description, read-only flag and reason,
    and the range of a bounded number: ``ros2 param describe`` shows it), their defaults
    from the installed config files (the section of `kind`, the node's own name by
    default: a node renamed at start, -r __node:=other, keeps its defaults) and the
    read-only flags of `read_only` ({name or 'prefix.': why}) and of the schema; an
    integer override of a double is taken as the number. Returns the values in force
    (defaults overridden by --params-file / -p) as {name: value}. ConfigError names a
    parameter without a default (a programming error), of the wrong type or out of its
    schema's bound (the schema's line, before rclpy's range check)."""
    schema = Schema(descriptions)
    read_only = {**schema.read_only(), **(read_only or {})}
    defaults = node_defaults(kind or node.get_name())
    missing = [name for name in schema if name not in defaults]
    if missing:
        raise ConfigError(f'node {node.get_name()}: no default in config/ for {missing}')
    overrides = _command_line_overrides(node)
    source = f'{node.get_name()} node parameters'
    for name in schema:
        default = defaults[name]
        if name in overrides:
            given = overrides[name].value
            converted = as_declared_type(given, default)
            if converted is not given:
                overrides[name] = Parameter(name, value=converted)
            if type(plain(converted)) is type(default):
                schema.check_one(name, plain(converted), source)
        why = read_only_reason(name, read_only)
        descriptor = schema.descriptor(name, why)
        # An empty list in a YAML file says nothing of its element type: let the
        # override (a string array, say) give it.
        descriptor.dynamic_typing = isinstance(default, list) and not default
        try:
            node.declare_parameter(name, default, descriptor)
        except ParameterException:
            given = overrides[name].value if name in overrides else None
            if isinstance(given, bool) and _is_number(default):   # the project's line for it
                number(given, f'{source}: {name}', integer=isinstance(default, int))
            raise ConfigError(f'{node.get_name()}: parameter {name}: expected '
                              f'{_type_name(default)}, got {_type_name(given)} '
                              f'({plain(given)!r})') from None
    if 'use_sim_time' in defaults and 'use_sim_time' not in overrides:
        Node.set_parameters(node, [Parameter('use_sim_time', value=defaults['use_sim_time'])])
    return {name: plain(node.get_parameter(name).value) for name in schema}


class GraphNode(Node):
    """A node of the graph. Subclasses set

    - PARAMETERS: an auv_common.schema.Schema of every parameter it reads (its
      components' schemas merged: a bounded number is declared with its range and every
      set is checked with it first), or {name: description (units)} (a description only);
    - READ_ONLY: {name or 'prefix.': why it cannot change while the node runs} (the
      schema's read-only reasons count too);

    and override `configure(values)` (check the full set of parameter values with the
    start-up rules and return what the node needs, raising ConfigError / ValueError) and
    `reconfigure(configured, changes)` (put a checked dynamic change into effect).
    `self.parameter_values` holds the values in force. A node with a `health`
    (auv_common.lockstep.Health) has its last status sent and acknowledged at shutdown,
    after `on_shutdown` (run_node).
    """

    PARAMETERS = {}
    health = None
    READ_ONLY = {}
    # A node that ends by itself (auv_ident's maneuvers) sets these by `finish`: run_node
    # then stops spinning, prints the message (if any) and exits with the code.
    exit_code = None
    exit_message = ''

    def __init__(self, name, namespace=interfaces.NAMESPACE, **kwargs):
        super().__init__(name, namespace=namespace, **node_options(), **kwargs)
        self.parameter_values = declare_parameters(self, self.PARAMETERS, self.READ_ONLY,
                                                   kind=name)
        self._pending_change = None
        self._changes = collections.deque()   # monotonic times of the changes handled
        self._busy_refused = 0
        self._busy_logged = None
        self.add_pre_set_parameters_callback(self._as_declared_types)
        self.add_on_set_parameters_callback(self._check_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self.single_publishers = SinglePublisherWatch(self)

    # --- What a subclass provides ---
    def configure(self, values):
        """Check `values` (every parameter) with the start-up rules; return what
        reconfigure needs. Raise ConfigError or ValueError to refuse."""
        return None

    def reconfigure(self, configured, changes):
        """Put the checked change into effect (`changes`: {name: new value})."""

    def finish(self, code, message=''):
        """End the node from within: run_node stops spinning, runs on_shutdown, prints
        `message` as '<name>: <message>' (stderr if code != 0) and exits with `code`."""
        self.exit_code = int(code)
        self.exit_message = message

    def on_shutdown(self):
        """The node's last acts before it is destroyed (run_node calls it; the context may
        be shut down already: `self.context.ok()`)."""

    def still_receiving(self):
        """After a stop signal, run_node goes on spinning (at most DRAIN_LIMIT s) while
        this says True at each look (every DRAIN_WINDOW s): the recorder, whose
        subscriptions may still hold messages it has not taken. False by default. A
        node's `drain_limit` attribute, when it has one, replaces DRAIN_LIMIT."""
        return False

    # --- Run-time changes ---
    def set_parameters_atomically(self, parameter_list):
        """rclpy's, with the reason why for a read-only parameter (the parameter
        services call this for `ros2 param set`), and within CHANGES_PER_SECOND."""
        busy = self._over_budget()
        if busy:
            return SetParametersResult(successful=False, reason=busy)
        schema = Schema(self.PARAMETERS)
        for parameter in parameter_list:
            why = read_only_reason(parameter.name, {**schema.read_only(), **self.READ_ONLY})
            if why is None and self.has_parameter(parameter.name) \
                    and self.describe_parameter(parameter.name).read_only:
                why = 'declared read-only'
            if why is not None:
                reason = f'{parameter.name} is read-only: {why}'
                self.get_logger().warning(f'refused to set {reason}')
                return SetParametersResult(successful=False, reason=reason)
            try:
                self._check_value(schema, parameter)
            except ConfigError as error:
                self.get_logger().warning(f'refused to set {parameter.name}: {error}')
                return SetParametersResult(successful=False, reason=str(error))
        return super().set_parameters_atomically(parameter_list)

    def _check_value(self, schema, parameter):
        """ConfigError with the project's line for a value the node would refuse: the
        schema's check of a value of the declared type (not rclpy's 'out of range'), a
        bool for a number (number's line) or another type ('expected double, got
        string'; not rclpy's 'Wrong parameter type')."""
        if parameter.name not in self.parameter_values or parameter.value is None:
            return   # not ours, or an undeclare: rclpy's to answer
        current = self.parameter_values[parameter.name]
        value = as_declared_type(plain(parameter.value), current)
        source = f'{self.get_name()} node parameters'
        if type(value) is type(current):
            schema.check_one(parameter.name, value, source)
        elif isinstance(value, bool) and _is_number(current):
            number(value, f'{source}: {parameter.name}', integer=_is_integral(current))
        elif current != [] and _type_name(value) != _type_name(current):
            raise ConfigError(f'{source}: {parameter.name}: expected {_type_name(current)}, '
                              f'got {_type_name(value)} ({value!r})')

    def _over_budget(self):
        """'' when one more change may be handled now (it is counted), else why not."""
        now = time.monotonic()
        while self._changes and now - self._changes[0] >= 1.0:
            self._changes.popleft()
        if len(self._changes) < CHANGES_PER_SECOND:
            self._changes.append(now)
            return ''
        self._busy_refused += 1
        if self._busy_logged is None or now - self._busy_logged >= 1.0:
            self._busy_logged = now
            self.get_logger().warning(
                f'refusing parameter changes beyond {CHANGES_PER_SECOND} a second '
                f'({self._busy_refused} refused so far)')
        return (f'busy: more than {CHANGES_PER_SECOND} parameter changes in one second; '
                'not applied, try again')

    def set_parameters(self, parameter_list):
        return [self.set_parameters_atomically([p]) for p in parameter_list]

    def _as_declared_types(self, parameters):
        """Pre-set: an integer for a double parameter becomes that double."""
        converted = []
        for parameter in parameters:
            value = parameter.value
            if parameter.name in self.parameter_values:
                new = as_declared_type(value, self.parameter_values[parameter.name])
                if new is not value:
                    parameter = Parameter(parameter.name, value=new)
            converted.append(parameter)
        return converted

    def _check_change(self, parameters):
        changes = {p.name: plain(p.value) for p in parameters if p.name in self.PARAMETERS}
        if not changes:
            return SetParametersResult(successful=True)
        values = {**self.parameter_values, **changes}
        try:
            configured = self.configure(values)
        except (ConfigError, ValueError) as error:
            self.get_logger().warning(f'refused {changes}: {error}')
            return SetParametersResult(successful=False, reason=str(error))
        self._pending_change = (values, configured, changes)
        return SetParametersResult(successful=True)

    def _apply_change(self, parameters):
        if self._pending_change is None:
            return
        values, configured, changes = self._pending_change
        self._pending_change = None
        old = self.parameter_values
        self.parameter_values = values
        self.reconfigure(configured, changes)
        text = '; '.join(f'{k}: {old[k]!r} -> {v!r}' for k, v in changes.items())
        self.get_logger().info(f'parameters changed ({text}): in effect from the next '
                               'instant')


PROFILE_ENV = 'AUV_PROFILE_DIR'
DRAIN_WINDOW = 0.05  # s: after a stop, a node that still_receiving() spins this long more,
DRAIN_LIMIT = 2.0    # s: until it says no or this long has passed
FLUSH_ACK_LIMIT = 5.0  # wall s, at most, a stopping node waits for its samples' acks


def flush_reliable_publishers(node, limit_s=FLUSH_ACK_LIMIT):
    """Wait (at most `limit_s` wall s in all) until every reliable subscriber has
    acknowledged every sample of `node`'s reliable publishers; log the topics that were
    not. A reliable writer that goes takes the samples a busy reader missed with it:
    Fast DDS repairs them only on the writer's next heartbeat (3 s by default), and
    CI under load lost the last 77 instants of path/errors that way. Returns the
    names of the topics not acknowledged in time."""
    deadline = time.monotonic() + limit_s
    late = []
    for publisher in list(node.publishers):
        if (publisher.qos_profile.reliability != ReliabilityPolicy.RELIABLE
                or publisher.get_subscription_count() == 0):
            continue
        left = max(0.01, deadline - time.monotonic())
        if not publisher.wait_for_all_acked(Duration(seconds=left)):
            late.append(publisher.topic_name)
    if late:
        node.get_logger().warning(
            f'stopping with samples not acknowledged within {limit_s:g} s on '
            f'{", ".join(late)}: a subscriber may have missed them')
    return late


def _profiler():
    """A running cProfile.Profile when the environment variable AUV_PROFILE_DIR names a
    folder (run_node writes <folder>/<node>.prof of the spin: `python -m pstats`), else
    None. For make bench's questions (where a step's CPU goes); off by default."""
    if not os.environ.get(PROFILE_ENV):
        return None
    profile = cProfile.Profile(time.process_time)  # CPU, not wall time (a loaded machine)
    profile.enable()
    return profile


def run_node(node_class, name, args=None, executor_class=None):
    """The body of a node's main(): init, construct, spin until SIGINT / SIGTERM (once or
    twice) or shutdown, `on_shutdown`, destroy; the process exits 0 (it does not return),
    or with the code of the node's own `finish`.

    The executor is rclpy's EventsExecutor (C++: a callback costs a fraction of what the
    SingleThreadedExecutor's Python wait-set loop costs, which halves a lockstep step;
    make bench). Its timers do not follow sim time; the nodes' timers are all on the
    steady clock (health, watchdog, the plant's timing) and their stamps come from their
    inputs, so none needs one. A configuration error
    (ConfigError, or ValueError while constructing) is printed as one line
    '<name>: configuration error: ...' and exits with code 2; an error while running
    (the plant's attitude singularity, say) as '<name>: stopped: ...', exit code 1.
    `-h` / `--help` before `--ros-args` prints the node's help and exits 0 (auv_common.cli)."""
    module = sys.modules[node_class.__module__]
    node_help(name, module.__doc__, getattr(module.__spec__, 'name', node_class.__module__), args,
              node_defaults)
    stop, first_stop = _note_stop_signals()
    use_dds_profile()
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:  # a --params-file rcl cannot parse (one that `extends`, say)
        print(f'{name}: configuration error: {" ".join(str(error).split())}',
              file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    node = None
    code = 0
    try:
        node = node_class()
        node.stop_signals = stop   # its last acts can tell a stop signal (the runner's)
        code = _spin(node, name, stop, executor_class or EventsExecutor)
    except ExternalShutdownException:
        pass
    except Exception as error:  # noqa: BLE001 - every way out says why, in one line
        if node is None and not isinstance(error, (ConfigError, ValueError)):
            raise
        if node is None:
            print(f'{name}: configuration error: {error}', file=sys.stderr, flush=True)
            code = 2
        else:  # the node failed while running (the plant's attitude singularity, say)
            print(f'{name}: stopped: {type(error).__name__}: {error}', file=sys.stderr,
                  flush=True)
            code = 1
    finally:
        code = _close(node, code)
    _end_process(stop, first_stop, code)


def _note_stop_signals():
    """SIGINT and SIGTERM noted (not raised): ([signals], [monotonic time of the first])."""
    stop = []
    first_stop = []

    def on_signal(signum, _frame):
        # The first signal ends the spin; later ones (Ctrl-C under a noninteractive
        # ros2 launch delivers two) are noted and change nothing: the stop is under way.
        stop.append(signum)
        first_stop[:] = first_stop or [time.monotonic()]

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    return stop, first_stop


def _spin(node, name, stop, executor_class):
    """Spin `node` until a stop signal, the end of rclpy or the node's own `finish`; after
    a stop signal, on while it still receives (at most its drain_limit). Returns the exit
    code (the node's own, else 0)."""
    executor = executor_class()
    executor.add_node(node)
    profile = _profiler()
    code = 0
    # The executor runs its callbacks for up to 0.1 s at a time (in C++, not one
    # callback per Python loop: that loop costs as much as a small callback), then
    # looks at the signals (noted between callbacks): a stop takes at most 0.1 s.
    never = Future()
    while not stop and rclpy.ok() and getattr(node, 'exit_code', None) is None:
        executor.spin_until_future_complete(never, timeout_sec=0.1)
    if getattr(node, 'exit_code', None) is not None:
        code = node.exit_code
        if node.exit_message:
            print(f'{name}: {node.exit_message}', file=sys.stderr if code else sys.stdout,
                  flush=True)
    if profile is not None:
        profile.disable()
        profile.dump_stats(os.path.join(os.environ[PROFILE_ENV], f'{name}.prof'))
    if stop:
        node.get_logger().info(f'{signal.Signals(stop[0]).name}: shutting down')
        deadline = time.monotonic() + getattr(node, 'drain_limit', DRAIN_LIMIT)
        while (rclpy.ok() and time.monotonic() < deadline
               and isinstance(node, GraphNode) and node.still_receiving()):
            executor.spin_until_future_complete(never, timeout_sec=DRAIN_WINDOW)
    return code


def _close(node, code):
    """The node's last acts (`on_shutdown`), its reliable publishers acknowledged, its last
    status sent; then it is destroyed and rclpy shut down. Returns the exit code (that of
    a last act that failed, if the run's was 0)."""
    if node is not None:
        node.on_shutdown()
        if code == 0 and getattr(node, 'exit_code', None):
            code = node.exit_code   # its last acts failed (a bag that cannot be closed)
        if isinstance(node, GraphNode) and node.context.ok():
            flush_reliable_publishers(node)
            if node.health is not None:
                node.health.publish_final()
        node.destroy_node()
    rclpy.try_shutdown()
    return code


def _end_process(stop, first_stop, code):
    """Everything of the node is closed: its entities destroyed (its subscribers saw it
    go), its last acts done (the recorder's bag is written). The middleware's participant
    goes with the context (its shared memory too); then the process ends without the
    interpreter's teardown, which takes 0.3-0.5 s a process here (a graph's stop waits for
    it, stage by stage) and has nothing left to do."""
    gc.collect()
    rclpy.get_default_context().destroy()
    sys.stdout.flush()
    sys.stderr.flush()
    _await_launch_signal(stop, first_stop)
    os._exit(code)


def _await_launch_signal(stop, first_stop):
    """After a stop signal, under a noninteractive ros2 launch (entry_script
    .launch_signals_too), wait until launch's own signal has come (a second one) or
    LAUNCH_SIGNAL_HOLD_RUNNING s have passed since the first: a process that ends
    before launch signals it is reaped by launch's poll and reported as 'exit code
    255'. Nothing to wait for otherwise (the runner, the tests, a terminal's launch)."""
    if len(stop) != 1 or not launch_signals_too():
        return
    deadline = first_stop[0] + LAUNCH_SIGNAL_HOLD_RUNNING
    while len(stop) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
