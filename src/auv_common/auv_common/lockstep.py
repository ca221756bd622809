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
field), a *stale* message (stamped before the last instant computed; in ``latest`` mode,
a non-trigger input stamped before the newest of that input) and an instant whose
computation raises ValueError are not acted on: they are logged, counted and handed to
`on_fault(name, stamp_ns, reason)`. The next instant computed is handed to
`on_recover(stamp_ns)`. With `freeze_after_fault` that instant is computed with dt = 0:
the integrated states stay where the last good instant left them instead of being
advanced across the faulty spell.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from auv_common import interfaces
from auv_common.ros_io import (create_publisher, create_subscription, input_qos, ns_to_stamp,
                               stamp_to_ns, wire_reader)
from auv_common.sync import StampSync

LEVEL_NAMES = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN',
               DiagnosticStatus.ERROR: 'ERROR', DiagnosticStatus.STALE: 'STALE'}


class LockstepInputs:
    """Subscribes a node's inputs and runs its computation once per instant."""

    def __init__(self, node, inputs, trigger, mode, compute, on_fault=None, on_recover=None,
                 freeze_after_fault=False):
        """`inputs`: sequence of (name, topic, message class, reader) with `topic` an
        auv_common.interfaces.Topic; `compute(stamp_ns, dt, values)` returns a list of
        (publisher, message), or None when the instant could not be computed."""
        self.node = node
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

    def is_stale(self, name, stamp_ns):
        """(ignore, stale): whether a message stamped `stamp_ns` on input `name` is not
        to be used, and whether that is because its stamp went backwards."""
        done = self.sync.last_done_ns
        if self.sync.mode == 'latest' and name != self.sync.trigger:
            newest = self.newest_ns.get(name)
            if newest is None:
                return False, False
            return stamp_ns <= newest, stamp_ns < newest
        if done is None or stamp_ns > done:
            return False, False
        return True, stamp_ns < done

    def on_message(self, name, msg, reader):
        stamp_ns = stamp_to_ns(msg.header.stamp)
        ignore, stale = self.is_stale(name, stamp_ns)
        if ignore:
            if stale:
                newest = max(v for v in (self.sync.last_done_ns, self.newest_ns.get(name))
                             if v is not None)
                self.fault(name, stamp_ns, f'stale: stamped {stamp_ns * 1e-9:.3f} s, older '
                                           f'than {newest * 1e-9:.3f} s already processed')
            elif name == self.sync.trigger and stamp_ns == self.sync.last_done_ns:
                self.publish(self.last_outputs)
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

    def fault(self, name, stamp_ns, reason):
        """A message (of input `name`; None: the instant) not acted on."""
        what = f'{name} stamped {stamp_ns * 1e-9:.3f} s' if name else \
            f'instant {stamp_ns * 1e-9:.3f} s'
        text = f'{what} {reason}'
        self.faulted = True
        self.faults += 1
        self.last_fault = text
        self.node.get_logger().error(text)
        if self.on_fault is not None:
            self.on_fault(name, stamp_ns, text)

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
    """ConfigError unless health_period (wall s) is > 0."""
    from auv_common.params import ConfigError
    period = values['health_period']
    if not period > 0.0:
        raise ConfigError(f'{source}: health_period: must be > 0 s, got {period!r}')


def input_counters(inputs):
    """Status values of a LockstepInputs: last instant, faults, the last fault."""
    last = inputs.last_ns
    return {'last_instant_s': 'none' if last is None else f'{last * 1e-9:.3f}',
            'faults': inputs.faults, 'last_fault': inputs.last_fault or 'none'}
