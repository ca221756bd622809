"""Run a scenario through the whole node graph: ``python -m auv_bringup.run [SCENARIO ...]``.

Starts the graph from the project's launch file (share/auv_bringup/launch/
path_following.launch.xml, what ``ros2 launch`` starts; auv_bringup.launch_xml reads it)
with the resolved scenario: the recorder and the four nodes as separate processes, on sim
time, in lockstep; prints progress; stops the graph when the path is complete or the
scenario's time is over; finalizes the bag. Every process it started ends, also on
Ctrl-C, SIGTERM and SIGHUP (a closed terminal), when a node dies (then it says which node
died and how, and still closes the bag), and when the runner itself is killed (the nodes'
parent-death signal, auv_bringup.launcher).

One run, one graph (auv_bringup.isolation): before it starts anything the runner holds
its output folder and makes sure its ROS domain is its own (or, with --domain-id auto,
picks a free one); while it runs, a second publisher of a topic that must have one fails
the run.

Exit codes: 0 the run happened as configured (complete, or the scenario's time over);
1 it did not (a node died, interrupted, stalled, a second publisher, ...); 2 refused
before anything started (bad configuration, bad --domain-id, the domain or the output
folder in use); 3 degraded, 4 incomplete: its bag ends before the scenario's end
(auv_bringup.verdict).
"""

import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field

import psutil
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import JointState

from auv_bag.recorder_node import NOT_WRITTEN, WRITE_FAILED_EXIT, repair_command
from auv_bag.reindex import reindex, room_for
from auv_bringup import isolation, verdict
from auv_bringup.launch_xml import launch_file_path, read_launch_file, write_values_file
from auv_bringup.launcher import Launcher, check_launchable, ros_environment
from auv_bringup.scenario import CommandLineParser, load_from_command_line
from auv_bringup.verdict import DEGRADED_EXIT, GRAPH_STATUSES, INCOMPLETE_EXIT
from auv_common import interfaces, liveness
from auv_common.cdr import header_stamp_ns
from auv_common.cli import description
from auv_common.ros_io import (PARAMETER_SERVICES_ENV, SENSOR, qos_for, seconds_to_ns,
                               stamp_to_ns, subscribe_completion, use_dds_profile)
from auv_common.single_publisher import (CHECK_PERIOD_S, NAME_WAIT_S, describe,
                                         graph_topic_names, names_unknown, over_limit,
                                         publishers_by_topic)
from auv_path.virtual_target import end_report

# The launch file starts the recorder first (so that it sees everything) and the plant
# last (it holds t_0 until the others listen). The runner stops the plant first, then the
# others in the reverse of their start, the recorder last (it closes the bag).
PLANT, RECORDER = 'plant', 'recorder'
ANSWER_WAIT = 2.0  # wall s the runner waits at the end for the last instant's command
STATUS_WAIT = 20.0  # wall s, at most, the runner waits at the end for a status of every node
END_WAIT = 5.0     # wall s the runner waits, after the plant has exited, to hear why


def launch_arguments(scenario, params_file, record):
    """The launch file's arguments for a run of `scenario` (its resolved file
    `params_file`): what the scenario says, in the launch file's words; the launch file
    makes the graph a whole (the mission's end, the plant's and the recorder's start
    gates) as it does under ros2 launch."""
    runner = scenario.runner
    nice = int(runner['recorder_nice'])

    def flag(value):
        return 'true' if value else 'false'
    return {'scenario': str(params_file), 'namespace': interfaces.NAMESPACE.strip('/'),
            'use_sim_time': flag(scenario.node('guidance')['use_sim_time']),
            'plant': 'true', 'record': flag(record),
            'recorder_prefix': f'nice -n {nice}' if nice else '',
            'view': flag(runner['view']), 'live': flag(runner['live']),
            'end': scenario.node('autopilot')['mission.end_behaviour'],
            'stop_at_end': flag(runner['stop_at_path_end']),
            'duration': repr(float(runner['duration']))}


def stop_order(names):
    """The order in which the runner stops the started nodes `names` (start order)."""
    middle = [n for n in reversed(names) if n not in (PLANT, RECORDER)]
    return [n for n in (PLANT, *middle, RECORDER) if n in names]


def stop_stages(names, plant_stopped=False):
    """stop_order in stages that are stopped together, each once the one before has
    ended: the plant (so that it advances no more; with the nodes between when it has
    stopped advancing already: at the path's end or the scenario's duration), the nodes
    between (the autopilot's last safe command reaches the recorder before it goes), the
    recorder (it closes the bag)."""
    order = stop_order(names)
    plant = [n for n in order if n == PLANT]
    middle = [n for n in order if n not in (PLANT, RECORDER)]
    stages = [plant + middle] if plant_stopped else [plant, middle]
    return [stage for stage in (*stages, [n for n in order if n == RECORDER]) if stage]


