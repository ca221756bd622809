"""The live view of the graph for Foxglove (``auv_bringup live_view``, optional: launch
argument ``live:=true``, runner.live): the graph's topics on a Foxglove WebSocket, from
the pip install (the foxglove-sdk wheel; RViz and foxglove_bridge are not on PyPI).

It subscribes raw (the serialized CDR bytes, never deserialized) to the graph's topics
(parameter ``topics``; empty: every topic of auv_common.interfaces, relative names under
the node's namespace) and logs each message's bytes unchanged to a Foxglove channel of the
same name with message encoding ``cdr`` and schema encoding ``ros2msg``, the ROS 2
message definition text as rosbag2 writes it (auv_bag.bag_schema.full_definition, the
text the project's bags carry). So Foxglove shows the same topics and types as from
foxglove_bridge, and docs/foxglove_layout.json works unchanged.

- Latched topics (path, /tf_static, mission/state...: transient local) are subscribed
  transient local; the newest message of each is sent again to every client that
  subscribes to it later (as foxglove_bridge's per-client subscription would get it).
- Every other topic is subscribed best effort, volatile, depth 10: the view never holds a
  publisher back and takes no backlog; a slow client loses messages, the graph does not.
- Each message's log time is the node's clock when it arrived (sim time from /clock under
  use_sim_time, as foxglove_bridge stamps); with use_sim_time the server also announces
  the simulated time (the protocol's ``time`` capability), from every /clock.

Parameters (defaults in config/run.yaml, ``live_view``): ``host`` (127.0.0.1: this
machine only; 0.0.0.0 opens the view to the network, unauthenticated), ``port`` (8765,
Foxglove's default; 0: any free port, the log says which), ``topics``. Open it in the
Foxglove app: Open connection, Foxglove WebSocket, ``ws://localhost:8765``; then import
docs/foxglove_layout.json. The server speaks the subprotocol ``foxglove.sdk.v1``.
"""

import foxglove
from foxglove.websocket import Capability, ServerListener

from auv_bag.bag_schema import full_definition
from auv_bag.recorder_node import interface_topics
from auv_common.cdr import clock_ns
from auv_common.interfaces import full_name
from auv_common import interfaces
from auv_common.graph_node import GraphNode, run_node
from auv_common.params import ConfigError
from auv_common.ros_io import LATCHED, SENSOR, create_subscription, msg_class
from auv_common.schema import ANY, INT, STR, Schema, Spec

_RESTART = 'the server and its channels are set up at start; restart live_view'
PARAMETERS = Schema({
    'host': Spec('address the WebSocket server listens on: 127.0.0.1 this machine only, '
                 '0.0.0.0 every interface (the network; no authentication)', kind=STR,
                 read_only=_RESTART),
    'port': Spec('TCP port of the WebSocket server (0: any free port, logged)', kind=INT,
                 low=0, high=65535, read_only=_RESTART),
    'topics': Spec('full topic names to serve; empty: every topic of auv_common.interfaces '
                   "(relative ones under the node's namespace)", kind=ANY,
                   read_only=_RESTART),
})
MESSAGE_ENCODING = 'cdr'
SCHEMA_ENCODING = 'ros2msg'


def check_parameters(values, source='live_view'):
    """Every start-up check of the live view's parameters (the node and the scenario
    loader): ConfigError (one line naming the parameter) unless host, port and topics are
    usable. The node serves from the values themselves: nothing else to return."""
    PARAMETERS.check(values, source)
    host = values['host']
    topics = values['topics'] or []   # an empty list from a parameter file arrives as None
    if not host.strip():
        raise ConfigError(f'{source}: host must be an address (127.0.0.1, 0.0.0.0), got '
                          f'{host!r}')
    if not all(isinstance(t, str) and t.strip() for t in topics):
        raise ConfigError(f'{source}: topics must be topic names, got {list(topics)!r}')


def served_topics(topics, namespace):
    """[(full name, Topic of interfaces)] the view serves: `topics` (full names, relative
    ones under `namespace`), each of them a topic of auv_common.interfaces (its type and
    QoS come from there); empty: every topic of interfaces. ConfigError names a topic
    that interfaces does not define."""
    known = interface_topics(namespace)
    if not topics:
        return sorted(known.items())
    out = []
    for name in topics:
        full = full_name(name, namespace)
        if full not in known:
            raise ConfigError(f'live_view: topics: {name!r} is not a topic of the graph '
                              f'(auv_common.interfaces); known: {", ".join(sorted(known))}')
        out.append((full, known[full]))
    return out


def subscription_qos(topic):
    """The QoS the view subscribes `topic` with: transient local for a latched topic (a
    late view still gets it), else best effort volatile (never holds the graph back)."""
    return LATCHED if topic.qos == 'latched' else SENSOR


class LiveView(GraphNode):
    """Serves the graph's topics on a Foxglove WebSocket."""

    PARAMETERS = PARAMETERS
    READ_ONLY = PARAMETERS.read_only()

    def __init__(self):
        super().__init__('live_view')
        p = self.parameter_values
        check_parameters(p)
        topics = served_topics(list(p['topics'] or []), self.get_namespace())
        self.channels = {}
        self.latched = {}     # full name -> bytes of its newest message (latched topics)
        view = self

        class Resend(ServerListener):
            """A client's subscription to a latched topic gets its newest message."""

            def on_subscribe(self, client, channel):
                data = view.latched.get(channel.topic)
                if data is not None:
                    view.channels[channel.topic].log(data, log_time=view.now_ns())

        # The channels first: a client that connects gets them all in one advertise.
        for name, topic in topics:
            self.channels[name] = foxglove.Channel(
                name, message_encoding=MESSAGE_ENCODING,
                schema=foxglove.Schema(name=topic.type, encoding=SCHEMA_ENCODING,
                                       data=full_definition(topic.type).encode('utf-8')))
            latched = topic.qos == 'latched'
            create_subscription(
                self, name, msg_class(topic.type),
                lambda data, n=name, keep=latched, clock=name == interfaces.CLOCK.name:
                    self.on_message(n, data, keep, clock),
                subscription_qos(topic), raw=True, qos_events=False)
        self.sim_time = bool(self.get_parameter('use_sim_time').value)
        try:
            self.server = foxglove.start_server(
                name='auv live_view', host=p['host'], port=p['port'],
                capabilities=[Capability.Time] if self.sim_time else [],
                server_listener=Resend())
        except Exception as error:   # the sdk's own error type: a bind failure, say
            raise ConfigError(f'live_view: cannot serve on {p["host"]}:{p["port"]}: '
                              f'{error}') from None
        self.get_logger().info(
            f'live view of {len(topics)} topics on ws://{p["host"]}:{self.server.port} '
            '(Foxglove: Open connection, Foxglove WebSocket)')

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def on_message(self, name, data, keep, clock):
        data = bytes(data)
        if keep:
            self.latched[name] = data
        if clock and self.sim_time:
            self.server.broadcast_time(clock_ns(data))
        self.channels[name].log(data, log_time=self.now_ns())

    def on_shutdown(self):
        self.server.stop()


def main(args=None):
    """Entry point `live_view` of auv_bringup."""
    run_node(LiveView, 'live_view', args)


if __name__ == '__main__':
    main()
