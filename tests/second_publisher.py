"""A stray publisher on a graph's domain (tests/test_graph_isolation.py): what a second
graph, a process left from an earlier run or a tool publishing the wrong topic looks
like to the graph. Publishes one topic of auv_common.interfaces (with its QoS) at 10 Hz
on the domain of ROS_DOMAIN_ID until SIGINT / SIGTERM:

    python tests/second_publisher.py odometry [--node NAME]   # /auv/odometry
    python tests/second_publisher.py /clock                   # a stale simulated clock
"""

import argparse
import signal

import rclpy
from rclpy.signals import SignalHandlerOptions

from auv_common import interfaces
from auv_common.ros_io import create_publisher, msg_class, ns_to_stamp


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('topic', help='name of a Topic of auv_common.interfaces')
    parser.add_argument('--node', default='stray_publisher')
    args = parser.parse_args()
    topic = next(t for t in vars(interfaces).values()
                 if isinstance(t, interfaces.Topic) and t.name == args.topic)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(args.node, namespace=interfaces.NAMESPACE)
    publisher = create_publisher(node, topic)
    cls = msg_class(topic.type)
    count = [0]

    def tick():
        msg = cls()
        count[0] += 1
        stamp = ns_to_stamp(count[0] * 100_000_000)
        if hasattr(msg, 'clock'):
            msg.clock = stamp
        elif hasattr(msg, 'header'):
            msg.header.stamp = stamp
        publisher.publish(msg)
    node.create_timer(0.1, tick)
    print(f'publishing {publisher.topic_name} as {node.get_fully_qualified_name()}', flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
