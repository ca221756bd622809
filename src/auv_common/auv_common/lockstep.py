"""The input side of a node on the graph's lockstep protocol (the ROS shell around
auv_common.sync.StampSync), shared by the path, guidance and autopilot nodes, and the
nodes' health on /diagnostics (`Health`).

Each input is a subscription whose messages a reader turns into core values (ValueError
for a bad message). When the inputs of a new instant t_k are matched (all stamped t_k in
``exact`` mode), `compute(stamp_ns, dt, values)` runs once, with dt = t_k - t_{k-1} (0 on
the first instant), and returns the instant's outputs as (publisher, message) pairs,
which are published. A message not newer than the last instant is not computed again; if
it is the trigger of that same instant (the plant re-sends t_0 until the graph answers)
the last outputs are published again, so that an output sent before its subscriber was
discovered is not lost for good.

Faults (docs/faults.md): a message the reader rejects (non-finite, wrong frame, missing
field), a message refused for its stamp (auv_common.stamps: *stale*, stamped before the
last instant computed, in ``latest`` mode for a non-trigger input before the newest of
that input; or *ahead*, more than `max_stamp_jump` s after the node's time) and an
instant whose computation raises ValueError are not acted on: they are logged (a stamp
refusal once per input and kind), counted and handed to
`on_fault(name, stamp_ns, reason)`. The next instant computed is handed to
`on_recover(stamp_ns)`. With `freeze_after_fault` that instant is computed with dt = 0:
the integrated states stay where the last good instant left them instead of being
advanced across the faulty spell.

On a vehicle's driver (``latest`` mode, docs/faults.md "The driver's graph") the inputs
are also watched for life (`auv_common.input_watch`): each input that has not come
within its bound (`inputs.timeout.<input>`), or whose value has stood still for
`inputs.frozen_time`, is named once per episode (log WARN, `on_inputs`), and named again
when it comes back. A repeat of the trigger is not answered there (in lockstep it is: the
plant's t_0 re-sends), so a driver re-sending a held message never makes a node re-send a
law command. An instant answered later than one control period behind its stamp is
overload, also named once per episode with the lag; a stamp more than `max_stamp_jump`
behind the node's clock is refused like one ahead. A run of refused or rejected messages
of one input is logged once when it starts, then summarised (count and span) when that
input is good again.
"""

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration

from auv_common import interfaces
from auv_common.input_watch import ALIVE, InputWatch, fingerprint
from auv_common.ros_io import (create_publisher, create_subscription, input_qos, ns_to_stamp,
                               seconds_to_ns, stamp_to_ns, wire_reader)
from auv_common.schema import POSITIVE, Schema, Spec
from auv_common.stamps import AHEAD, NEW, REPEAT, classify_stamp, refusal_text
from auv_common.sync import StampSync

INPUT_TIMEOUT = 'inputs.timeout.'
FROZEN_TIME = 'inputs.frozen_time'
LAG_SETTLE_NS = 1_000_000_000   # an overload episode ends after 1 s of answers in time


# The parameters of a node's Health and of its inputs' stamps (every lockstep node).
HEALTH = Schema({
    'health_period': Spec('wall time between periodic /diagnostics (also sent on every '
                          'fault)', 's', **POSITIVE),
    'max_stamp_jump': Spec("how far an input's stamp may be ahead of the node's time (its "
                           'last instant, its clock) before the input is refused', 's',
                           **POSITIVE),
})


def input_parameters(names):
    """The Schema of the life watch of inputs `names` (latest mode), and of the control
    period it polls at and judges overload by."""
    table = {f'{INPUT_TIMEOUT}{name}': Spec(f'latest mode: wall time without a fresh {name} '
                                            'message (a newer stamp) before it is named '
                                            'stale (the autopilot: the safe state)', 's',
                                            **POSITIVE) for name in names}
    table[FROZEN_TIME] = Spec('latest mode: wall time an input may carry bitwise the same '
                              'value before it is named frozen and treated as missing (0: '
                              'never)', 's', low=0.0)
    table['control_period'] = Spec('control period of the graph (latest mode: how often the '
                                   'inputs are watched; an answer later than this is '
                                   'overload)', 's', **POSITIVE)
    return Schema(table)


def input_bounds(values):
    """({input: timeout s}, frozen_time s) from a node's parameter values."""
    return ({k[len(INPUT_TIMEOUT):]: float(v) for k, v in values.items()
             if k.startswith(INPUT_TIMEOUT)}, float(values.get(FROZEN_TIME, 0.0)))


