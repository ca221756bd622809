"""The ROS side of the shared conventions: QoS, parameters, stamps, and conversions
between the core's numpy types and the messages. Nodes call these; nothing else here
knows about the maths."""

import importlib
import math
import os

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy, qos_policy_name_from_kind,
                       qos_profile_parameter_events)
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from auv_common import cdr, frames
from auv_common.interfaces import PATH_COMPLETE, PATH_COMPLETE_FIELDS
from auv_common.params import ConfigError, config_dir

# The history of the graph's reliable topics, messages. A reliable writer re-sends what a
# reader missed (a full shared-memory queue, a reader starved of CPU) only once its
# heartbeat asks (Fast DDS: every 3 s), 90 instants later at x30: the history must still
# hold them then. With 100, a recorder on a loaded machine lost 51 of 2494 instants on
# every topic at once (CI run 14).
GRAPH_HISTORY = 1000
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=GRAPH_HISTORY,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The graph's answers (interfaces.Topic qos 'answer': target, path errors, reference,
# commands, the ENU view) are offered volatile with the same history (kept for the
# reliable re-sends): a reader that joins a running graph (`ros2 topic echo`, which asks
# for transient local only when every publisher offers it) gets the current instant, not
# a backlog of up to 1000 old ones. That the recorder has every instant is the answers'
# start gate's work (auv_common.answer_gate): a node whose answers are recorded
# subscribes to odometry, and so lets the lockstep plant start, only once each of its
# answer publishers has matched the recorder's subscription (on a loaded machine a node
# matched the recorder's reader seconds after the recorder saw the node's writer; CI:
# the first 32 instants of the path's answers missing from a bag).
ANSWER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=GRAPH_HISTORY,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=GRAPH_HISTORY,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# Sensor data from a vehicle's driver (most publish best effort, the sensor-data QoS of
# ROS): a best-effort subscription takes best-effort and reliable publishers alike.
SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)


def qos_for(topic):
    """The QoS profile a node subscribes a `auv_common.interfaces.Topic` with (and
    publishes it with, but for the answers: offered_qos)."""
    return {'reliable': RELIABLE, 'answer': RELIABLE, 'latched': LATCHED, 'clock': CLOCK_QOS,
            'parameter_events': qos_profile_parameter_events}[topic.qos]


def offered_qos(topic):
    """The QoS profile a `auv_common.interfaces.Topic` is published with: qos_for's
    (ANSWER for the graph's answers: the same reliable volatile depth-1000 profile)."""
    return ANSWER if topic.qos == 'answer' else qos_for(topic)


def input_qos(topic, sync_mode):
    """The QoS a node subscribes an input Topic with: a sensor input (odometry, water
    velocity) best effort in `latest` mode (a real vehicle's driver; nothing waits for a
    lost sample), its declared QoS otherwise (the lockstep needs every message)."""
    if topic.sensor and sync_mode == 'latest':
        return SENSOR
    return qos_for(topic)


def msg_class(type_name):
    """The message class of 'pkg/msg/Type'."""
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


# QoS events. rclpy gives every publisher and subscription two default event handlers
# (incompatible QoS, incompatible type) that the executor adds to its wait set on every
# wake-up; in the lockstep that is ~10 % of a step (make bench). Publishers here get none
# (the subscribing side reports a mismatch) and subscriptions one: incompatible QoS.
def watched_qos(topic, period_s):
    """offered_qos(topic) with a deadline and an automatic liveliness lease of
    `period_s`: a publisher that promises a message at least every `period_s` s (the
    autopilot's commands on a vehicle's driver), so that the driver's middleware tells
    it when the graph died or hung (a requested-deadline-missed or liveliness-lost event
    on a subscription asking for a deadline or lease of `period_s` or more)."""
    base = offered_qos(topic)
    return QoSProfile(history=base.history, depth=base.depth, reliability=base.reliability,
                      durability=base.durability, deadline=Duration(seconds=period_s),
                      liveliness=LivelinessPolicy.AUTOMATIC,
                      liveliness_lease_duration=Duration(seconds=period_s))


def create_publisher(node, topic, msg_type=None, qos=None):
    """`node`'s publisher of the interfaces.Topic `topic` with its QoS (or `qos`) and no
    QoS-event handlers; msg_type defaults to the topic's type."""
    return node.create_publisher(msg_type or msg_class(topic.type), topic.name,
                                 qos or offered_qos(topic),
                                 event_callbacks=PublisherEventCallbacks(
                                     use_default_callbacks=False))


