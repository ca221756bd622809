"""Play a bag into the test's subscriptions only once they have matched both ways.

The replay's `--wait-for TOPIC:=N` counts the subscriptions its publishers have matched
(the writer's side of discovery). A subscription can be matched on that side before it
has matched the replay's publisher on its own side, and drops what arrives from a
publisher it has not matched yet: a reliable one gets it back only through the repair
that the publisher's next heartbeat starts (up to 3 s later with Fast DDS), if the
replay has not exited by then. So a test that must receive every message waits until
each of its subscriptions has matched the replay's publisher (its own side,
`get_publisher_count`), then creates one more subscription, the gate, on a topic the
replay plays, and starts the replay with that topic's count one higher: the replay plays
only once it has matched the gate, which is after every subscription of the test has
matched. No fixed wait anywhere.
"""

import time


def open_gate(ros_node, subscriptions, topic, msg_type, timeout=60.0):
    """Spin until every subscription in `subscriptions` has matched a publisher, then
    create the gate subscription on `topic` and return it; AssertionError naming the
    subscriptions still unmatched at `timeout`. Its `created` is the monotonic time just
    before it was made. The gate is best effort: it matches any publisher and never holds
    up the replay's wait for acknowledgements at the end."""
    from rclpy.qos import qos_profile_sensor_data
    matched = ros_node.spin_until(
        lambda: all(s.get_publisher_count() > 0 for s in subscriptions), timeout=timeout)
    assert matched, 'no publisher matched: ' + ', '.join(
        s.topic_name for s in subscriptions if s.get_publisher_count() == 0)
    created = time.monotonic()      # the replay plays after this (it waits for the gate)
    gate = ros_node.create_subscription(msg_type, topic, lambda _msg: None,
                                        qos_profile_sensor_data)
    gate.created = created
    return gate