@dataclass
class RunResult:
    """What a run did."""

    name: str
    status: str   # complete | duration | degraded | incomplete | node_died | interrupted
    #               | stalled | startup | second_publisher | refused (nothing started)
    message: str
    run_dir: str
    bag_dir: str = ''
    sim_time: float = 0.0
    wall_time: float = 0.0
    steps: int = 0
    missed_deadlines: int = 0
    path_fraction: float = 0.0
    vehicle_at_end: object = None   # complete: the vehicle within target.end_band of the end
    died: list = field(default_factory=list)
    cpu_seconds: dict = field(default_factory=dict)  # node -> user + system CPU time, s
    ended: str = ''        # a degraded or incomplete run: how it ended (complete | duration)
    reasons: list = field(default_factory=list)  # a degraded run: why (auv_bringup.verdict)
    statuses: dict = field(default_factory=dict)  # the nodes' last /diagnostics values
    domain_id: int = -1    # the ROS_DOMAIN_ID of the graph (-1: none was claimed)
    # The phases a user waits through (wall s): from `started` (the command's start for
    # the CLI) to the plant's first step, from there to the end of the stepping, then
    # stopping the nodes and finalizing the bag (None: not reached).
    startup_time: float = None
    stepping_time: float = None
    stop_time: float = None

    def timing_text(self):
        """One line: the phases' wall times and the CPU time of each node process."""
        per_step = (f', {1e3 * self.stepping_time / self.steps:.2f} ms/step'
                    if self.stepping_time is not None and self.steps else '')
        phases = ', '.join(f'{label} {"-" if value is None else f"{value:.2f} s"}'
                           for label, value in (('start-up', self.startup_time),
                                                ('stepping', self.stepping_time),
                                                ('stop and bag', self.stop_time)))
        cpu = ', '.join(f'{n} {c:.2f} s' for n, c in sorted(self.cpu_seconds.items()))
        return f'timing: {phases} ({self.steps} steps{per_step}); CPU: {cpu}'

    @property
    def ok(self):
        return self.status in ('complete', 'duration')

    @property
    def exit_code(self):
        """0 a run that happened as configured, 2 one refused before anything started,
        verdict.DEGRADED_EXIT a degraded one, verdict.INCOMPLETE_EXIT one whose bag ends
        before the scenario's end, 1 a failed one (docs/faults.md)."""
        if self.ok:
            return 0
        return {'refused': 2, 'degraded': DEGRADED_EXIT,
                'incomplete': INCOMPLETE_EXIT}.get(self.status, 1)

    @property
    def real_time_factor(self):
        return self.sim_time / self.wall_time if self.wall_time > 0 else 0.0


class Supervisor:
    """An rclpy node in the runner's process: publishes the scenario (latched) and
    watches the plant's status and the path's progress."""

    def __init__(self, domain_id, end_band=None, period_ns=None):
        self._rclpy = rclpy
        use_dds_profile()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('runner', namespace=interfaces.NAMESPACE,
                                      context=self.context)
        # The C++ executor, as the nodes' (run_node): it takes path/errors at every step.
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stamp_to_ns = stamp_to_ns
        self.sim_time = 0.0
        self.steps = 0
        self.missed = 0
        self.s = 0.0
        self.length = 0.0
        self.complete = False
        self.end_band = end_band
        self.end_distance = None  # the vehicle's distance to the end at path/complete
        self.last_step_wall = None
        self.first_step_wall = None  # time.time() of the plant's first step
        self.node.create_subscription(JointState, interfaces.PLANT_STATUS.name,
                                      self._on_status, qos_for(interfaces.PLANT_STATUS))
        self.node.create_subscription(JointState, interfaces.PATH_ERRORS.name,
                                      self._on_errors, qos_for(interfaces.PATH_ERRORS))
        subscribe_completion(self.node, self._on_complete)
        self.statuses = {}   # status name -> {key: value} of its last /diagnostics
        self.status_wall = {}  # status name -> monotonic time its last status came
        self.period_ns = period_ns
        self.node.create_subscription(DiagnosticArray, interfaces.DIAGNOSTICS.name,
                                      self._on_diagnostics, qos_for(interfaces.DIAGNOSTICS))
        # The newest command's stamp: the runner stops the graph once the last instant
        # is answered (raw, best effort: only the stamp is read).
        self.completion_ns = None
        self.last_command_ns = None
        self.node.create_subscription(JointState, interfaces.ACTUATOR_CMD.name,
                                      self._on_command, SENSOR, raw=True)

    def _on_diagnostics(self, msg):
        now = time.monotonic()
        for status in msg.status:
            self.statuses[status.name] = {kv.key: kv.value for kv in status.values}
            self.status_wall[status.name] = now

    def _on_status(self, msg):
        values = dict(zip(msg.name, msg.position))
        steps = int(values.get('steps', 0))
        if steps != self.steps:
            self.last_step_wall = time.monotonic()
        self.steps = steps
        self.missed = int(values.get('missed_deadlines', 0))
        self.sim_time = self._stamp_to_ns(msg.header.stamp) * 1e-9
        rtf = values.get('real_time_factor', 0.0)
        if self.first_step_wall is None and steps > 0 and rtf > 0.0:
            # The plant's real-time factor counts from its first step: that step's wall
            # time, whenever this (latched) status was discovered.
            self.first_step_wall = time.time() - self.sim_time / rtf

    def _on_errors(self, msg):
        values = dict(zip(msg.name, msg.position))
        self.s = values.get('s', self.s)
        self.length = values.get('path_length', self.length)

    def _on_command(self, data):
        try:
            stamp_ns = header_stamp_ns(data)
        except ValueError:
            return
        if self.last_command_ns is None or stamp_ns > self.last_command_ns:
            self.last_command_ns = stamp_ns

    def held_instant_ns(self):
        """The instant the graph is computing: the one after the newest command (the
        plant advanced on it), at least the plant's last reported time."""
        plant_ns = int(round(self.sim_time * 1e9))
        if self.last_command_ns is None or self.period_ns is None:
            return plant_ns
        return max(plant_ns, self.last_command_ns + self.period_ns)

    def holder(self, procs):
        """Who holds the graph up (auv_common.liveness.who_holds): the processes'
        states (stopped, a zombie) and the chain's last /diagnostics."""
        states = {name: state for name, state in
                  ((n, _process_state(p)) for n, p in procs.items()) if state}
        now = time.monotonic()
        views = {}
        for name in liveness.CHAIN:
            status = liveness.STATUS_NAMES[name]
            received = self.status_wall.get(status)
            views[name] = liveness.NodeView(
                last_instant_ns=liveness.last_instant_ns(self.statuses.get(status, {})),
                status_age_s=None if received is None else now - received,
                process=states.pop(name, ''))
        return liveness.who_holds(self.held_instant_ns(), views, liveness.silence_bound(),
                                  others=states)

    def spin_until(self, condition, seconds):
        """Spin until `condition()` holds (at most `seconds`); returns whether it does."""
        deadline = time.monotonic() + seconds
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
        return condition()

    def wait_for_answer(self, instant_ns, seconds):
        """Spin until a command stamped `instant_ns` or later has come (at most `seconds`):
        the graph's last instant is answered. Returns whether it was."""
        return self.spin_until(lambda: self.last_command_ns is not None
                               and self.last_command_ns >= instant_ns, seconds)

    def wait_for_statuses(self, names, seconds):
        """Spin until a /diagnostics status of each of `names` has come (at most
        `seconds`). Returns whether they all did."""
        return self.spin_until(lambda: all(n in self.statuses for n in names), seconds)

    def _on_complete(self, completion_ns, distance):
        self.completion_ns = completion_ns
        self.complete = True
        self.end_distance = distance

    def spin(self, seconds):
        deadline = time.monotonic() + seconds
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            self.executor.spin_once(timeout_sec=remaining)

    def second_publishers(self):
        """{topic: node names} of the graph's topics with more than one publisher."""
        return over_limit(publishers_by_topic(self.node, graph_topic_names(
            interfaces.NAMESPACE)))

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)