def create_subscription(node, name, msg_type, callback, qos, raw=False, qos_events=True):
    """`node`'s subscription to topic `name` with one QoS-event handler: a publisher
    offering an incompatible QoS is logged as an error naming the topic and the policy
    (its messages would never arrive); and ROS 2's QoS overrides, the read-only
    parameters qos_overrides.<topic>.subscription.{reliability,history,depth}, so that
    a user can match any publisher. qos_events=False: neither (a recorder that takes its
    QoS from what the publishers offer, for topics it discovers at run time)."""

    def incompatible(event):
        node.get_logger().error(
            f'{name}: a publisher offers a QoS incompatible with this subscription '
            f'({qos_policy_name_from_kind(event.last_policy_kind)}); its messages do not '
            'arrive')
    return node.create_subscription(
        msg_type, name, callback, qos, raw=raw,
        event_callbacks=SubscriptionEventCallbacks(
            incompatible_qos=incompatible if qos_events else None,
            use_default_callbacks=False),
        qos_overriding_options=(QoSOverridingOptions.with_default_policies() if qos_events
                                else None))


def wire_reader(msg_type):
    """For a message class that auv_common.cdr reads (Odometry, TwistStamped,
    JointState): a function of a raw subscription's bytes that gives the message (as
    cdr's read-only view; an encapsulation other than plain CDR through rclpy's
    deserialization), ValueError for bytes that are not such a message. None for other
    classes (subscribe them as usual)."""
    read = cdr.READERS.get(_type_name(msg_type))
    if read is None:
        return None

    def from_wire(data):
        if bytes(data[:2]) in cdr.ENCAPSULATIONS:
            return read(data)
        return deserialize_message(data, msg_type)
    return from_wire


def _type_name(msg_type):
    """'pkg/msg/Type' of a message class."""
    module = msg_type.__module__.split('.')
    return f'{module[0]}/msg/{msg_type.__name__}'


PARAMETER_SERVICES_ENV = 'AUV_PARAMETER_SERVICES'


DDS_PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'   # the variable Fast DDS 2.14 reads


def use_dds_profile():
    """Point Fast DDS at the project's profile (config/dds/fastdds.xml: a reliable
    writer's heartbeat every 0.1 s, not 3 s) unless the environment names one already;
    before rclpy.init, in every node's main and the runner. Returns the file in force."""
    if not os.environ.get(DDS_PROFILE_ENV):
        os.environ[DDS_PROFILE_ENV] = os.path.join(config_dir(), 'dds', 'fastdds.xml')
    return os.environ[DDS_PROFILE_ENV]


def node_options():
    """Keyword arguments for every node's rclpy Node constructor. Parameter services are
    on unless the environment variable AUV_PARAMETER_SERVICES is '0' (the runner sets it
    from runner.parameter_services); ConfigError for any value but '0' or '1'."""
    value = os.environ.get(PARAMETER_SERVICES_ENV, '1')
    if value not in ('0', '1'):
        raise ConfigError(f'environment variable {PARAMETER_SERVICES_ENV} must be 0 or 1, '
                          f'got {value!r}')
    return {'start_parameter_services': value == '1'}


# --- Stamps ---
def stamp_to_ns(stamp):
    """builtin_interfaces/Time -> int nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns):
    """int nanoseconds -> builtin_interfaces/Time."""
    ns = int(ns)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds_to_ns(seconds):
    """Seconds (float) -> int nanoseconds, rounded to the nearest nanosecond."""
    return int(round(seconds * 1e9))


# --- Named vectors (sensor_msgs/JointState, see auv_common.interfaces) ---
def named_vector(stamp, fields, values, rates=None, frame_id=''):
    """A JointState carrying `values` (and optional `rates`) under the names `fields`."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = list(fields)
    msg.position = [float(v) for v in values]
    msg.velocity = [float(v) for v in rates] if rates is not None else [0.0] * len(fields)
    return msg


def read_named_vector(msg, fields):
    """(values, rates) as arrays in the order of `fields` from a named-vector JointState.

    Raises ValueError when a field is missing or a value is not finite.
    """
    index = {name: i for i, name in enumerate(msg.name)}
    missing = [f for f in fields if f not in index]
    if missing:
        raise ValueError(f'named vector lacks fields {missing}')
    values = np.array([msg.position[index[f]] for f in fields], dtype=float)
    rates = (np.array([msg.velocity[index[f]] for f in fields], dtype=float)
             if len(msg.velocity) == len(msg.name) else np.zeros(len(fields)))
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(rates))):
        raise ValueError('named vector has non-finite values')
    return values, rates


