"""The recorder node (``auv_bag recorder``): what ``ros2 bag record`` does, on machines
without rosbag2. Subscribes raw (serialized bytes, no deserialization) to the topics
of auv_common.interfaces (or a given list, or every topic that appears), writes them to
a rosbag2 MCAP bag with `auv_bag.bag_writer.BagWriter`, and finalizes the bag on
SIGINT / SIGTERM. Log time is the recorder's clock: the last /clock received when
use_sim_time is true (simulated runs), wall time otherwise. See docs/recording.md.
"""

import resource
import time

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from auv_bag.bag_schema import INFINITE_NS, QosProfile
from auv_bag.bag_writer import COMPRESSIONS, BagWriter, default_bag_name
from auv_common import interfaces, ros_io
from auv_common.cdr import clock_ns
from auv_common.graph_node import GraphNode, run_node
from auv_common.interfaces import full_name
from auv_common.files import FileProblem, read_bounded
from auv_common.params import MAX_FILE_BYTES, ConfigError
from auv_common.schema import ANY, BOOL, FLOAT, INT, POSITIVE, STR, Schema, Spec

CLOCK_TOPIC = interfaces.CLOCK.name
# Subscriptions keep this many messages while the recorder is busy writing a chunk.
SUBSCRIPTION_DEPTH = 1000
# The recorder's exit code when its bag could not be written (a full disk, a file-size
# limit, a folder made immutable or read-only): the runner then repairs nothing there.
WRITE_FAILED_EXIT = 3
NOT_WRITTEN = 'bag not written: '   # how the recorder's one ERROR line of it starts


def repair_command(bag_dir):
    """The command that repairs a bag the recorder could not finish into another folder
    (on a disk with room), leaving the bag as it is."""
    return f'python -m auv_bag.reindex {bag_dir} --out NEW_FOLDER'


def interface_topics(namespace=interfaces.NAMESPACE):
    """{full name: Topic} of every Topic defined in auv_common.interfaces, relative names
    under `namespace`."""
    topics = {}
    for value in vars(interfaces).values():
        if isinstance(value, interfaces.Topic):
            topics[full_name(value.name, namespace)] = value
    return topics


def duration_pair(duration):
    """rclpy Duration -> (sec, nsec), None when infinite."""
    ns = duration.nanoseconds
    if ns >= INFINITE_NS:
        return None
    return divmod(ns, 1_000_000_000)


def offered_profile(qos):
    """A bag_schema.QosProfile from the rclpy QoSProfile a publisher offers."""
    return QosProfile(
        history=qos.history.name.lower(), depth=int(qos.depth),
        reliability=qos.reliability.name.lower(), durability=qos.durability.name.lower(),
        deadline=duration_pair(qos.deadline), lifespan=duration_pair(qos.lifespan),
        liveliness=qos.liveliness.name.lower(),
        liveliness_lease_duration=duration_pair(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))


def declared_profile(qos):
    """A bag_schema.QosProfile of a profile this project declares (ros_io)."""
    return offered_profile(qos)


def subscription_qos(offers, reliable_volatile=True):
    """The QoS to request from publishers offering `offers` (rclpy profiles), as
    rosbag2 adapts it: reliable / transient local only when every publisher offers it.
    With reliable_volatile false, volatile topics are requested best effort (latched ones
    stay reliable: late joiners get the stored message only over a reliable reader)."""
    reliable = bool(offers) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = bool(offers) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    if not latched and not reliable_volatile:
        reliable = False
    # A deep history for latched topics too: what a late joiner gets is the publisher's
    # (depth 1), but a depth-1 reader loses a message that comes before the last is
    # taken (plant/status every 10 steps, the recorder behind at its lower priority).
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=SUBSCRIPTION_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def known_qos(topic, reliable_volatile=True):
    """The subscription QoS of a topic of interfaces, from its declared profile."""
    return subscription_qos([ros_io.offered_qos(topic)], reliable_volatile)


def check_parameters(p, source='recorder'):
    """Every start-up check of the recorder's parameters (the node and the scenario
    loader): ConfigError naming the key. The node records from the values themselves:
    nothing else to return."""
    PARAMETERS.check(p, source)
    for key in ('topics', 'start_after'):
        bad = [t for t in (p[key] or []) if not isinstance(t, str) or not t.startswith('/')]
        if bad:
            raise ConfigError(f'{source}: {key} must be absolute names, got {bad}')


