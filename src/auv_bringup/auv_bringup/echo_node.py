"""A node that sends every message of `ping` back on `pong`: the DDS round-trip floor
of the benchmark (python -m auv_bringup.echo_node)."""

import rclpy
import rclpy.executors
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from std_msgs.msg import Header

from auv_common.cli import node_help
from auv_common.ros_io import RELIABLE, use_dds_profile


class Echo(Node):
    """Republishes ping on pong."""

    def __init__(self):
        super().__init__('echo')
        self.pub = self.create_publisher(Header, 'pong', RELIABLE)
        self.create_subscription(Header, 'ping', self.pub.publish, RELIABLE)


def main(args=None):
    node_help('echo', __doc__, 'auv_bringup.echo_node', args)
    use_dds_profile()
    rclpy.init(args=args)
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, RCLError, rclpy.executors.ExternalShutdownException):
        pass  # SIGINT or SIGTERM: rclpy's handler has shut the context down
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