class Episodes:
    """Runs of one kind of event (refused messages of an input, late answers): the first
    of a run is told, the rest counted, and `end` gives the summary of the run."""

    def __init__(self):
        self.runs = {}    # key -> [count, first stamp ns, last stamp ns, worst, last text]

    def note(self, key, stamp_ns, text='', worst=0.0):
        """Count one event; True when it starts a run (tell it)."""
        run = self.runs.get(key)
        if run is None:
            self.runs[key] = [1, stamp_ns, stamp_ns, worst, text]
            return True
        run[0] += 1
        run[2] = stamp_ns
        run[3] = max(run[3], worst)
        run[4] = text or run[4]
        return False

    def end(self, key):
        """(count, first ns, last ns, worst, last text) of the run of `key` that has just
        ended, or None when there was none."""
        run = self.runs.pop(key, None)
        return None if run is None else tuple(run)

    def keys_of(self, name):
        return [key for key in self.runs if key[0] == name]

LEVEL_NAMES = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN',
               DiagnosticStatus.ERROR: 'ERROR', DiagnosticStatus.STALE: 'STALE'}


class LockstepInputs:
    """Subscribes a node's inputs and runs its computation once per instant."""

    def __init__(self, node, inputs, trigger, mode, compute, max_jump, on_fault=None,
                 on_recover=None, freeze_after_fault=False, gate=None):
        """`inputs`: sequence of (name, topic, message class, reader) with `topic` an
        auv_common.interfaces.Topic; `compute(stamp_ns, dt, values)` returns a list of
        (publisher, message), or None when the instant could not be computed;
        `max_jump`: how far (s) a stamp may be ahead of the node's time (the parameter
        max_stamp_jump); `gate`: an auv_common.answer_gate.AnswerGate that holds the
        odometry subscription until the recorder's subscriptions have matched."""
        self.node = node
        self.set_max_jump(max_jump)
        self.sim_clock = bool(node.get_parameter('use_sim_time').value)
        self.refused_stamps = 0    # messages refused for their stamp (backwards or ahead)
        self.sync = StampSync(tuple(name for name, *_ in inputs), trigger, mode)
        self.compute = compute
        self.on_fault = on_fault
        self.on_recover = on_recover
        self.freeze_after_fault = freeze_after_fault
        self.last_ns = None        # last instant computed
        self.last_outputs = []
        self.newest_ns = {}        # input name -> newest stamp of a message read from it
        self.faulted = False       # a fault since the last instant computed
        self.faults = 0            # messages or instants not acted on, in all
        self.last_fault = ''
        self.refusals = Episodes()  # runs of refused / rejected messages, per input
        self.latest = mode == 'latest'
        self.labels = {name: _resolved(node, topic.name) for name, topic, *_ in inputs}
        # The life of the inputs (latest mode): told to on_inputs(changes) once per episode.
        self.on_inputs = None
        self.watch = None
        self.lag = Episodes()       # answers later than a control period behind the input
        if self.latest:
            self._start_watch([name for name, *_ in inputs])
        for name, topic, msg_type, reader in inputs:
            self._subscribe(name, topic, msg_type, reader, mode, gate)

    def _start_watch(self, names):
        """Latest mode: the life watch of inputs `names` (their bounds from the node's
        parameters) and its timer, every control period on the steady clock."""
        values = self.node.parameter_values
        timeouts, frozen = input_bounds(values)
        self.lag_bound_ns = seconds_to_ns(values['control_period'])
        self.watch = InputWatch({name: timeouts[name] for name in names}, frozen, self.labels)
        self.started = time.monotonic()
        self.idle_told = False
        self.watch_timer = self.node.create_timer(
            float(values['control_period']), self.poll_inputs,
            clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _subscribe(self, name, topic, msg_type, reader, mode, gate):
        """The subscription of input `name` (the odometry's once `gate` opens, if any)."""
        # Raw where auv_common.cdr reads the type: rclpy's message objects cost more
        # than the node's work for the input (make bench).
        from_wire = wire_reader(msg_type)
        if from_wire is None:
            def callback(msg):
                self.on_message(name, msg, reader)
        else:
            def callback(data):
                try:
                    msg = from_wire(data)
                except ValueError as error:
                    self.node.get_logger().error(f'{topic.name}: message not readable, '
                                                 f'ignored: {error}')
                    return
                self.on_message(name, msg, reader)

        def subscribe():
            create_subscription(self.node, topic.name, msg_type, callback,
                                input_qos(topic, mode), raw=from_wire is not None)
        if gate is not None and topic == interfaces.ODOMETRY:
            gate.when_open(subscribe)
        else:
            subscribe()

    def set_max_jump(self, seconds):
        """A new bound (s, max_stamp_jump) from the next message on."""
        self.max_jump_ns = seconds_to_ns(seconds)

    def set_bounds(self, values):
        """The life watch's bounds from the node's parameter `values` (latest mode)."""
        if self.watch is not None:
            timeouts, frozen = input_bounds(values)
            self.watch.set_bounds({k: v for k, v in timeouts.items()
                                   if k in self.watch.timeouts}, frozen)
            self.lag_bound_ns = seconds_to_ns(values['control_period'])

    def poll_inputs(self):
        """Latest mode, every control period: name each input that went missing, stale
        or frozen, or came back (once per episode), and hand the changes to on_inputs."""
        self.set_bounds(self.node.parameter_values)   # a dynamic change, from now on
        now = time.monotonic()
        if self.watch.start is None:
            if not self.idle_told and now - self.started > min(self.watch.timeouts.values()):
                self.idle_told = True
                self.node.get_logger().info(
                    f'waiting for the driver: nothing received yet on '
                    f'{", ".join(self.labels.values())}')
            return
        changes = self.watch.poll(now)
        log = self.node.get_logger()
        for change in changes:
            # One call site per severity: rclpy refuses a second severity at one site.
            if change.state == ALIVE:
                log.info(change.text)
            else:
                log.warning(change.text)
        if changes and self.on_inputs is not None:
            self.on_inputs(changes)

    def inputs_alive(self, since=None):
        """Latest mode: whether every input is alive (and, with `since`, a monotonic
        time, has had a fresh message after it). Always True in lockstep."""
        if self.watch is None:
            return True
        now = time.monotonic()
        return all(self.watch.state(name, now) == ALIVE
                   and (since is None or self.watch.fresh_since(name, since))
                   for name in self.watch.timeouts)

    def missing_inputs(self):
        """The inputs of which no message was read yet (their topics)."""
        return [self.labels[name] for name in self.labels if name not in self.newest_ns]

    def last_of(self, name):
        """The stamp a new message of input `name` must be after: the last instant
        computed (for a non-trigger input in ``latest`` mode, its newest message)."""
        if self.sync.mode == 'latest' and name != self.sync.trigger:
            return self.newest_ns.get(name)
        return self.sync.last_done_ns

    def reference_ns(self):
        """The newest time the node knows, that an input may be at most max_jump ahead
        of: ``exact``: the last instant computed (before the first, the node's clock if
        it runs on /clock and has received one); ``latest``: the node's clock (wall or
        /clock), before it runs the newest message received."""
        if self.sync.mode == 'latest':
            now = self.node.get_clock().now().nanoseconds
            return now if now > 0 else max(self.newest_ns.values(), default=None)
        done = self.sync.last_done_ns
        if done is None and self.sim_clock:
            now = self.node.get_clock().now().nanoseconds
            return now if now > 0 else None
        return done

    def classify(self, name, stamp_ns):
        """(kind, last, reference) of a message stamped `stamp_ns` on input `name`
        (auv_common.stamps.classify_stamp). In ``exact`` mode a stamp ahead of the
        last instant is also measured against the node's /clock (a replay played
        faster than the node keeps up), looked up only then."""
        last = self.last_of(name)
        reference = self.reference_ns()
        behind = None
        if self.latest and self.node.get_clock().now().nanoseconds > 0:
            behind = self.max_jump_ns   # the reference is the node's clock
        kind = classify_stamp(stamp_ns, last, reference, self.max_jump_ns, behind)
        if kind == AHEAD and self.sync.mode == 'exact' and self.sim_clock:
            now = self.node.get_clock().now().nanoseconds
            if now > reference:
                reference = now
                kind = classify_stamp(stamp_ns, last, reference, self.max_jump_ns)
        return kind, last, reference

    def on_message(self, name, msg, reader):
        stamp_ns = stamp_to_ns(msg.header.stamp)
        kind, last, reference = self.classify(name, stamp_ns)
        if kind != NEW:
            if kind == REPEAT:
                # Lockstep: the plant re-sends t_0 until the graph answers. A driver's
                # repeat is a held message: never answered again.
                if (not self.latest and name == self.sync.trigger
                        and stamp_ns == self.sync.last_done_ns):
                    self.publish(self.last_outputs)
                return
            self.refused_stamps += 1
            text = refusal_text(kind, stamp_ns, last, reference, self.max_jump_ns)
            first = self.refusals.note((name, kind), stamp_ns, text)
            # A stamp ahead stands for no instant: the fault is about the node's time.
            self.fault(name, stamp_ns, text,
                       about_ns=reference if kind == AHEAD else stamp_ns,
                       log=first, once=True)
            return
        try:
            value = reader(msg)
        except ValueError as error:
            text = f'rejected: {error}'
            self.fault(name, stamp_ns, text,
                       log=self.refusals.note((name, 'rejected'), stamp_ns, text), once=True)
            return
        self._end_refusals(name, stamp_ns)
        if self.watch is not None:
            self.watch.fresh(name, time.monotonic(), fingerprint(value))
        self.newest_ns[name] = stamp_ns
        ready = self.sync.put(name, stamp_ns, value)
        if ready is None:
            return
        stamp_ns, values = ready
        dt = 0.0 if self.last_ns is None else (stamp_ns - self.last_ns) * 1e-9
        if self.faulted and self.freeze_after_fault:
            dt = 0.0
        try:
            outputs = self.compute(stamp_ns, dt, values)
        except ValueError as error:
            self.fault(None, stamp_ns, f'not computed: {error}')
            return
        if outputs is None:
            return
        self.last_ns = stamp_ns
        self.last_outputs = outputs
        self.publish(outputs)
        if self.latest:
            self._watch_lag(stamp_ns)
        if self.faulted:
            self.faulted = False
            self.node.get_logger().info(f'instant {stamp_ns * 1e-9:.3f} s computed: '
                                        f'recovered')
            if self.on_recover is not None:
                self.on_recover(stamp_ns)

    def _end_refusals(self, name, stamp_ns):
        """A good message of input `name`: summarise the runs of its refusals."""
        if not self.refusals.runs:
            return
        for key in self.refusals.keys_of(name):
            count, first, last, _, text = self.refusals.end(key)
            if count > 1:
                what = (f'rejected (last: {text[len("rejected: "):]})' if key[1] == 'rejected'
                        else f'refused for their stamp ({key[1]})')
                self.node.get_logger().warning(
                    f'{self.labels[name]}: {count} messages stamped {first * 1e-9:.3f} s to '
                    f'{last * 1e-9:.3f} s {what}; good again at {stamp_ns * 1e-9:.3f} s')

    def _watch_lag(self, stamp_ns):
        """Latest mode: an answer later than one control period behind its instant's
        stamp (the node's clock against the driver's stamp) is overload: named once per
        episode with the lag, summarised when the node has kept up again for
        LAG_SETTLE_NS of stamps (no pair of lines per late instant on a busy machine)."""
        lag_ns = self.node.get_clock().now().nanoseconds - stamp_ns
        log = self.node.get_logger()
        if lag_ns > self.lag_bound_ns:
            if self.lag.note('lag', stamp_ns, worst=lag_ns * 1e-9):
                log.warning(f'overload: instant {stamp_ns * 1e-9:.3f} s answered '
                            f'{lag_ns * 1e-9:.3f} s after its stamp (bound: one control '
                            f'period, {self.lag_bound_ns * 1e-9:g} s): the node does not '
                            'keep up with its input (or the clocks disagree)')
            return
        run = self.lag.runs.get('lag')
        if run is not None and stamp_ns - run[2] > LAG_SETTLE_NS:
            count, first, last, worst, _ = self.lag.end('lag')
            log.info(f'keeping up again at {stamp_ns * 1e-9:.3f} s: {count} instants '
                     f'answered late from {first * 1e-9:.3f} s to {last * 1e-9:.3f} s, '
                     f'worst {worst:.3f} s')

    def fault(self, name, stamp_ns, reason, about_ns=None, log=True, once=False):
        """A message (of input `name`; None: the instant) stamped `stamp_ns` not acted
        on; `about_ns`: the instant the fault is reported for (default: `stamp_ns`).
        `log` False: counted and reported, not logged (a stamp refusal is logged once
        per input and kind, `once`: the log line says so)."""
        what = f'{name} stamped {stamp_ns * 1e-9:.3f} s' if name else \
            f'instant {stamp_ns * 1e-9:.3f} s'
        text = f'{what} {reason}'
        self.faulted = True
        self.faults += 1
        self.last_fault = text
        if log:
            self.node.get_logger().error(
                text + (f' (further {name} messages refused like this are counted and '
                        'summarised when it is good again)' if once and name else ''))
        if self.on_fault is not None:
            self.on_fault(name, stamp_ns if about_ns is None else about_ns, text)

    @staticmethod
    def publish(outputs):
        for publisher, msg in outputs:
            publisher.publish(msg)


class Health:
    """A node's status on /diagnostics (interfaces.DIAGNOSTICS): one DiagnosticStatus
    named `status_name`, published on every `report` and every `period_s` wall seconds.

    Levels: OK (computing), WARN (inputs rejected, nothing else done), ERROR (the node
    acts on the fault: the autopilot's safe state). `values()` gives the key-value
    pairs of the status (counters) at each publication."""

    def __init__(self, node, status_name, period_s, values=None):
        self.node = node
        self.status_name = status_name
        self.level = DiagnosticStatus.OK
        self.message = 'starting'
        self.values = values or (lambda: {})
        self.last_stamp_ns = None
        self.inputs = None
        self.publisher = create_publisher(node, interfaces.DIAGNOSTICS, DiagnosticArray)
        self.timer = node.create_timer(float(period_s), self.publish,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def set_period(self, period_s):
        """A new period (wall s) of the periodic publication."""
        self.timer.timer_period_ns = int(float(period_s) * 1e9)

    def watch(self, inputs, level=DiagnosticStatus.WARN):
        """Report the faults of a LockstepInputs at `level` and its recovery as OK;
        its counters become the status values."""
        inputs.on_fault = lambda _name, stamp_ns, text: self.report(level, text, stamp_ns)
        inputs.on_recover = lambda stamp_ns: self.report(
            DiagnosticStatus.OK, f'recovered at {stamp_ns * 1e-9:.3f} s', stamp_ns)
        inputs.on_inputs = lambda changes: self.report_inputs(inputs, changes)
        self.values = lambda: input_counters(inputs)
        self.inputs = inputs
        self.message = 'waiting for the first instant'

    def report_inputs(self, inputs, changes):
        """Latest mode: WARN naming the inputs not alive; OK when every one is again."""
        dead = [c.text for c in changes if c.state != ALIVE]
        if dead:
            self.report(DiagnosticStatus.WARN, '; '.join(dead))
        elif inputs.inputs_alive():
            self.report(DiagnosticStatus.OK, 'every input received again')

    def report(self, level, message, stamp_ns=None):
        """Set the status and publish it at once."""
        self.level = level
        self.message = message
        if stamp_ns is not None:
            self.last_stamp_ns = stamp_ns
        self.publish()

    def publish_final(self, timeout_s=1.0):
        """The last status, acknowledged by its subscribers (at most `timeout_s` wall s):
        a run's verdict (auv_bringup.verdict) reads the node's counts however briefly the
        node ran and however it is stopped."""
        self.publish()
        self.publisher.wait_for_all_acked(Duration(seconds=timeout_s))

    def publish(self):
        if (self.level == DiagnosticStatus.OK and self.inputs is not None
                and self.message.startswith('waiting')):
            if self.inputs.last_ns is not None:
                self.message = 'computing'
            else:
                missing = self.inputs.missing_inputs()
                self.message = 'waiting for the first instant' + (
                    f' (nothing received yet on {", ".join(missing)})' if missing else '')
        msg = DiagnosticArray()
        msg.header.stamp = (ns_to_stamp(self.last_stamp_ns) if self.last_stamp_ns is not None
                            else self.node.get_clock().now().to_msg())
        status = DiagnosticStatus()
        status.level = self.level
        status.name = self.status_name
        status.message = self.message
        status.hardware_id = self.node.get_fully_qualified_name()
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in self.values().items()]
        msg.status = [status]
        self.publisher.publish(msg)


def check_health_period(values, source):
    """ConfigError '<source>: <key>: must be ...' unless health_period, max_stamp_jump
    (HEALTH) and every inputs.timeout.* are finite numbers > 0 s and inputs.frozen_time
    one >= 0 s (input_parameters): the parameters of Health and LockstepInputs."""
    for name, spec in HEALTH.items():
        spec.check(values[name], f'{source}: {name}:')
    names = sorted(k[len(INPUT_TIMEOUT):] for k in values if k.startswith(INPUT_TIMEOUT))
    watch = input_parameters(names)
    for name in [f'{INPUT_TIMEOUT}{n}' for n in names] + [FROZEN_TIME]:
        if name in values:
            watch[name].check(values[name], f'{source}: {name}:')


def _resolved(node, name):
    """The absolute name of topic `name` for `node` (remappings and namespace)."""
    return node.resolve_topic_name(name)


def input_counters(inputs):
    """Status values of a LockstepInputs: last instant, faults (every message or instant
    not acted on), of them the messages refused for their stamp, the last fault."""
    last = inputs.last_ns
    return {'last_instant_s': 'none' if last is None else f'{last * 1e-9:.3f}',
            'faults': inputs.faults, 'refused_stamps': inputs.refused_stamps,
            'last_fault': inputs.last_fault or 'none'}
