"""The REP-103 view of the graph for RViz and Foxglove (``auv_bringup enu_view``, optional:
launch argument ``view:=true``, runner.view).

The graph's messages are NED/FRD (frame names world_ned, base_link_frd); tools expect ENU
world and FLU body (REP-103). This node converts with auv_common.frames, the one place of
frame conventions, and publishes under the graph's namespace:

- ``enu/odometry`` (nav_msgs/Odometry): world_enu -> base_link, on every odometry: the
  position in ENU, the attitude of the FLU body in ENU, the body twist in FLU;
- ``enu/path`` (nav_msgs/Path, transient local): the desired path in world_enu;
- ``enu/markers`` (visualization_msgs/MarkerArray, world_enu), on every odometry: the
  vehicle (an arrow along its x axis), the virtual target (a sphere), the line-of-sight
  point of guidance (a sphere; guidance/internals los_x, los_y, los_z) and the line of
  sight from the vehicle to it; each marker stamped with the message it shows (the
  newest of its kind);
- ``/tf`` (tf2_msgs/TFMessage), on every odometry: world_enu -> base_link, the pose of
  ``enu/odometry``, stamped with the odometry's instant;
- ``/tf_static`` (transient local, once at start): the fixed frames world_enu ->
  world_ned and base_link -> base_link_frd (auv_common.frames.STATIC_TRANSFORMS), so that
  tools can place the graph's NED/FRD messages too.

Set RViz's fixed frame to world_enu. It takes its inputs as they come (best effort
odometry: a vehicle's driver), never holds the graph back once it runs; with
`recorded_by` set (the launch files set it when they record) it subscribes to odometry
only once the recorder's subscription has matched enu/odometry's publisher
(auv_common.answer_gate), so that the bag has enu/odometry from t_0.
"""

from geometry_msgs.msg import Point, PoseStamped, TransformStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from auv_common import answer_gate, frames, interfaces
from auv_common.graph_node import GraphNode, run_node
from auv_common.ros_io import (SENSOR, create_publisher, create_subscription, qos_for,
                               read_named_vector, read_odometry)

def enu_odometry(msg_in, eta, nu):
    """An Odometry in world_enu -> base_link (FLU) of the vehicle eta (NED), nu (FRD),
    with the stamp of `msg_in`."""
    out = Odometry()
    out.header.stamp = msg_in.header.stamp
    out.header.frame_id = frames.WORLD_ENU_FRAME
    out.child_frame_id = frames.BODY_FLU_FRAME
    p, o = out.pose.pose.position, out.pose.pose.orientation
    (p.x, p.y, p.z), (o.x, o.y, o.z, o.w) = frames.enu_pose(eta[3], eta[4], eta[5], *eta[:3])
    t = out.twist.twist
    t.linear.x, t.linear.y, t.linear.z = (float(v) for v in frames.frd_to_flu(nu[:3]))
    t.angular.x, t.angular.y, t.angular.z = (float(v) for v in frames.frd_to_flu(nu[3:]))
    return out


def transform(stamp, parent, child, translation, rotation):
    """A TransformStamped parent -> child: the child frame's origin (m) and axes
    (quaternion x, y, z, w) in the parent's."""
    out = TransformStamped()
    out.header.stamp = stamp
    out.header.frame_id, out.child_frame_id = parent, child
    t, q = out.transform.translation, out.transform.rotation
    t.x, t.y, t.z = (float(v) for v in translation)
    q.x, q.y, q.z, q.w = (float(v) for v in rotation)
    return out


def static_transforms(stamp):
    """The TFMessage of /tf_static: auv_common.frames.STATIC_TRANSFORMS at `stamp`."""
    return TFMessage(transforms=[transform(stamp, parent, child, (0.0, 0.0, 0.0), rotation)
                                 for parent, child, rotation in frames.STATIC_TRANSFORMS])


def vehicle_transform(odometry):
    """The TFMessage of /tf: world_enu -> base_link, the pose of the ENU odometry
    `odometry` (enu_odometry's), at its stamp."""
    p, o = odometry.pose.pose.position, odometry.pose.pose.orientation
    return TFMessage(transforms=[transform(odometry.header.stamp, frames.WORLD_ENU_FRAME,
                                           frames.BODY_FLU_FRAME, (p.x, p.y, p.z),
                                           (o.x, o.y, o.z, o.w))])


def enu_point(ned):
    x, y, z = (float(v) for v in frames.ned_to_enu(ned))
    return Point(x=x, y=y, z=z)


def marker(stamp, ident, kind, rgba, scale, ns='auv'):
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = frames.WORLD_ENU_FRAME
    m.ns, m.id, m.type, m.action = ns, ident, kind, Marker.ADD
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    m.scale.x, m.scale.y, m.scale.z = scale
    m.pose.orientation.w = 1.0
    return m