def run_scenario(scenario, out_dir, domain_id=None, record=None, progress=True, stream=None,
                 domain_range=None, started=None, launch_file=None, domain_source=None):
    """Run `scenario` (a Scenario); leave <out_dir>/<name>/ with the bag, logs and the
    resolved scenario. domain_id: a ROS_DOMAIN_ID, or None / 'auto' for the first free
    one of `domain_range` ((base, span), default isolation.DEFAULT_AUTO_RANGE);
    domain_source: where it came from, for the run's first line (isolation.domain_choice;
    default '--domain-id' or 'auto'). The graph discovers the environment's
    ROS_AUTOMATIC_DISCOVERY_RANGE, or LOCALHOST when unset (isolation.discovery_choice).
    launch_file: the launch file that starts the graph (default: auv_bringup's).
    Returns a RunResult; its start-up phase counts from `started` (time.time();
    default: now). A launch file that cannot be used, an executable it names that is
    not installed, an output folder that is a symbolic link or cannot be written: the
    run is refused (status 'refused', one line) before anything starts, and the output
    folder is left as it was."""
    started = time.time() if started is None else started
    stream = RunOutput(stream or sys.stdout)
    run = _prepare(scenario, out_dir, domain_id, record, launch_file)
    if isinstance(run, RunResult):
        return _refused(run, progress, stream)
    old_handlers = _catch_stop_signals(run.interrupted)
    try:
        _start_and_watch(run, scenario, domain_range, progress, stream, domain_source)
    except isolation.Refused as error:
        run.result = RunResult(run.name, 'refused', str(error), run.run_dir)
    finally:
        _stop(run, started)
        for sig, handler in old_handlers.items():
            signal.signal(sig, handler)
    result = run.result
    if result.status == 'refused':
        return _refused(result, progress, stream)
    if RECORDER in run.procs:
        note = repair_bag(run.bag_dir, run.recorder_code, run.procs[RECORDER].log_path)
        if note:
            result.message = f'{result.message}; {note}' if result.message else note
    judge(result, scenario, stream if progress else None)
    result.stop_time = time.time() - run.stepped
    if progress:
        stream.write('\n')
        stream.write(f'{run.name}: {result.timing_text()}\n')
        stream.write(f'{run.name}: {result.status}: {result.message}\n')   # the verdict, last
        stream.flush()
    stream.close_log()
    return result


@dataclass
class _Run:
    """One run of run_scenario while it lasts: what it planned, what it holds, what it
    started, and its result."""

    name: str
    run_dir: str
    bag_dir: str
    params_file: str
    nodes: list
    record: bool
    discovery: tuple
    domain_id: object
    folder_lock: object
    result: RunResult = None
    interrupted: list = field(default_factory=list)
    procs: dict = field(default_factory=dict)
    cpu_at_exit: dict = field(default_factory=dict)  # CPU s of the nodes that ended by themselves
    supervisor: object = None
    launcher: object = None
    domain_lock: object = None
    wall0: float = field(default_factory=time.monotonic)
    recorder_code: object = None
    stepped: float = 0.0


