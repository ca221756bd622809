"""The answers' start gate: a node whose answers are recorded (parameter `recorded_by`,
the recorder's node name) subscribes to odometry only once each of its answer publishers
has matched the recorder's subscription, on the publisher's own side.

Why. The answers are offered volatile (auv_common.ros_io.ANSWER): a reader joining a
running graph (`ros2 topic echo`) gets the current instant, no backlog. A volatile
writer sends a message only to the readers it has matched when it publishes; a reader
it matches later misses what came before. The recorder's own gate (auv_bag recorder,
start_after / graph_answers) waits until its subscriptions have matched the answers'
publishers, but that is the reader's side, in the recorder's process: on a loaded
machine a node's writer matched the recorder's reader seconds after the recorder saw
the writer (CI: the first 32 instants of the path's answers missing from a bag). Only
the node's process knows its writer's side (`Publisher.get_subscription_count()`, the
middleware's matched readers). So the node holds its odometry subscription; the lockstep
plant starts when every node of the graph listens to odometry (plant graph_subscribers),
hence only once every answer's writer has matched the recorder, and t_0 is in the bag.

The rule, per answer topic: the ROS graph shows the recorder's subscription on it (node
`recorded_by`, of the publisher's type, asking for a QoS it offers), and the publisher
has matched at least as many readers as the graph shows such subscriptions (the writer
side may lag the graph; counting all of them keeps a reader of another node from
standing in for the recorder's). Empty `recorded_by`: no gate, odometry at once (a graph without a
recorder, nodes started by hand).

Without lockstep (sync_mode latest, a vehicle's driver) the gate holds the nodes'
odometry the same way, so every answer computed from odometry is in the bag; but the
driver does not wait for anyone: the bag's odometry starts where the recorder matched the
driver's publisher, and what the driver sent before that is not recorded.
"""

import time

from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSCompatibility, qos_check_compatible

from auv_common.schema import STR, Schema, Spec

GATE_PERIOD_S = 0.02   # wall s between two looks at the graph while the gate is closed

# The parameter of every node with answers (its default, '', in config/run.yaml).
PARAMETERS = Schema({'recorded_by': Spec(
    "the recorder whose subscriptions this node's answers wait for before it subscribes to "
    "odometry (a node name, relative ones under the node's namespace; the launch files set "
    'it when they record); empty: none', kind=STR)})
READ_ONLY = {'recorded_by': 'the start gate is passed once, before the first instant'}


def full_node_name(name, namespace):
    """A node name made absolute under `namespace` ('' stays '')."""
    if not name or name.startswith('/'):
        return name
    return f'{namespace.rstrip("/")}/{name}'


def awaited(topics, recorder):
    """What the answers still wait for, [(topic, what)] in the order of `topics`:
    `topics` is [(topic, matched, subscriptions)] with `matched` the publisher's matched
    readers and `subscriptions` [(full node name, compatible)] the subscriptions the graph
    shows on the topic; `recorder` the recorder's full node name. 'recorder': the graph
    shows no compatible subscription of the recorder; (n, of): the publisher has matched
    n of the `of` compatible subscriptions the graph shows."""
    waits = []
    for topic, matched, subscriptions in topics:
        compatible = [name for name, ok in subscriptions if ok]
        if recorder not in compatible:
            waits.append((topic, 'recorder'))
        elif matched < len(compatible):
            waits.append((topic, (matched, len(compatible))))
    return waits


def describe(topic, what, recorder):
    """The log line of one wait of `awaited`."""
    if what == 'recorder':
        return f"waiting for the recorder's subscription on {topic} ({recorder})"
    matched, of = what
    return (f'waiting for the publisher of {topic} to match its subscriptions '
            f"(the recorder's among them): {matched} of {of}")


def _compatible(offered, requested):
    return qos_check_compatible(offered, requested)[0] != QoSCompatibility.ERROR


class AnswerGate:
    """The gate of one node: `when_open(callback)` runs `callback` once the gate is open
    (at once without a recorder). `publishers` are the node's answer publishers."""

    def __init__(self, node, publishers, recorded_by):
        self.node = node
        self.publishers = list(publishers)
        self.recorder = full_node_name(recorded_by, node.get_namespace())
        self.is_open = not self.recorder or not self.publishers
        self.callbacks = []
        self.told = set()   # the waits already logged (each once)
        self.started = time.monotonic()
        self.timer = None
        if not self.is_open:
            self.timer = node.create_timer(GATE_PERIOD_S, self.look,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))

    def when_open(self, callback):
        if self.is_open:
            callback()
        else:
            self.callbacks.append(callback)

    def state(self):
        """[(topic, matched, [(full node name, compatible)])] of the answer publishers:
        compatible, a subscription of the publisher's type asking for a QoS it offers.
        The offered QoS is the publisher's as the graph shows it (the profile rclpy keeps
        says 0 for a default deadline the graph shows as infinite, which
        qos_check_compatible would take for a mismatch)."""
        me = self.node.get_fully_qualified_name()
        topics = []
        for publisher in self.publishers:
            topic = publisher.topic_name
            own = next((info for info in self.node.get_publishers_info_by_topic(topic)
                        if full_node_name(info.node_name, info.node_namespace) == me), None)
            subscriptions = [
                (full_node_name(info.node_name, info.node_namespace),
                 own is not None and info.topic_type == own.topic_type
                 and _compatible(own.qos_profile, info.qos_profile))
                for info in self.node.get_subscriptions_info_by_topic(topic)]
            topics.append((topic, publisher.get_subscription_count(), subscriptions))
        return topics

    def look(self):
        """Open the gate when nothing is awaited; log each new wait once."""
        if self.is_open:
            return
        waits = awaited(self.state(), self.recorder)
        for topic, what in waits:
            key = (topic, what if what == 'recorder' else 'matches')
            if key not in self.told:
                self.told.add(key)
                self.node.get_logger().info(describe(topic, what, self.recorder))
        if waits:
            return
        self.is_open = True
        self.timer.cancel()
        self.node.destroy_timer(self.timer)
        self.timer = None
        self.node.get_logger().info(
            f"the recorder's subscriptions matched on "
            f"{', '.join(p.topic_name for p in self.publishers)} after "
            f'{time.monotonic() - self.started:.2f} s: subscribing to odometry')
        callbacks, self.callbacks = self.callbacks, []
        for callback in callbacks:
            callback()