GATE_PERIOD_S = 0.02   # wall s between two looks of the start gate
GATE_REPORT_S = 5.0    # wall s between two log lines of a start gate still closed


class StartGate:
    """The recorder's start gate (parameter start_after): its subscription to `held` (the
    plant's odometry) waits until each of `topics` has a matched publisher. A lockstep
    plant holds t_0 until its graph's nodes, the recorder among them, listen to odometry
    (plant start_subscribers): so the graph starts only once the recorder has matched the
    nodes' answers too, and a recorder that discovered a node late, on a loaded machine,
    does not miss the first instants of its outputs. This is the reader's side of the
    match; the writer's side (a node's publisher matching this recorder's subscription,
    in the node's process, seconds later under load) is the nodes' own gate
    (auv_common.answer_gate: with recorded_by set they subscribe to odometry after it)."""

    def __init__(self, held, topics):
        self.topics = list(topics)
        self.held = held if self.topics else None
        self.reported = time.monotonic()

    def holds(self, name):
        return self.held is not None and name == self.held

    def missing(self, counts):
        """The topics of `counts` ({topic: matched publishers}) without a publisher."""
        return [t for t in self.topics if counts.get(t, 0) < 1]

    def ready(self, counts):
        return not self.missing(counts)


_REOPEN = 'the recording is set up when the bag is opened; restart the recorder'


def _spec(description, unit='', kind=ANY, **bounds):
    """A recorder parameter's Spec: read-only (the bag is set up at start)."""
    return Spec(description, unit, kind=kind, read_only=_REOPEN, **bounds)


PARAMETERS = Schema({
    'output': _spec('bag folder to create; empty: rosbag2_YYYY_MM_DD-HH_MM_SS in the '
                    'current directory', kind=STR),
    'topics': _spec('full topic names to record; empty: every topic of '
                    "auv_common.interfaces (relative ones under the recorder's namespace)"),
    'all': _spec('also record every other topic that appears on the graph', kind=BOOL),
    'start_after': _spec("full topic names whose publishers the recorder must have matched "
                         "before it subscribes to the plant's odometry (a lockstep plant "
                         "starts once the recorder listens); empty: subscribe at once"),
    'graph_answers': _spec("the answer topics of the graph the launch file starts "
                           "(relative: under the recorder's namespace): the start gate "
                           'waits for those recorded; at a stop the recorder receives '
                           'until their publishers have gone (at most DRAIN_LIMIT s)'),
    'discovery_period': _spec('wall time between polls of the graph for publishers and '
                              'topics', 's', FLOAT, **POSITIVE),
    'chunk_size': _spec('uncompressed bytes per MCAP chunk', kind=INT, low=1024),
    'flush_period': _spec('wall time after which a partial chunk is written anyway', 's',
                          FLOAT, **POSITIVE),
    'compression': _spec('chunk compression', kind=STR, choices=tuple(sorted(COMPRESSIONS))),
    'clock_wait': _spec('with use_sim_time: wall time to wait for /clock before logging on '
                        'wall time', 's', FLOAT, **POSITIVE),
    'reliability': _spec('subscription reliability of volatile topics: best_effort (less '
                         "load on a lockstep graph) or reliable (latched topics and the "
                         "graph's answers are always reliable)", kind=STR,
                         choices=('best_effort', 'reliable')),
    'scenario_file': _spec('a scenario file whose text goes into the bag as '
                           '<namespace>/scenario; empty: none', kind=STR),
})


def open_bag(p):
    """The BagWriter of the recorder's parameters output, chunk_size, compression and
    flush_period; ConfigError when the folder exists or cannot be created."""
    output = p['output'] or default_bag_name()
    try:
        return BagWriter(output, chunk_size=int(p['chunk_size']), compression=p['compression'],
                         flush_period=float(p['flush_period']))
    except FileExistsError as error:
        raise ConfigError(f'recorder: output: {error}') from None
    except OSError as error:   # a read-only or immutable folder, a full disk
        raise ConfigError(f'recorder: output: the bag folder {output} cannot be '
                          f'created: {error.strerror or error}') from None


