"""The graph's topics: one definition of every name, type and QoS, and of the fields of
every named vector.

Names are relative to the nodes' namespace (``/auv`` by default, `NAMESPACE`) except
``/clock``. The first seven are the public contract (CONTRACT.md); the rest are ours.

Named vectors: topics whose type is ``sensor_msgs/JointState`` but that are not joints
carry a stamped vector of named quantities: ``name[i]`` is the quantity,
``position[i]`` its value (SI units, angles in rad) and ``velocity[i]`` its time
derivative where the table says so (else 0). The field tuples below are the order on the
wire; readers look fields up by name.
"""

from dataclasses import dataclass

NAMESPACE = '/auv'


def full_name(name, namespace=NAMESPACE):
    """A topic name of interfaces made absolute under `namespace`."""
    return name if name.startswith('/') else f'{namespace.rstrip("/")}/{name}'


@dataclass(frozen=True)
class Topic:
    """A topic of the graph: relative name, ROS type and QoS kind."""

    name: str
    type: str
    sensor: bool = False    # a measurement a vehicle's driver publishes (ros_io.input_qos)
    qos: str = 'reliable'  # 'reliable' (depth 1000), 'latched' (transient local, depth 1),
    #                        'answer' (a node's lockstep output: reliable volatile,
    #                        depth 1000, held back by the answers' start gate until the
    #                        recorder's subscription matched; ros_io.ANSWER,
    #                        auv_common.answer_gate),
    #                        'clock', 'parameter_events' (rclpy's profiles of those topics)
    doc: str = ''
    # Exactly one publisher on a graph (auv_common.single_publisher checks it): a second
    # one is a second graph or a stray process on the domain. False: many by design.
    single: bool = True


def single_publisher_topics():
    """The Topics of this module that must have exactly one publisher."""
    return [t for t in globals().values() if isinstance(t, Topic) and t.single]


# --- Public contract (CONTRACT.md) ---
ODOMETRY = Topic('odometry', 'nav_msgs/msg/Odometry', sensor=True,
                 doc='pose of base_link_frd in world_ned; absolute twist in base_link_frd')
WATER_VELOCITY = Topic('water_velocity', 'geometry_msgs/msg/TwistStamped', sensor=True,
                       doc='body-frame velocity relative to the water (u_r, v_r, w_r; p, q, r)')
WRENCH_CMD = Topic('wrench_cmd', 'geometry_msgs/msg/WrenchStamped', qos='answer',
                   doc='commanded X_tau (force.x), M_tau (torque.y), N_tau (torque.z), FRD')
ACTUATOR_CMD = Topic('actuator_cmd', 'sensor_msgs/msg/JointState', qos='answer',
                     doc='propeller (velocity, rad/s), stern_plane, rudder (position, rad)')
ACTUATOR_STATE = Topic('actuator_state', 'sensor_msgs/msg/JointState',
                       doc="the actuators' actual state, same joints")
PATH = Topic('path', 'nav_msgs/msg/Path', qos='latched', doc='the desired path, world_ned')
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', qos='clock', doc='simulated time')

# --- Plant: ground truth and status ---
TRUE_CURRENT = Topic('truth/current', 'geometry_msgs/msg/Vector3Stamped',
                     doc='true current velocity in world_ned, m/s')
TRUE_STATE = Topic('truth/state', 'sensor_msgs/msg/JointState',
                   doc='named vector TRUE_STATE_FIELDS')
TRUE_ODOMETRY = Topic('truth/odometry', 'nav_msgs/msg/Odometry',
                      doc='the exact pose and absolute twist, as odometry; published only '
                          'with the sensor model on (odometry then carries measurements)')
TRUE_WATER_VELOCITY = Topic('truth/water_velocity', 'geometry_msgs/msg/TwistStamped',
                            doc='the exact velocity relative to the water, as '
                                'water_velocity; only with the sensor model on')
PLANT_STATUS = Topic('plant/status', 'sensor_msgs/msg/JointState', qos='latched',
                     doc='named vector PLANT_STATUS_FIELDS, every diagnostics_period, on '
                         'every refused command and when the plant stops')

# --- Path node ---
TARGET = Topic('target', 'nav_msgs/msg/Odometry', qos='answer',
               doc='virtual target: pose = P_P with the {SF} attitude (theta_F, psi_F) in '
                   'world_ned; twist (child path_sf) = u_F, q_F (angular.y), r_F (angular.z)')
PATH_ERRORS = Topic('path/errors', 'sensor_msgs/msg/JointState', qos='answer',
                    doc='named vector PATH_ERROR_FIELDS')
PATH_COMPLETE = Topic('path/complete', 'sensor_msgs/msg/JointState', qos='latched',
                      doc='named vector PATH_COMPLETE_FIELDS: complete = 0 at start, then 1 '
                          'once, stamped with the instant t_c the path is complete (the '
                          'vehicle within target.end_band of the end, or target.end_timeout '
                          'after the virtual target got there)')

# --- Guidance node ---
REFERENCE = Topic('guidance/reference', 'sensor_msgs/msg/JointState', qos='answer',
                  doc='named vector REFERENCE_FIELDS: what the autopilot tracks')
GUIDANCE_INTERNALS = Topic('guidance/internals', 'sensor_msgs/msg/JointState',
                           doc='named vector, fields chosen by the law (see auv_guidance)')

# --- Autopilot node ---
AUTOPILOT_INTERNALS = Topic('autopilot/internals', 'sensor_msgs/msg/JointState',
                            doc='named vector, fields chosen by the law (see auv_controller)')