# Marker ids of enu/markers.
VEHICLE, TARGET, LOS_POINT, LINE_OF_SIGHT = 0, 1, 2, 3


class EnuView(GraphNode):
    """Publishes the graph in ENU/FLU for tools."""

    # Of its own only the answers' start gate (use_sim_time, qos_overrides: GraphNode).
    PARAMETERS = answer_gate.PARAMETERS
    READ_ONLY = answer_gate.READ_ONLY

    def __init__(self):
        super().__init__('enu_view')
        self.target_ned = None
        self.los_ned = None
        self.pub_odometry = create_publisher(self, interfaces.ENU_ODOMETRY, Odometry)
        self.pub_path = create_publisher(self, interfaces.ENU_PATH, Path)
        self.pub_markers = create_publisher(self, interfaces.MARKERS, MarkerArray)
        self.pub_tf = create_publisher(self, interfaces.TF, TFMessage)
        self.pub_tf_static = create_publisher(self, interfaces.TF_STATIC, TFMessage)
        # Latched: published once, every later subscriber gets it.
        self.pub_tf_static.publish(static_transforms(self.get_clock().now().to_msg()))
        # Odometry once the recorder's subscription has matched enu/odometry's publisher.
        self.gate = answer_gate.AnswerGate(self, (self.pub_odometry,),
                                           self.parameter_values['recorded_by'])
        self.gate.when_open(lambda: create_subscription(
            self, interfaces.ODOMETRY.name, Odometry, self.on_odometry, SENSOR))
        create_subscription(self, interfaces.TARGET.name, Odometry, self.on_target,
                            qos_for(interfaces.TARGET))
        create_subscription(self, interfaces.GUIDANCE_INTERNALS.name, JointState,
                            self.on_internals, qos_for(interfaces.GUIDANCE_INTERNALS))
        create_subscription(self, interfaces.PATH.name, Path, self.on_path,
                            qos_for(interfaces.PATH))

    def on_path(self, msg):
        out = Path()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = frames.WORLD_ENU_FRAME
        for pose in msg.poses:
            p, o = pose.pose.position, pose.pose.orientation
            phi, theta, psi = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
            enu = PoseStamped()
            enu.header.stamp = pose.header.stamp
            enu.header.frame_id = frames.WORLD_ENU_FRAME
            enu.pose.position = enu_point((p.x, p.y, p.z))
            q = enu.pose.orientation
            q.x, q.y, q.z, q.w = frames.attitude_enu_flu(phi, theta, psi)
            out.poses.append(enu)
        self.pub_path.publish(out)

    def on_target(self, msg):
        p = msg.pose.pose.position
        self.target_ned = (msg.header.stamp, (p.x, p.y, p.z))

    def on_internals(self, msg):
        try:
            values, _ = read_named_vector(msg, interfaces.LOS_FIELDS)
        except ValueError:
            return
        self.los_ned = (msg.header.stamp, tuple(values))

    def on_odometry(self, msg):
        try:
            eta, nu = read_odometry(msg)
        except ValueError as error:
            self.get_logger().error(f'odometry rejected: {error}', throttle_duration_sec=5.0)
            return
        odometry = enu_odometry(msg, eta, nu)
        self.pub_odometry.publish(odometry)
        stamp = msg.header.stamp
        self.pub_tf.publish(vehicle_transform(odometry))   # the same pose, computed once
        markers = MarkerArray()
        vehicle = marker(stamp, VEHICLE, Marker.ARROW, (1.0, 0.8, 0.0, 1.0), (1.6, 0.2, 0.2))
        vehicle.pose = odometry.pose.pose
        markers.markers.append(vehicle)
        if self.target_ned is not None:
            target_stamp, position = self.target_ned
            target = marker(target_stamp, TARGET, Marker.SPHERE, (0.1, 0.9, 0.1, 1.0),
                            (0.6,) * 3)
            target.pose.position = enu_point(position)
            markers.markers.append(target)
        if self.los_ned is not None:
            los_stamp, position = self.los_ned
            los = marker(los_stamp, LOS_POINT, Marker.SPHERE, (0.9, 0.1, 0.1, 1.0), (0.5,) * 3)
            los.pose.position = enu_point(position)
            line = marker(stamp, LINE_OF_SIGHT, Marker.LINE_STRIP, (0.9, 0.1, 0.1, 0.8),
                          (0.05, 0.0, 0.0))
            line.points = [odometry.pose.pose.position, los.pose.position]
            markers.markers += [los, line]
        self.pub_markers.publish(markers)


def main(args=None):
    """Entry point `enu_view` of auv_bringup."""
    run_node(EnuView, 'enu_view', args)


if __name__ == '__main__':
    main()