def _prepare(scenario, out_dir, domain_id, record, launch_file):
    """The _Run of `scenario` with its folder claimed, or the RunResult of a run refused
    before anything started (a bad domain or discovery setting, a launch file or an
    executable that cannot be used, a folder that cannot be claimed)."""
    runner = scenario.runner
    name = scenario.name
    record = bool(runner['record']) if record is None else record
    run_dir = os.path.abspath(os.path.join(out_dir, name))
    try:
        domain_id = isolation.parse_domain_id(domain_id)
        discovery = isolation.discovery_choice(os.environ)
    except isolation.Refused as error:
        return RunResult(name, 'refused', str(error), run_dir)
    bag_dir = os.path.join(run_dir, 'bag')
    # The runner's own addition to the run: its output folder (and, below, the domain).
    # The rest (the plant stops at the path's end or the duration, at that instant, and
    # exits; the start gates) the launch file says, from launch_arguments.
    scenario.sections.setdefault('recorder', {})['output'] = bag_dir
    # The plant that ends by itself (exit_at_end) lives until its last status has reached
    # this runner and the recorder (a run of a few steps can end before either matched).
    scenario.sections.setdefault('plant', {})['end_readers'] = 1 + int(record)
    params_file = os.path.join(run_dir, 'scenario.yaml')
    launch_file = launch_file or launch_file_path()
    try:
        nodes = read_launch_file(launch_file, launch_arguments(scenario, params_file, record))
        for node in nodes:   # every executable found before any is started
            try:
                check_launchable(node, written=(params_file,))
            except LookupError as error:
                raise LookupError(f'{launch_file}: {error}') from None
    except (ValueError, LookupError) as error:
        return RunResult(name, 'refused', one_line(f'launch file: {error}'), run_dir)
    try:
        # Held until the run ends (or this process): before anything is written there, so
        # that nothing of another run in this folder is touched.
        folder_lock = isolation.claim_folder(run_dir)
    except isolation.Refused as error:
        return RunResult(name, 'refused', str(error), run_dir)
    return _Run(name, run_dir, bag_dir, params_file, nodes, record, discovery, domain_id,
                folder_lock, RunResult(name, 'startup', '', run_dir, bag_dir if record else ''))


def _catch_stop_signals(interrupted):
    """SIGINT, SIGTERM and SIGHUP (the terminal closed) noted in `interrupted`: each stops
    the run. Returns the handlers they replaced."""
    terminals = [fd for fd in (1, 2) if os.isatty(fd)]

    def on_signal(signum, _frame):
        interrupted.append(signum)
        if signum == signal.SIGHUP:
            _leave_terminal(terminals)

    return {s: signal.signal(s, on_signal)
            for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}


def _start_and_watch(run, scenario, domain_range, progress, stream, domain_source):
    """Claim a domain, write the run's scenario, start the graph's nodes and watch the run
    to its end (run.result). isolation.Refused when the domain or the file cannot be had."""
    domain_range = domain_range or isolation.parse_domain_range(isolation.DEFAULT_AUTO_RANGE)
    run.supervisor, run.domain_lock, domain_id = _own_domain(
        scenario, run.domain_id, domain_range, run.run_dir, run.interrupted, progress,
        stream, domain_source, run.discovery)
    run.result.domain_id = domain_id
    try:   # the run's first file, once nothing can refuse it any more
        scenario.write(run.params_file)
    except OSError as error:
        raise isolation.Refused(f'{run.params_file}: cannot be written: '
                                f'{error.strerror}') from None
    stream.open_log(os.path.join(run.run_dir, 'logs', RUNNER_LOG))
    run.wall0 = time.monotonic()   # discovery time is not the graph's start-up time
    env = ros_environment(domain_id, log_dir=os.path.join(run.run_dir, 'ros-log'),
                          discovery=run.discovery[0])
    env[PARAMETER_SERVICES_ENV] = '1' if scenario.runner['parameter_services'] else '0'
    if run.record:
        shutil.rmtree(run.bag_dir, ignore_errors=True)
    values_dir = os.path.join(run.run_dir, 'launch')
    try:   # a node's log or values file that cannot be written: a full disk, say
        run.launcher = Launcher(env, os.path.join(run.run_dir, 'logs'))
        for node in run.nodes if not run.interrupted else ():  # a signal while discovering
            run.procs[node.name] = run.launcher.start_launched(
                node, lambda n, values: write_values_file(values_dir, n, values))
    except OSError as error:
        run.result.status = 'startup'
        run.result.message = f'the graph could not be started: {os_error_text(error)}'
        return
    run.result = _watch(run.supervisor, run.launcher, run.procs, scenario.runner, run.result,
                        run.interrupted, progress, stream, run.wall0, run.cpu_at_exit)