# The guidance node appends these to its law's internals: the line-of-sight point the
# desired attitude aims at, world_ned, m (auv_guidance.ilos.los_point; for tools).
LOS_FIELDS = ('los_x', 'los_y', 'los_z')

# --- Autopilot: the mission's state ---
MISSION_STATE = Topic('mission/state', 'std_msgs/msg/String', qos='latched',
                      doc="'following' until the path is complete, then the end behaviour "
                          "('stop' or 'loiter', auv_common.mission), for good")

# --- The REP-103 view for tools (auv_bringup enu_view; optional) ---
ENU_ODOMETRY = Topic('enu/odometry', 'nav_msgs/msg/Odometry', qos='answer',
                     doc='the vehicle in world_enu -> base_link (FLU): pose and body twist')
ENU_PATH = Topic('enu/path', 'nav_msgs/msg/Path', qos='latched',
                 doc='the desired path in world_enu (tangent attitude as FLU)')
MARKERS = Topic('enu/markers', 'visualization_msgs/msg/MarkerArray',
                doc='markers in world_enu: the vehicle, the virtual target, the LOS point '
                    'and the line of sight')
# tf2's own topics, global names as every tf2 tool expects (tf2_msgs is generated in the
# workspace: src/tf2_msgs). Not single: a vehicle's other drivers may broadcast too.
TF = Topic('/tf', 'tf2_msgs/msg/TFMessage', single=False,
           doc='world_enu -> base_link (the vehicle, ENU/FLU) at each odometry instant')
TF_STATIC = Topic('/tf_static', 'tf2_msgs/msg/TFMessage', qos='latched', single=False,
                  doc='the fixed frames: world_enu -> world_ned, base_link -> base_link_frd')

# --- What each node publishes once per instant it answers (lockstep: one message per
# plant instant; the recorder's start gate and the nodes' (auv_common.answer_gate), and
# for path, guidance and autopilot the verdict's count of a recording) ---
ANSWERS = {'path': (TARGET, PATH_ERRORS), 'guidance': (REFERENCE,),
           'autopilot': (ACTUATOR_CMD, WRENCH_CMD), 'enu_view': (ENU_ODOMETRY,)}

# --- Run bookkeeping ---
SCENARIO = Topic('scenario', 'std_msgs/msg/String', qos='latched',
                 doc='the scenario of the run as YAML text (so a bag describes its run)')
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', single=False,
                    doc='node health (missed deadlines, bad input, safe state)')
PARAMETER_EVENTS = Topic('/parameter_events', 'rcl_interfaces/msg/ParameterEvent',
                         qos='parameter_events', single=False,
                         doc="every node's parameters as declared and as changed at run time "
                             '(rclpy publishes them)')

# --- Joint names of the actuator messages ---
PROPELLER = 'propeller'
STERN_PLANE = 'stern_plane'
RUDDER = 'rudder'
ACTUATOR_JOINTS = (PROPELLER, STERN_PLANE, RUDDER)

# --- Named-vector fields ---
TRUE_STATE_FIELDS = (
    'alpha',        # true angle of attack -atan(w/u), over ground (docs/method.md §2)
    'beta',         # true sideslip atan(v/u), over ground
    'alpha_r',      # the same from the velocity relative to the water
    'beta_r',
    'multiplier',   # the factor in force on the hydrodynamic coefficients
    'u_c', 'v_c', 'w_c',  # current in the body frame, m/s
)
PLANT_STATUS_FIELDS = (
    'steps',             # control periods advanced
    'missed_deadlines',  # realtime: periods advanced with no new command (lockstep: 0)
    'real_time_factor',  # simulated over wall time since the start
    'rejected_commands',  # commands not applied for their content: malformed (joints
    #                       missing, arrays of unequal length), not finite, or beyond the
    #                       actuators' limits (docs/faults.md)
    'refused_stamps',    # commands refused as stamped after the instant being computed
)
PATH_ERROR_FIELDS = (
    'x_e', 'y_e', 'z_e',   # position error in {SF}, m (velocity = its derivative per (5))
    'theta_e', 'psi_e',    # attitude errors theta_e^B, psi_e^B (R2 scaled), rad
    's',                   # arc length of the target, m (velocity = u_F)
    'd_x_hat',             # adaptive estimate of (7), m/s
    'u_F',                 # target speed, m/s
    'segment',             # index of the path segment of the target
    'path_length',         # total length L, m
)
PATH_COMPLETE_FIELDS = (
    'complete',         # 1 once the path is complete (auv_path.mission_target), else 0
    'distance_to_end',  # the vehicle's distance to the path's end point then, m (-1 before)
)
REFERENCE_FIELDS = (
    'u_rd',        # desired relative surge speed, m/s (velocity: its derivative)
    'theta_ed',    # desired pitch error theta_ed^B of (8), rad (velocity: derivative)
    'psi_ed',      # desired yaw error psi_ed^B of (8), rad (velocity: derivative)
    'theta_d',     # desired absolute pitch theta_F + theta_ed^B (velocity: derivative)
    'psi_d',       # desired absolute yaw psi_F + psi_ed^B / cos(theta_F) (velocity: derivative)
    'theta_e',     # attitude error theta_e^B now, rad
    'psi_e',       # attitude error psi_e^B now, rad
    'theta_F',     # elevation of the path tangent at the target, rad
    'psi_F',       # azimuth of the path tangent at the target, rad
    'q_F',         # pitch rate of {SF}, rad/s
    'r_F',         # yaw rate of {SF} (r_F = u_F cos(theta_F) dpsi_F/ds), rad/s
)
