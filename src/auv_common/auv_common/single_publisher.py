"""One graph, one publisher: the check that a topic which must have exactly one
publisher (auv_common.interfaces, `Topic.single`: odometry, water velocity, the commands,
the path's and the guidance's outputs, /clock, ...) has no second one. A second
publisher is a second graph on the same ROS_DOMAIN_ID, a stale process left from an
earlier run, or a stray tool: its messages mix with the graph's and nothing downstream
can tell them apart. docs/faults.md, "One run, one graph".

- `publishers_by_topic(node, names)` asks the ROS graph (what discovery has seen so far)
  who publishes each topic; `over_limit(publishers, limit)` is the check (plain Python);
  `describe(found)` the one-line message. The runner uses them before it starts a graph
  (limit 0: the domain must be its own) and while it runs (limit 1).
- `SinglePublisherWatch` is the same check inside every node (auv_common.graph_node
  creates one for each GraphNode, the recorder too): every `CHECK_PERIOD_S` wall seconds
  it checks the single-publisher topics the node itself publishes or subscribes (names
  as resolved, remappings included); a second publisher is logged as an ERROR naming the
  topic and the publishers' node names and, if the node publishes /diagnostics, reported
  there (level ERROR, status ``<node>: single publishers``); its end is logged and
  reported OK. The node keeps running (a node started by hand flags, it does not guess
  which publisher is the right one); the runner fails the run.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType

from auv_common import interfaces
from auv_common.ros_io import create_publisher

# Wall seconds between two checks of a node's topics (a graph query; no message is read).
CHECK_PERIOD_S = 0.5
UNKNOWN = '_NODE_NAME_UNKNOWN_'  # what rmw reports before a participant's node names are known
UNKNOWN_NODE = 'unknown node'    # how a publisher of UNKNOWN is named in messages
# Wall seconds to wait at most for the node names of a second publisher found: discovery
# delivers a participant's node names (ros_discovery_info) after its endpoints.
NAME_WAIT_S = 5.0


def endpoint_name(info):
    """The fully qualified node name of a rclpy TopicEndpointInfo ('unknown node' for a
    participant whose node names discovery has not delivered, or a non-ROS one)."""
    if info.node_name == UNKNOWN or not info.node_name:
        return UNKNOWN_NODE
    namespace = info.node_namespace.rstrip('/')
    return f'{namespace}/{info.node_name}'


def publishers_by_topic(node, names):
    """{topic: sorted node names of its publishers, one entry per publisher} for the
    topic names `names` (absolute), as `node`'s participant has discovered them."""
    return {name: sorted(endpoint_name(i) for i in node.get_publishers_info_by_topic(name))
            for name in names}


def over_limit(publishers, limit=1):
    """The topics of `publishers` ({topic: [node name, ...]}) with more than `limit`
    publishers: {topic: names}."""
    return {topic: names for topic, names in publishers.items() if len(names) > limit}


def names_unknown(found):
    """Whether a publisher in `found` ({topic: [node name, ...]}) is not named yet."""
    return any(UNKNOWN_NODE in names for names in found.values())


def describe(found):
    """One line for the result of over_limit(..., limit=1): 'topic /auv/odometry has 2
    publishers, must have one: /auv/intruder, /auv/plant; ...'."""
    return '; '.join(f'topic {topic} has {len(names)} publishers, must have one: '
                     f'{", ".join(names)}' for topic, names in sorted(found.items()))


def graph_topic_names(namespace=interfaces.NAMESPACE):
    """The absolute names of the single-publisher topics of a graph in `namespace`."""
    prefix = namespace.rstrip('/')
    return sorted(t.name if t.name.startswith('/') else f'{prefix}/{t.name}'
                  for t in interfaces.single_publisher_topics())


class SinglePublisherWatch:
    """Checks, every CHECK_PERIOD_S wall s, that each single-publisher topic `node`
    publishes or subscribes has at most one publisher; logs and reports a change."""

    def __init__(self, node, period_s=CHECK_PERIOD_S):
        self.node = node
        self.conflicts = {}   # topic -> publishers' node names, while there are two or more
        self.reported = 0     # conflicts reported since the start
        self._single = None   # resolved names of the single-publisher topics
        self._diagnostics = None
        self.timer = node.create_timer(float(period_s), self.check,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def watched(self):
        """The resolved names of the single-publisher topics the node uses now."""
        if self._single is None:
            self._single = {self.node.resolve_topic_name(t.name)
                            for t in interfaces.single_publisher_topics()}
        used = {p.topic_name for p in self.node.publishers}
        used.update(s.topic_name for s in self.node.subscriptions)
        return sorted(used & self._single)

    def check(self):
        """One check; returns the current conflicts {topic: names}."""
        found = over_limit(publishers_by_topic(self.node, self.watched()))
        for topic, names in found.items():
            if self.conflicts.get(topic) != names:
                self.reported += 1
                text = describe({topic: names})
                self.node.get_logger().error(f'second publisher: {text}')
                self._report(True, text)
        for topic in [t for t in self.conflicts if t not in found]:
            text = f'topic {topic} has one publisher again'
            self.node.get_logger().info(text)
            if not found:
                self._report(False, text)
        self.conflicts = found
        return found

    def _report(self, error, text):
        """A /diagnostics status, if the node publishes /diagnostics."""
        name = self.node.resolve_topic_name(interfaces.DIAGNOSTICS.name)
        if self._diagnostics is None:
            if not any(p.topic_name == name for p in self.node.publishers):
                return
            self._diagnostics = create_publisher(self.node, interfaces.DIAGNOSTICS,
                                                 DiagnosticArray)
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        status = DiagnosticStatus()
        status.level = DiagnosticStatus.ERROR if error else DiagnosticStatus.OK
        status.name = f'{self.node.get_fully_qualified_name()}: single publishers'
        status.hardware_id = self.node.get_fully_qualified_name()
        status.message = text
        msg.status = [status]
        self._diagnostics.publish(msg)
