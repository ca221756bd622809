"""A stand-in for a vehicle's navigation between an unmodified plant and the other nodes:
takes the plant's exact odometry and water velocity from raw/odometry and
raw/water_velocity (the plant started with those remaps) and publishes them on odometry
and water_velocity with white noise and a delay, stamped as they arrive (the plant's
instant), as a driver hands them on. Written apart from the project's sensor model
(auv_dynamics.sensors): its own random stream and its own noise on the message fields.

    python noise_relay.py --position 0.1 --delay-steps 1 --seed 7
"""

import argparse
import collections
import math
import sys

import numpy as np
import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy


def quaternion_to_rpy(q):
    """ZYX roll, pitch, yaw of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rpy_to_quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


class NoiseRelay(Node):
    def __init__(self, args):
        super().__init__('noise_relay', namespace='/auv')
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.pub_odom = self.create_publisher(Odometry, 'odometry', qos)
        self.pub_water = self.create_publisher(TwistStamped, 'water_velocity', qos)
        self.create_subscription(Odometry, 'raw/odometry', self.on_odometry, qos)
        self.create_subscription(TwistStamped, 'raw/water_velocity', self.on_water, qos)
        self.pending = {}                     # stamp -> {'odometry': msg, 'water': msg}
        self.history = collections.deque(maxlen=args.delay_steps + 1)
        self.last_ns = -1
        self.sent = None                      # the last (water, odometry) handed on

    @staticmethod
    def _ns(stamp):
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    def on_odometry(self, msg):
        self._put(self._ns(msg.header.stamp), 'odometry', msg)

    def on_water(self, msg):
        self._put(self._ns(msg.header.stamp), 'water', msg)

    def _put(self, ns, kind, msg):
        if ns == self.last_ns and kind == 'odometry' and self.sent:
            for publisher, message in zip((self.pub_water, self.pub_odom), self.sent):
                publisher.publish(message)    # the plant re-sends t_0 until a command comes
            return
        if ns <= self.last_ns:
            return
        self.pending.setdefault(ns, {})[kind] = msg
        if len(self.pending[ns]) < 2:
            return
        pair = self.pending.pop(ns)
        self.pending = {k: v for k, v in self.pending.items() if k > ns}
        self.last_ns = ns
        self.history.append(self._noisy(pair))
        odom, water = self.history[0]         # delay_steps instants old (fewer at the start)
        odom.header.stamp = water.header.stamp = pair['odometry'].header.stamp
        self.sent = (water, odom)
        self.pub_water.publish(water)
        self.pub_odom.publish(odom)

    def _noisy(self, pair):
        a, g = self.args, self.rng
        odom, water = pair['odometry'], pair['water']
        p = odom.pose.pose.position
        p.x += g.normal(0, a.position)
        p.y += g.normal(0, a.position)
        p.z += g.normal(0, a.depth)
        o = odom.pose.pose.orientation
        roll, pitch, yaw = quaternion_to_rpy((o.x, o.y, o.z, o.w))
        o.x, o.y, o.z, o.w = rpy_to_quaternion(
            roll + g.normal(0, math.radians(a.attitude_deg)),
            pitch + g.normal(0, math.radians(a.attitude_deg)),
            yaw + g.normal(0, math.radians(a.heading_deg)))
        gyro = g.normal(0, math.radians(a.rate_deg_s), 3)
        for twist in (odom.twist.twist, water.twist):
            twist.linear.x += g.normal(0, a.velocity)
            twist.linear.y += g.normal(0, a.velocity)
            twist.linear.z += g.normal(0, a.velocity)
            twist.angular.x += gyro[0]
            twist.angular.y += gyro[1]
            twist.angular.z += gyro[2]
        return odom, water


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--position', type=float, default=0.1, help='m, north and east')
    parser.add_argument('--depth', type=float, default=0.05, help='m')
    parser.add_argument('--heading-deg', type=float, default=0.5)
    parser.add_argument('--attitude-deg', type=float, default=0.1, help='roll and pitch')
    parser.add_argument('--rate-deg-s', type=float, default=0.2, help='gyros')
    parser.add_argument('--velocity', type=float, default=0.02, help='m/s, DVL and water')
    parser.add_argument('--delay-steps', type=int, default=1, help='instants of delay')
    parser.add_argument('--seed', type=int, default=7)
    args = parser.parse_args()
    rclpy.init()
    node = NoiseRelay(args)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