def _stop(run, started):
    """The end of a run, however it went: its phases timed, the last instant answered and
    every node's status heard (a run that ended as planned), the nodes stopped stage by
    stage (the recorder last, given time to write its bag), the locks released."""
    result, supervisor = run.result, run.supervisor
    result.wall_time = time.monotonic() - run.wall0
    run.stepped = time.time()
    if supervisor is not None and supervisor.first_step_wall is not None:
        result.startup_time = supervisor.first_step_wall - started
        result.stepping_time = run.stepped - supervisor.first_step_wall
    result.cpu_seconds = {**run.cpu_at_exit, **_cpu_seconds(run.procs)}
    # complete / duration: the plant stopped advancing at that instant by itself; it
    # goes with the nodes between once they have answered that instant (else a
    # node stopped first leaves the instant unanswered, and the autopilot's last
    # safe command stands for it: the bag would depend on the timing).
    if result.ok and supervisor is not None:
        last_ns = (supervisor.completion_ns if result.status == 'complete'
                   else int(round(supervisor.sim_time * 1e9)))
        supervisor.wait_for_answer(last_ns, ANSWER_WAIT)
        # Every node's health once at least (the periodic /diagnostics, every
        # health_period wall s): a run at x30 can be over before the first reached
        # us; the final ones, sent as the nodes stop, then bring the last counts.
        supervisor.wait_for_statuses(GRAPH_STATUSES, STATUS_WAIT)
    for stage in stop_stages(list(run.procs), plant_stopped=result.ok):
        if stage == [RECORDER]:
            # The recorder finalizes the bag on SIGINT; time to write the summary.
            run.recorder_code = run.launcher.stop(run.procs[RECORDER], timeout=30.0)
        else:
            run.launcher.stop_together([run.procs[n] for n in stage])
    if run.launcher is not None:
        run.launcher.stop_all()
    if supervisor is not None:
        supervisor.spin(0.2)   # the nodes' last statuses, sent as they stopped
        result.statuses = dict(supervisor.statuses)
        # The run's length is the plant's last status (its bag and log say the same),
        # not the status that happened to be the newest when the end was seen.
        if supervisor.steps:
            result.sim_time, result.steps, result.missed_deadlines = (
                supervisor.sim_time, supervisor.steps, supervisor.missed)
        supervisor.close()
    for lock in (run.domain_lock, run.folder_lock):
        if lock is not None:
            lock.release()
    if result.status == 'refused':
        run.folder_lock.abandon()   # nothing of a refused run is left in its folder


def judge(result, scenario, progress=None):
    """The verdict on a run that ended as planned (complete, duration): incomplete when
    its bag ends before the scenario's end, degraded, with the reasons, when the nodes'
    last statuses or the bag say it did not happen as configured (auv_bringup.verdict;
    the bag read in one pass, `progress`: a stream for the lines of a long bag)."""
    if not result.ok:
        return
    period = scenario.node('plant')['control_period']
    found = verdict.Verdict(reasons=verdict.reasons(result.statuses))
    if result.bag_dir:
        end = (float(scenario.runner['duration']), bool(scenario.runner['stop_at_path_end']))
        try:
            content = verdict.bag_content(result.bag_dir, period=period,  # the MCAP
                                          progress=progress)
            found = verdict.judge_content(result.bag_dir, content, result.statuses, end,
                                          period)
        except (ValueError, OSError) as error:
            found.reasons.append(f'{result.bag_dir}: the recording cannot be checked: '
                                 f'{error}')
    result.reasons += found.reasons
    if found.incomplete or result.reasons:
        result.ended = result.status
        result.status = 'incomplete' if found.incomplete else 'degraded'
        said = verdict.Verdict(found.incomplete, result.reasons).line
        result.message = f'{result.message}; {said}'


def _own_domain(scenario, domain_id, domain_range, run_dir, interrupted, progress, stream,
                domain_source, discovery):
    """The runner's Supervisor on a domain that is the run's own, its lock and the
    domain id (isolation.own_domain); Refused when there is none. `discovery`: (the
    discovery range, where it came from)."""
    # The runner's participant discovers as the nodes do (ros_environment).
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery[0]
    end_band = scenario.node('path')['target.end_band']
    period_ns = seconds_to_ns(scenario.node('plant')['control_period'])
    supervisor, lock, chosen = isolation.own_domain(
        domain_id, domain_range, float(scenario.runner['discovery_time']), run_dir,
        lambda d: Supervisor(d, end_band, period_ns), interrupted=lambda: bool(interrupted))
    if progress:
        source = domain_source or (isolation.AUTO if domain_id == isolation.AUTO
                                   else '--domain-id')
        stream.write(f'{scenario.name}: ROS_DOMAIN_ID {chosen} ({source}), '
                     f'ROS_AUTOMATIC_DISCOVERY_RANGE {discovery[0]} ({discovery[1]}), '
                     f'output {run_dir}\n')
        stream.flush()
    return supervisor, lock, chosen


RUNNER_LOG = 'runner.log'   # the runner's own lines, in <run folder>/logs/ beside the nodes'


