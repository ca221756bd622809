"""The graph's answers are offered reliable volatile, depth 1000 (auv_common.ros_io.ANSWER):
a reader that joins late (`ros2 topic echo`) gets no backlog; latched topics stay
transient local depth 1 (a late reader gets the path). That the recorder still has every
instant is the answers' start gate (auv_common.answer_gate): its rule here, the node's
behaviour in tests/test_answer_gate.py."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from sensor_msgs.msg import JointState

from auv_bag.recorder_node import known_qos
from auv_common import interfaces
from auv_common.answer_gate import awaited, describe, full_node_name
from auv_common.ros_io import GRAPH_HISTORY, create_publisher, offered_qos, qos_for


def test_answers_are_offered_volatile_with_the_deep_history_and_latched_stay_latched():
    for topics in interfaces.ANSWERS.values():
        for topic in topics:
            offered = offered_qos(topic)
            assert offered.durability == DurabilityPolicy.VOLATILE, topic
            assert offered.reliability == ReliabilityPolicy.RELIABLE, topic
            # The depth is the reliable re-send buffer of a reader behind (CI run 14).
            assert (offered.history, offered.depth) == (HistoryPolicy.KEEP_LAST,
                                                        GRAPH_HISTORY) == (
                HistoryPolicy.KEEP_LAST, 1000), topic
            assert qos_for(topic).durability == DurabilityPolicy.VOLATILE, topic
            assert known_qos(topic).durability == DurabilityPolicy.VOLATILE, topic
    for topic in (interfaces.PATH, interfaces.PATH_COMPLETE, interfaces.MISSION_STATE,
                  interfaces.ENU_PATH, interfaces.TF_STATIC, interfaces.PLANT_STATUS):
        offered = offered_qos(topic)
        assert (offered.durability, offered.depth) == (DurabilityPolicy.TRANSIENT_LOCAL, 1), \
            topic


def test_a_late_reader_gets_no_backlog_of_an_answer(ros_node):
    publisher = create_publisher(ros_node, interfaces.ACTUATOR_CMD)
    for k in range(5):            # published before any reader exists
        msg = JointState()
        msg.header.stamp.sec = k
        publisher.publish(msg)
    late = []
    ros_node.create_subscription(JointState, interfaces.ACTUATOR_CMD.name,
                                 lambda m: late.append(m.header.stamp.sec),
                                 known_qos(interfaces.ACTUATOR_CMD))
    assert ros_node.spin_until(lambda: publisher.get_subscription_count() == 1, 60.0)
    for k in (5, 6):
        msg = JointState()
        msg.header.stamp.sec = k
        publisher.publish(msg)
    # The last one sent has come: nothing of the five before the match came with it.
    assert ros_node.spin_until(lambda: late[-1:] == [6], 60.0), late
    assert late == [5, 6]


REC = '/auv/recorder'


def test_the_gate_waits_for_the_recorders_compatible_subscription_on_each_answer():
    # No subscription of the recorder: waited for (an echo's does not stand in for it).
    assert awaited([('/auv/target', 1, [('/auv/guidance', True)])], REC) == [
        ('/auv/target', 'recorder')]
    # One of the recorder's that asks for a QoS the publisher cannot give never matches.
    assert awaited([('/auv/target', 0, [(REC, False)])], REC) == [('/auv/target', 'recorder')]
    # The graph shows it, the publisher has not matched it yet (the writer's side lags).
    assert awaited([('/auv/target', 1, [('/auv/guidance', True), (REC, True)])], REC) == [
        ('/auv/target', (1, 2))]
    # Matched as many readers as the graph shows compatible subscriptions: open. A
    # subscription the publisher cannot serve is not counted.
    assert awaited([('/auv/target', 2, [('/auv/guidance', True), (REC, True),
                                         ('/other/echo', False)]),
                    ('/auv/path/errors', 1, [(REC, True)])], REC) == []
    # A reader matched before the graph shows it: more matched than shown is fine.
    assert awaited([('/auv/path/errors', 3, [(REC, True)])], REC) == []
    # Each topic on its own, in their order.
    assert awaited([('/auv/target', 0, []), ('/auv/path/errors', 0, [(REC, True)])], REC) \
        == [('/auv/target', 'recorder'), ('/auv/path/errors', (0, 1))]


def test_the_gates_names_and_lines():
    assert full_node_name('recorder', '/auv') == REC
    assert full_node_name('recorder', '/') == '/recorder'
    assert full_node_name('/fleet/rec', '/auv') == '/fleet/rec'
    assert full_node_name('', '/auv') == ''
    assert describe('/auv/target', 'recorder', REC) == (
        "waiting for the recorder's subscription on /auv/target (/auv/recorder)")
    assert describe('/auv/target', (1, 2), REC) == (
        'waiting for the publisher of /auv/target to match its subscriptions '
        "(the recorder's among them): 1 of 2")
