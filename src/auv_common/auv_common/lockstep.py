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
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from auv_common import interfaces
from auv_common.ros_io import (create_publisher, create_subscription, input_qos, ns_to_stamp,
                               seconds_to_ns, stamp_to_ns, wire_reader)
from auv_common.stamps import AHEAD, NEW, REPEAT, classify_stamp, refusal_text
from auv_common.sync import StampSync

LEVEL_NAMES = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN',
               DiagnosticStatus.ERROR: 'ERROR', DiagnosticStatus.STALE: 'STALE'}


class LockstepInputs:
    """Subscribes a node's inputs and runs its computation once per instant."""

    def __init__(self, node, inputs, trigger, mode, compute, max_jump, on_fault=None,
                 on_recover=None, freeze_after_fault=False):
        """`inputs`: sequence of (name, topic, message class, reader) with `topic` an
        auv_common.interfaces.Topic; `compute(stamp_ns, dt, values)` returns a list of
        (publisher, message), or None when the instant could not be computed;
        `max_jump`: how far (s) a stamp may be ahead of the node's time (the parameter
        max_stamp_jump)."""
        self.node = node
        self.set_max_jump(max_jump)
        self.sim_clock = bool(node.get_parameter('use_sim_time').value)
        self.refused_stamps = 0    # messages refused for their stamp (backwards or ahead)
        self.logged = set()        # (input, kind) of the stamp refusals logged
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
        for name, topic, msg_type, reader in inputs:
            # Raw where auv_common.cdr reads the type: rclpy's message objects cost more
            # than the node's work for the input (make bench).
            from_wire = wire_reader(msg_type)
            if from_wire is None:
                def callback(msg, name=name, reader=reader):
                    self.on_message(name, msg, reader)
            else:
                def callback(data, name=name, reader=reader, from_wire=from_wire,
                             topic=topic.name):
                    try:
                        msg = from_wire(data)
                    except ValueError as error:
                        self.node.get_logger().error(f'{topic}: message not readable, '
                                                     f'ignored: {error}')
                        return
                    self.on_message(name, msg, reader)
            create_subscription(node, topic.name, msg_type, callback,
                                input_qos(topic, mode), raw=from_wire is not None)

    def set_max_jump(self, seconds):
        """A new bound (s, max_stamp_jump) from the next message on."""
        self.max_jump_ns = seconds_to_ns(seconds)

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
        kind = classify_stamp(stamp_ns, last, reference, self.max_jump_ns)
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
                if name == self.sync.trigger and stamp_ns == self.sync.last_done_ns:
                    self.publish(self.last_outputs)
                return
            self.refused_stamps += 1
            first = (name, kind) not in self.logged
            self.logged.add((name, kind))
            text = refusal_text(kind, stamp_ns, last, reference, self.max_jump_ns)
            # A stamp ahead stands for no instant: the fault is about the node's time.
            self.fault(name, stamp_ns, text,
                       about_ns=reference if kind == AHEAD else stamp_ns,
                       log=first, once=True)
            return
        try:
            value = reader(msg)
        except ValueError as error:
            self.fault(name, stamp_ns, f'rejected: {error}')
            return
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
        if self.faulted:
            self.faulted = False
            self.node.get_logger().info(f'instant {stamp_ns * 1e-9:.3f} s computed: '
                                        f'recovered')
            if self.on_recover is not None:
                self.on_recover(stamp_ns)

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
                text + (f' (refused; further {name} stamps of this kind are counted, not '
                        'logged)' if once else ''))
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
        self.values = lambda: input_counters(inputs)
        self.inputs = inputs
        self.message = 'waiting for the first instant'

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
        from rclpy.duration import Duration
        self.publish()
        self.publisher.wait_for_all_acked(Duration(seconds=timeout_s))

    def publish(self):
        if (self.level == DiagnosticStatus.OK and self.inputs is not None
                and self.inputs.last_ns is not None and self.message.startswith('waiting')):
            self.message = 'computing'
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
    """ConfigError unless health_period (wall s) and max_stamp_jump (s) are > 0: the
    parameters of Health and LockstepInputs."""
    from auv_common.params import ConfigError
    for key in ('health_period', 'max_stamp_jump'):
        if not values[key] > 0.0:
            raise ConfigError(f'{source}: {key}: must be > 0 s, got {values[key]!r}')


def input_counters(inputs):
    """Status values of a LockstepInputs: last instant, faults (every message or instant
    not acted on), of them the messages refused for their stamp, the last fault."""
    last = inputs.last_ns
    return {'last_instant_s': 'none' if last is None else f'{last * 1e-9:.3f}',
            'faults': inputs.faults, 'refused_stamps': inputs.refused_stamps,
            'last_fault': inputs.last_fault or 'none'}