class RunOutput:
    """Where the runner's lines go: the console (`console`, stdout as a rule) and, once
    the run has its folder (`open_log`), the run's log file <run folder>/logs/runner.log,
    which gets every line but the progress (the status last). A console that is gone (a
    closed pipe: `... | head -1`, EPIPE; a hung-up terminal, EIO) ends nothing: its file
    descriptor goes to /dev/null (so that no later write there fails either), the log
    says so, and the run goes on as configured, its lines in the log."""

    def __init__(self, console):
        self.console = console
        self.log = None
        self.pending = []   # the lines before the log is open (a refused run has none)
        self.gone = ''      # why the console is gone ('' while it is there)
        self.log_failed = ''  # why the log cannot be written (a full disk; '' while it can)
        self.path = ''

    def open_log(self, path):
        """Open the run's log and write the lines said so far; a log that cannot be
        written (a full disk, a read-only folder) is said once on the console and the
        run goes on without it."""
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            self.log = open(path, 'w', encoding='utf-8')
        except OSError as error:
            self._log_failed(path, error)
            return
        self.path = path
        for text in self.pending:
            self._to_log(text)
        self.pending = []
        self._flush_log()

    def close_log(self):
        log = self.log
        if log is not None:
            self._flush_log()
            try:
                log.close()
            except OSError:
                pass   # the failed write is said by _flush_log
            self.log = None

    def _log_failed(self, path, error):
        self.log, self.pending = None, []
        self.log_failed = f'{error.strerror or error} (errno {error.errno})'
        self.write(f'{path}: cannot be written: {self.log_failed}; the run goes on, its '
                   f'lines on the console only\n')

    def _to_log(self, text):
        if self.log is not None:
            try:
                self.log.write(text)
            except OSError as error:
                self._log_failed(self.path, error)
        elif not self.log_failed:
            self.pending.append(text)

    def _flush_log(self):
        if self.log is not None:
            try:
                self.log.flush()
            except OSError as error:
                self._log_failed(self.path, error)

    def _console_failed(self, error):
        self.gone = f'{error.strerror or error} (errno {error.errno})'
        leave_console(self.console)
        self._to_log(f'console gone: a write failed: {self.gone}; the run goes on, its '
                     f'lines are in this log\n')

    def write(self, text):
        if not self.gone:
            try:
                self.console.write(text)
            except OSError as error:
                self._console_failed(error)
        if text.strip() and not text.startswith('\r'):   # not the progress
            self._to_log(text)

    def flush(self):
        if not self.gone:
            try:
                self.console.flush()
            except OSError as error:
                self._console_failed(error)
        self._flush_log()


def leave_console(console):
    """A console stream whose reader is gone (EPIPE, EIO): its file descriptor goes to
    /dev/null, so that what is still buffered and every later write (Python's own flush
    at exit included) succeed without a word; a stream without one (a StringIO) stays."""
    try:
        fd = console.fileno()
    except (AttributeError, OSError, ValueError):
        return
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, fd)
    os.close(null)


def say(text, console=None):
    """print() to `console` (default stdout) that a closed console does not end
    (leave_console)."""
    console = console or sys.stdout
    try:
        print(text, file=console, flush=True)
    except OSError:
        leave_console(console)


def _leave_terminal(fds):
    """After SIGHUP: the file descriptors `fds` that were a terminal (now hung up: a
    write fails with EIO) go to /dev/null, so that the run's orderly stop is not cut
    short by printing its progress and verdict to a terminal that is gone."""
    if not fds:
        return
    null = os.open(os.devnull, os.O_WRONLY)
    for fd in fds:
        os.dup2(null, fd)
    os.close(null)


def os_error_text(error):
    """An OSError in one line: '<file>: <what>' (No space left on device, ...)."""
    what = error.strerror or str(error)
    return one_line(f'{error.filename}: {what}' if error.filename else what)


def one_line(text):
    """`text` on one line (an error from a library may hold line breaks)."""
    return ' '.join(str(text).split())


def _refused(result, progress, stream):
    if progress:
        stream.write(f'{result.name}: refused: {result.message}\n')
        stream.flush()
    return result


def repair_bag(bag_dir, recorder_code, recorder_log=''):
    """After a recorder that did not finish its bag (killed, crashed): rebuild the bag's
    metadata (and a complete MCAP from what was flushed) with auv_bag.reindex, so the
    folder reads as a rosbag2 bag. Returns what was done ('' when the bag was closed).
    Nothing is written into a bag the recorder could not write (WRITE_FAILED_EXIT: a
    full disk, a file-size limit, an immutable folder; its log's line says why) nor
    into a folder whose disk has not room for the rewrite: the note names the command
    that repairs it into another folder."""
    finished = os.path.exists(os.path.join(bag_dir, 'metadata.yaml'))
    if recorder_code == 0 and finished:
        return ''
    if not os.path.isdir(bag_dir):
        return f'no bag at {bag_dir} (the recorder ended before creating it)'
    if recorder_code == WRITE_FAILED_EXIT:
        why = recorder_not_written(recorder_log) or 'a write failed'
        return (f'the bag could not be written ({why}); nothing more was written into its '
                f'folder: repair it into another one: {repair_command(bag_dir)}')
    short = room_for(bag_dir)
    if short:
        return (f'the bag was not reindexed in place ({short}): repair it into a folder '
                f'on a disk with room: {repair_command(bag_dir)}')
    try:
        metadata, rewritten, found = reindex(bag_dir)
    except (ValueError, OSError) as error:
        return (f'the bag could not be reindexed: {one_line(error)}; repair it elsewhere: '
                f'{repair_command(bag_dir)}')
    return (f'bag reindexed: {metadata["message_count"]} messages kept'
            + (f' (MCAP rewritten; the original ended with {found.error or "no summary"})'
               if rewritten else ''))