# --- Path completion (interfaces.PATH_COMPLETE) ---
def path_complete_message(stamp, complete, distance_to_end):
    """The path/complete named vector: complete (0/1) and the vehicle's distance to the
    path's end (m), stamped with the instant it is about."""
    return named_vector(stamp, PATH_COMPLETE_FIELDS, (1.0 if complete else 0.0,
                                                      distance_to_end))


def read_completion(msg):
    """(instant ns, the vehicle's distance to the path's end m) of a path/complete message
    that says the path is complete, None for one that does not. ValueError for a
    malformed message."""
    values, _ = read_named_vector(msg, PATH_COMPLETE_FIELDS)
    return (stamp_to_ns(msg.header.stamp), float(values[1])) if values[0] >= 0.5 else None


def subscribe_completion(node, callback):
    """`node`'s subscription to path/complete (latched): callback(completion_ns,
    distance_to_end_m) once it says the path is complete (a malformed message is logged
    and ignored)."""

    def on_message(msg):
        try:
            completion = read_completion(msg)
        except ValueError as error:
            node.get_logger().error(f'{PATH_COMPLETE.name}: rejected: {error}')
            return
        if completion is not None:
            callback(*completion)
    return create_subscription(node, PATH_COMPLETE.name, JointState, on_message,
                               qos_for(PATH_COMPLETE))


# --- Vehicle state <-> nav_msgs/Odometry (NED/FRD, see auv_common.frames) ---
def fill_odometry(msg, stamp, eta, nu):
    """Fill an Odometry from eta = [x y z phi theta psi] (NED) and nu = [u v w p q r] (FRD)."""
    msg.header.stamp = stamp
    msg.header.frame_id = frames.WORLD_FRAME
    msg.child_frame_id = frames.BODY_FRAME
    p = msg.pose.pose.position
    p.x, p.y, p.z = float(eta[0]), float(eta[1]), float(eta[2])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = frames.euler_to_quaternion(eta[3], eta[4], eta[5])
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z = float(nu[0]), float(nu[1]), float(nu[2])
    t.angular.x, t.angular.y, t.angular.z = float(nu[3]), float(nu[4]), float(nu[5])
    return msg


def read_odometry(msg):
    """(eta, nu) arrays from an Odometry in world_ned / base_link_frd.

    Raises ValueError for other frames or non-finite numbers.
    """
    if msg.header.frame_id != frames.WORLD_FRAME or msg.child_frame_id != frames.BODY_FRAME:
        raise ValueError(f'odometry must be {frames.WORLD_FRAME} -> {frames.BODY_FRAME}, got '
                         f'{msg.header.frame_id!r} -> {msg.child_frame_id!r}')
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    numbers = (p.x, p.y, p.z, o.x, o.y, o.z, o.w, t.linear.x, t.linear.y, t.linear.z,
               t.angular.x, t.angular.y, t.angular.z)
    if not all(math.isfinite(v) for v in numbers):
        raise ValueError('odometry has non-finite values')
    phi, theta, psi = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
    eta = np.array([p.x, p.y, p.z, phi, theta, psi])
    nu = np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])
    return eta, nu


# Index of the (z, z) entry of an Odometry's 6x6 row-major pose covariance.
Z_VARIANCE = 14


def read_depth_sigma(msg):
    """The standard deviation of z (m) an Odometry declares: the square root of its pose
    covariance (z, z). 0 (nothing declared) for 0 or a negative variance (the convention
    of drivers for "unknown"). Raises ValueError for a non-finite one."""
    variance = float(msg.pose.covariance[Z_VARIANCE])
    if not math.isfinite(variance):
        raise ValueError(f'odometry pose covariance (z, z) is not finite: {variance!r}')
    return math.sqrt(variance) if variance > 0.0 else 0.0


def fill_twist(msg, stamp, nu_r):
    """Fill a TwistStamped (water velocity, base_link_frd) from nu_r = [u_r v_r w_r p q r]."""
    msg.header.stamp = stamp
    msg.header.frame_id = frames.BODY_FRAME
    t = msg.twist
    t.linear.x, t.linear.y, t.linear.z = float(nu_r[0]), float(nu_r[1]), float(nu_r[2])
    t.angular.x, t.angular.y, t.angular.z = float(nu_r[3]), float(nu_r[4]), float(nu_r[5])
    return msg


def read_twist(msg):
    """nu_r array from a TwistStamped in base_link_frd (ValueError if not finite/wrong frame)."""
    if msg.header.frame_id != frames.BODY_FRAME:
        raise ValueError(f'water velocity must be in {frames.BODY_FRAME}, '
                         f'got {msg.header.frame_id!r}')
    t = msg.twist
    nu_r = np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])
    if not np.all(np.isfinite(nu_r)):
        raise ValueError('water velocity has non-finite values')
    return nu_r
