"""A node that sends every message of `ping` back on `pong`: the DDS round-trip floor
of the benchmark (python -m auv_bringup.echo_node)."""

import rclpy
from rclpy.node import Node
from std_msgs.msg import Header

from auv_common.ros_io import RELIABLE


class Echo(Node):
    """Republishes ping on pong."""

    def __init__(self):
        super().__init__('echo')
        self.pub = self.create_publisher(Header, 'pong', RELIABLE)
        self.create_subscription(Header, 'ping', self.pub.publish, RELIABLE)


def main():
    rclpy.init()
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