class Recorder(GraphNode):
    """Records topics to a bag; `close()` finalizes it."""

    PARAMETERS = PARAMETERS
    READ_ONLY = PARAMETERS.read_only()
    # After a stop signal: wall s at most of receiving until the answers' publishers have
    # gone (ros2 launch escalates to SIGTERM after 5 s, a signal run_node only notes).
    drain_limit = 5.0

    def __init__(self):
        super().__init__('recorder')
        p = self.parameter_values
        check_parameters(p)
        self.reliable_volatile = p['reliability'] == 'reliable'
        known = interface_topics(self.get_namespace())
        requested = list(p['topics'] or [])
        self.wanted = set(requested or known)
        self.known = known
        self.record_all = bool(p['all'])
        self.use_sim_time = bool(self.get_parameter('use_sim_time').value)
        self.clock_wait = float(p['clock_wait'])
        self.gate = self._start_gate(p)
        self.bag = open_bag(p)
        self.write_error = ''   # the failed write that stopped the recording ('' none)
        self.sim_ns = None                  # last /clock, ns
        self.wall_mode = not self.use_sim_time
        self.pending = []                   # (topic, type, data, wall ns) before the first /clock
        self.subscriptions_by_topic = {}    # topic -> (subscription, type)
        self.started_wall = time.monotonic()
        self.cpu0 = _cpu_seconds()
        self._closed = False
        self._count_at_last_look = None   # still_receiving
        self.answers = [t for t in self.gate.topics if t in self.wanted]
        self._subscribe_known()
        if p['scenario_file']:
            self._record_scenario(p['scenario_file'])
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(float(p['discovery_period']), self._poll, clock=steady)
        self._poll()
        self.get_logger().info(
            f'recording {len(self.subscriptions_by_topic)} topics to {self.bag.bag_dir} '
            f'({"sim" if self.use_sim_time else "wall"} time'
            f'{", all topics" if self.record_all else ""})')

    def _start_gate(self, p):
        """The StartGate of parameters start_after and graph_answers: the graph's answers
        that are recorded join start_after (the launch file's; it lists only the nodes it
        starts, so an empty name is a mistake, not "none"). ConfigError when an answer is
        not recorded or start_after names a topic not recorded."""
        if any(not t for t in p['graph_answers'] or []):
            raise ConfigError(f"recorder: graph_answers has an empty topic name: "
                              f"{list(p['graph_answers'])}")
        answers = [full_name(t, self.get_namespace()) for t in p['graph_answers'] or []]
        # Their nodes wait for this recorder's subscriptions to them before they listen to
        # odometry (recorded_by, auv_common.answer_gate): one left out would hold the
        # graph at t_0 for good.
        left_out = [t for t in answers if t not in self.wanted]
        if left_out:
            raise ConfigError(f"recorder: topics leaves out the graph's answers {left_out}: "
                              "their nodes wait for the recorder's subscriptions to them "
                              'before the graph starts; add them to topics or leave topics '
                              'empty')
        known = self.known
        gate = StartGate(full_name(interfaces.ODOMETRY.name, self.get_namespace()),
                         list(p['start_after'] or []) + [
                             t for t in answers if t in self.wanted and t in known
                             and t not in (p['start_after'] or [])])
        if gate.held is not None and gate.held not in self.wanted:
            gate.held = None   # odometry is not recorded: nothing to hold
        unknown = [t for t in gate.topics if t not in self.wanted or t not in known]
        if gate.held is not None and unknown:
            raise ConfigError(f'recorder: start_after names topics it does not record: '
                              f'{unknown}')
        return gate

    def _subscribe_known(self):
        """Subscribe now to every wanted topic whose type we know, so that nothing
        published after the recorder is up is missed; the others on discovery. The
        odometry waits for start_after (StartGate). The graph's answers wait for their
        publishers, to ask for what they offer (ours: reliable volatile; a publisher
        of another make offering transient local gets a transient-local reader). That
        the answers' publishers have matched this reader on their side too is their
        nodes' start gate (auv_common.answer_gate, parameter recorded_by)."""
        known = self.known
        for name in sorted(self.wanted):
            if name in known and not self.gate.holds(name) and known[name].qos != 'answer':
                self._subscribe(name, known[name].type,
                                known_qos(known[name], self.reliable_volatile))
        if self.gate.held is not None:
            self.gate_timer = self.create_timer(GATE_PERIOD_S, self._open_gate, clock=Clock(
                clock_type=ClockType.STEADY_TIME))
        if self.use_sim_time and CLOCK_TOPIC not in self.subscriptions_by_topic:
            self._subscribe(CLOCK_TOPIC, interfaces.CLOCK.type,
                            known_qos(interfaces.CLOCK, self.reliable_volatile),
                            record=CLOCK_TOPIC in self.wanted)

    def _record_scenario(self, path):
        """The scenario file's text into the bag as <namespace>/scenario (logged with the
        first message of the run)."""
        try:   # a FIFO would block the recorder
            text = read_bounded(path, MAX_FILE_BYTES, 'a scenario file').decode('utf-8')
        except (FileProblem, UnicodeDecodeError) as error:
            raise ConfigError(f'recorder: scenario_file {path!r}: cannot read: {error}') \
                from None
        name = full_name(interfaces.SCENARIO.name, self.get_namespace())
        self._on_message(name, interfaces.SCENARIO.type, serialize_message(String(data=text)))

    # --- Subscriptions ---
    def _open_gate(self):
        """Subscribe to the odometry once every start_after topic has a matched publisher
        (the subscription's own side: what it receives from); say what is awaited every
        GATE_REPORT_S."""
        counts = {t: (self.subscriptions_by_topic[t][0].get_publisher_count()
                      if t in self.subscriptions_by_topic else 0) for t in self.gate.topics}
        if self.gate.ready(counts):
            name = self.gate.held
            self.gate.held = None
            self.gate_timer.cancel()
            self._subscribe(name, interfaces.ODOMETRY.type,
                            known_qos(self.known[name], self.reliable_volatile))
            self.get_logger().info(f'publishers of {", ".join(self.gate.topics)} matched: '
                                   f'recording {name}')
        elif time.monotonic() - self.gate.reported >= GATE_REPORT_S:
            self.gate.reported = time.monotonic()
            missing = ', '.join(self.gate.missing(counts))
            self.get_logger().info(f'waiting for publishers of {missing} '
                                   f'before subscribing to {self.gate.held} (start_after)')

    def _subscribe(self, name, type_name, qos, record=True):
        cls = ros_io.msg_class(type_name)
        if name == CLOCK_TOPIC and self.use_sim_time:
            def callback(data):
                self._on_clock(data, record)
        else:
            def callback(data):
                self._on_message(name, type_name, data)
        # No QoS-event handlers: the QoS is chosen to match what the publishers offer, and
        # each handler is one more entity in the executor's wait set on every message.
        sub = ros_io.create_subscription(self, name, cls, callback, qos, raw=True,
                                         qos_events=False)
        self.subscriptions_by_topic[name] = (sub, type_name)

    def _poll(self):
        """Discovery: subscribe to wanted (or, with all, every) topics that appeared; fall
        back to wall time when /clock does not come."""
        for name, types in self.get_topic_names_and_types():
            if name in self.subscriptions_by_topic or not types or self.gate.holds(name):
                continue
            if not (self.record_all or name in self.wanted):
                continue
            if len(types) > 1:
                self.get_logger().warning(f'topic {name} has several types {types}: skipped')
                continue
            offers = [i.qos_profile for i in self.get_publishers_info_by_topic(name)]
            if not offers:
                continue
            # The graph's answers reliable whatever `reliability` says: the verdict counts
            # every instant of them.
            answer = name in self.known and self.known[name].qos == 'answer'
            self._subscribe(name, types[0],
                            subscription_qos(offers, self.reliable_volatile or answer))
            self.get_logger().info(f'recording {name} ({types[0]})')
        if (not self.wall_mode and self.sim_ns is None
                and time.monotonic() - self.started_wall > self.clock_wait):
            self.get_logger().warning(
                f'no {CLOCK_TOPIC} within {self.clock_wait} s although use_sim_time is '
                'true: logging on wall time')
            self.wall_mode = True
            for name, type_name, data, wall_ns in self.pending:
                self._write(name, type_name, data, wall_ns)
            self.pending = []
        if not self.write_error:
            try:
                self.bag.maybe_flush()
            except OSError as error:
                self._write_failed(error)

    # --- Messages ---
    def _on_clock(self, data, record):
        ns = clock_ns(data)
        first = self.sim_ns is None
        if self.sim_ns is None or ns > self.sim_ns:
            self.sim_ns = ns
        if first and not self.wall_mode:
            for name, type_name, payload, _ in self.pending:
                self._write(name, type_name, payload, ns)
            self.pending = []
        if record:
            self._on_message(CLOCK_TOPIC, interfaces.CLOCK.type, data)

    def _on_message(self, name, type_name, data):
        if self.wall_mode:
            self._write(name, type_name, data, time.time_ns())
        elif self.sim_ns is None:
            self.pending.append((name, type_name, data, time.time_ns()))
        else:
            self._write(name, type_name, data, self.sim_ns)

    def _write(self, name, type_name, data, log_ns):
        if self.write_error:
            return   # the recording stopped at its failed write
        bag = self.bag
        try:
            if name not in bag.topics:
                offers = [offered_profile(i.qos_profile)
                          for i in self.get_publishers_info_by_topic(name)]
                if not offers and name in self.known:
                    offers = [declared_profile(ros_io.offered_qos(self.known[name]))]
                bag.add_topic(name, type_name, offers)
            bag.write_topic(name, data, log_ns)
            bag.maybe_flush()
        except OSError as error:
            self._write_failed(error)

    def _write_failed(self, error, what='a write failed'):
        """A write of the bag failed (ENOSPC, EFBIG under a file-size limit, EPERM, EROFS):
        one ERROR line naming it, no more writes, the process ends with
        WRITE_FAILED_EXIT. What was flushed before (every chunk older than flush_period)
        stays readable; nothing more is written into the bag's folder."""
        self.write_error = f'{what}: {error.strerror or error} (errno {error.errno})'
        self.bag.abandon()
        self.get_logger().error(
            f'{NOT_WRITTEN}{self.bag.bag_dir}: {self.write_error}; recording stopped after '
            f'{self.bag.message_count} messages, those flushed before (flush_period) '
            f'readable; to repair it into another folder: {repair_command(self.bag.bag_dir)}')
        self.finish(WRITE_FAILED_EXIT)

    def still_receiving(self):
        """Whether messages came since the last look: after SIGINT the recorder takes
        what its subscriptions still hold (it runs at a lower priority and may be behind
        the graph) before it closes the bag; and while a publisher of the graph's
        answers (start_after, graph_answers) is still there: under ros2 launch every
        node gets the signal at once, and the autopilot's last safe command comes as it
        stops (at most `drain_limit` s)."""
        count = self.bag.message_count + len(self.pending)
        receiving = count != self._count_at_last_look
        self._count_at_last_look = count
        return receiving or any(
            self.subscriptions_by_topic[t][0].get_publisher_count() > 0
            for t in self.answers if t in self.subscriptions_by_topic)

    def on_shutdown(self):
        self.close()

    def close(self):
        """Finalize the bag (summary, index, metadata.yaml); returns its metadata."""
        if self._closed:
            return None
        self._closed = True
        for name, type_name, data, wall_ns in self.pending:
            self._write(name, type_name, data, wall_ns)
        self.pending = []
        if self.write_error:
            return None
        try:
            metadata = self.bag.close()
        except OSError as error:
            if not self.bag.mcap_finished:
                self._write_failed(error, 'closing it failed')
            else:   # the MCAP is whole: reindex writes metadata.yaml from it alone
                self.write_error = (f'metadata.yaml cannot be written: '
                                    f'{error.strerror or error} (errno {error.errno})')
                self.get_logger().error(
                    f'{NOT_WRITTEN}{self.bag.bag_dir}: {self.write_error}; its MCAP is '
                    f'complete ({self.bag.message_count} messages); metadata.yaml: '
                    f'{repair_command(self.bag.bag_dir)}')
                self.finish(WRITE_FAILED_EXIT)
            return None
        cpu = _cpu_seconds() - self.cpu0
        count = self.bag.message_count
        per = 1e6 * cpu / count if count else 0.0
        self.get_logger().info(
            f'bag {self.bag.bag_dir}: {count} messages on {len(self.bag.topics)} topics; '
            f'recorder CPU {cpu:.2f} s ({per:.0f} us/message) over '
            f'{time.monotonic() - self.started_wall:.1f} s wall')
        return metadata


def _cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main(args=None):
    """Spin until SIGINT / SIGTERM, then finalize the bag."""
    run_node(Recorder, 'recorder', args)


if __name__ == '__main__':
    main()