def recorder_not_written(log_path):
    """What the recorder's log says stopped its bag (its NOT_WRITTEN line: the failed
    write, after 'bag not written: <folder>: '), '' if it says nothing of it."""
    try:
        with open(log_path, encoding='utf-8', errors='replace') as stream:
            lines = [line for line in stream if NOT_WRITTEN in line]
    except OSError:
        return ''
    if not lines:
        return ''
    text = lines[-1].split(NOT_WRITTEN, 1)[1].strip()
    return text.split(': ', 1)[1].split(';', 1)[0] if ': ' in text else text


def _cpu_seconds(procs):
    """CPU time (user + system, s) each running node process has used so far."""
    seconds = {}
    for name, proc in procs.items():
        try:
            times = psutil.Process(proc.popen.pid).cpu_times()
            seconds[name] = times.user + times.system
        except psutil.Error:
            pass
    return seconds


def _ended(procs, cpu):
    """Note in `cpu` ({name: CPU s}) the CPU time of each process of `procs` that has
    ended and is not reaped yet (a zombie still has its times; poll() reaps it)."""
    for name, proc in procs.items():
        if proc.popen.returncode is not None or name in cpu:
            continue
        try:
            info = os.waitid(os.P_PID, proc.popen.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        except ChildProcessError:
            continue
        if info is not None:
            try:
                times = psutil.Process(proc.popen.pid).cpu_times()
                cpu[name] = times.user + times.system
            except psutil.Error:
                pass


def _watch(sup, launcher, procs, runner, result, interrupted, progress, stream, wall0,
           cpu_at_exit):
    """Follow the run until it ends: complete, its duration over, a node died, a second
    publisher, a stop signal, no first step or a stall; returns the result so set."""
    duration = float(runner['duration'])
    last_print = 0.0
    last_check = time.monotonic()

    def ending():
        return (sup.complete and runner['stop_at_path_end']) or sup.sim_time >= duration - 1e-9

    while True:
        sup.spin(0.05)
        now = time.monotonic()
        result.sim_time, result.steps, result.missed_deadlines = sup.sim_time, sup.steps, sup.missed
        result.path_fraction = sup.s / sup.length if sup.length > 0 else 0.0
        # Every CHECK_PERIOD_S, and once more before a verdict of success.
        if ending() or now - last_check >= CHECK_PERIOD_S:
            last_check = now
            if _second_publisher(sup, result):
                return result
        _ended(procs, cpu_at_exit)
        plant = procs.get(PLANT)
        if plant is not None and plant.poll() == 0 and not ending():
            # The plant exits by itself once it has stopped advancing (exit_at_end, the
            # launch file's): at the path's end or the duration. Its last status and
            # the path's completion are on their way.
            sup.spin_until(ending, END_WAIT)
            result.sim_time, result.steps = sup.sim_time, sup.steps
            if ending() and _second_publisher(sup, result):
                return result
        if _ended_run(sup, procs, runner, result, interrupted, ending(), now - wall0):
            return result
        if progress and now - last_print >= float(runner['progress_period']):
            last_print = now
            wall = now - wall0
            rtf = sup.sim_time / wall if wall > 0 else 0.0
            stream.write(f'\r{runner["name"]}: t = {sup.sim_time:6.1f} / {duration:.0f} s  '
                         f'path {100.0 * result.path_fraction:5.1f} %  '
                         f'x{rtf:5.1f} real time  missed {sup.missed}   ')
            stream.flush()


def _second_publisher(sup, result):
    """Whether a topic of the graph has a second publisher (then the result says so,
    naming it once the graph knows its node)."""
    found = sup.second_publishers()
    deadline = time.monotonic() + NAME_WAIT_S
    while found and names_unknown(found) and time.monotonic() < deadline:
        sup.spin(0.1)   # the run fails either way; wait so that it names the intruder
        found = sup.second_publishers() or found
    if found:
        result.status = 'second_publisher'
        result.message = (f'{describe(found)} (another graph or process on '
                          f'ROS_DOMAIN_ID {result.domain_id})')
    return bool(found)


def _ended_run(sup, procs, runner, result, interrupted, ending, wall):
    """Whether the run has ended (a node died, a stop signal, the path complete, the
    duration over, no first step within startup_timeout, a stall); if so `result` says
    how. `ending`: the plant has reached its end; `wall`: s since the graph started."""
    dead = [(n, p) for n, p in procs.items() if p.poll() is not None
            and not (n == PLANT and p.poll() == 0 and ending)]
    if dead:
        result.died = [(n, p.describe_exit()) for n, p in dead]
        result.status = 'node_died'
        result.message = '; '.join(f'node {n} {how} (log: {procs[n].log_path})'
                                   for n, how in result.died)
    elif interrupted:
        result.status = 'interrupted'
        result.message = f'stopped by {signal.Signals(interrupted[0]).name}'
    else:
        return _ended_on_the_way(sup, procs, runner, result, wall)
    return True


def _ended_on_the_way(sup, procs, runner, result, wall):
    """_ended_run's cases of a graph that is alive: the path complete (with
    stop_at_path_end), the duration over, no first step, a stall."""
    duration = float(runner['duration'])
    if sup.complete:
        result.path_fraction = 1.0
    if sup.complete and runner['stop_at_path_end']:
        _, result.vehicle_at_end, text = end_report(sup.end_distance, sup.end_band)
        result.status = 'complete'
        # path/complete: the vehicle in the end band, or target.end_timeout over
        ended = 'path complete' if result.vehicle_at_end else 'path ended (target.end_timeout)'
        result.message = f'{ended} at t = {sup.completion_ns * 1e-9:.1f} s: {text}'
    elif sup.sim_time >= duration - 1e-9:
        result.status = 'duration'
        result.message = f'scenario time {duration:.1f} s over'
    elif sup.last_step_wall is None and wall > float(runner['startup_timeout']):
        result.status = 'startup'
        result.message = f'the graph took no step within {runner["startup_timeout"]} s'
    elif (sup.last_step_wall is not None
          and time.monotonic() - sup.last_step_wall > float(runner['stall_timeout'])):
        result.status = 'stalled'
        result.message = (f'no step for {runner["stall_timeout"]} s at t = '
                          f'{sup.sim_time:.1f} s: {sup.holder(procs)}')
    else:
        return False
    return True


# psutil's states of a process that does not run (and will not by itself).
NOT_RUNNING = {'stopped': 'stopped (process state T: SIGSTOP or a terminal\'s job control)',
               'tracing-stop': 'stopped by a tracer (a debugger)',
               'zombie': 'a zombie (its process ended)', 'dead': 'dead'}


def _process_state(proc):
    """Why a started node's process does not run ('' : it runs, or sleeps as it should)."""
    try:
        return NOT_RUNNING.get(psutil.Process(proc.popen.pid).status(), '')
    except psutil.Error:
        return 'gone'


def _process_start():
    """time.time() at which this process started (what a user's wait counts from): its
    start in clock ticks since boot (/proc/self/stat; psutil's create_time adds a boot
    time rounded to the second), else now."""
    try:
        with open('/proc/self/stat', encoding='ascii') as stream:
            ticks = int(stream.read().rsplit(')', 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return time.time()
    age = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf('SC_CLK_TCK')
    return time.time() - age


DEFAULT_OUT = 'runs/latest'   # without --out and --name (make run's folder)
DEFAULT_NAMED_OUT = 'runs'    # without --out, with --name: runs/<name>/


def main(argv=None):
    parser = CommandLineParser(description(__doc__), prog='python -m auv_bringup.run')
    parser.add_argument('--name', help='run name (default: runner.name of the scenario)')
    parser.add_argument('--out', help='output folder; the run goes to OUT/NAME/ (default '
                        'runs/latest, where `make run` writes; with --name: runs, so '
                        'runs/NAME/ and never beside `make run`\'s runs)')
    add_domain_arguments(parser)
    parser.add_argument('--no-record', action='store_true', help='do not record a bag')
    parser.add_argument('--launch-file', help='the launch file that starts the graph '
                        "(default: auv_bringup's launch/path_following.launch.xml)")
    args = parser.parse_args(argv)
    try:
        domain_id, domain_range, domain_source = domain_arguments(args)
    except isolation.Refused as error:
        say(f'error: {error}', sys.stderr)
        return 2
    try:
        scenario = load_from_command_line(args.scenario, args.name)
    except OSError:   # its one line could not be printed (a closed stderr): still refused
        leave_console(sys.stderr)
        return 2
    if scenario is None:
        return 2
    out = args.out or (DEFAULT_NAMED_OUT if args.name else DEFAULT_OUT)
    if not args.out and not args.name:   # runs/latest/NAME: said when a run is replaced
        note = isolation.replacing_note(os.path.abspath(os.path.join(out, scenario.name)))
        if note:
            say(note)
    result = run_scenario(scenario, out, domain_id,
                          record=False if args.no_record else None, domain_range=domain_range,
                          started=_process_start(), launch_file=args.launch_file,
                          domain_source=domain_source)
    if result.bag_dir and result.status != 'refused':
        say(f'bag: {result.bag_dir}')
    return result.exit_code


def add_domain_arguments(parser):
    """--domain-id and --domain-range (the runner's and `make run`'s)."""
    parser.add_argument('--domain-id',
                        help=f'ROS_DOMAIN_ID of the graph, 0..{isolation.DOMAIN_MAX}, or '
                             f'{isolation.AUTO}: the first free one of --domain-range '
                             '(default: the environment\'s ROS_DOMAIN_ID when set, else '
                             f'{isolation.AUTO}). The graph discovers the environment\'s '
                             'ROS_AUTOMATIC_DISCOVERY_RANGE, LOCALHOST when unset')
    parser.add_argument('--domain-range', default=isolation.DEFAULT_AUTO_RANGE,
                        help='BASE:SPAN, the domains BASE..BASE+SPAN-1 that --domain-id '
                             f'{isolation.AUTO} tries (default {isolation.DEFAULT_AUTO_RANGE})')


def domain_arguments(args):
    """(domain id or AUTO, (base, span), where the domain came from) of the parsed
    arguments and the environment (isolation.domain_choice); Refused in one line."""
    try:
        domain_range = isolation.parse_domain_range(args.domain_range)
    except ValueError as error:
        raise isolation.Refused(str(error)) from None
    domain_id, source = isolation.domain_choice(args.domain_id, os.environ)
    isolation.discovery_choice(os.environ)   # refused here, before anything, when wrong
    return domain_id, domain_range, source


if __name__ == '__main__':
    sys.exit(main())
