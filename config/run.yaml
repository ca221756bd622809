# Settings every node of the graph shares. Defaults of the paper's scenario.
/**:
  ros__parameters:
    use_sim_time: true
    # Control period, s: the plant advances one period per command (lockstep), and
    # every node integrates its adaptive laws with it. The paper gives no rate.
    control_period: 0.1
    # How nodes match their inputs: "exact" (same stamp, simulation) or "latest"
    # (the newest of each input, for a real vehicle whose sensors are not co-stamped).
    sync_mode: exact
    # Desired relative surge speed u_rd, m/s (docs/method.md §6): the mission's speed.
    # The guidance laws hand it to the autopilot (the improved law's adaptive laws are
    # scaled by it); the path node checks the path's feasibility at it.
    u_rd: 1.0
    # Wall seconds between the periodic /diagnostics of the path, guidance and autopilot
    # nodes (they also publish at once on every fault and recovery; docs/faults.md).
    health_period: 1.0
    # How far, s, an input's stamp may be ahead of the time a node knows before the
    # input is refused (auv_common.stamps; docs/faults.md "Stamps"): exact mode, the last
    # instant computed (or the node's /clock); latest mode, the node's clock. A stamp
    # going backwards is always refused. 10 control periods: far above a lockstep's one
    # step and a real vehicle's clock offsets, far below a spoofed or broken stamp.
    max_stamp_jump: 1.0
    # The recorder whose subscriptions a node's answers (path: target, path/errors;
    # guidance: guidance/reference; autopilot: actuator_cmd, wrench_cmd; enu_view:
    # enu/odometry) wait for before the node subscribes to odometry, and so before a
    # lockstep plant starts: the answers are offered volatile (a late `ros2 topic echo`
    # gets the current instant), so the recorder has t_0 only if every answer's
    # publisher matched it first (auv_common.answer_gate). A node name, relative ones
    # under the node's namespace; the launch files set it to recorder when they record.
    # Empty: no recorder, odometry at once. Read-only.
    recorded_by: ''
    # The life of each input on a vehicle's driver (sync_mode latest; docs/faults.md "The
    # driver's graph"): an input with no fresh message (a newer stamp) for its timeout,
    # wall s, is named stale (missing if none ever came) on /diagnostics and in the log,
    # once per episode, and the autopilot commands its safe state; so is an input whose
    # value stays bitwise the same for frozen_time wall s (a driver re-stamping a held
    # sample; 0: never). 2 s: safe.reference_timeout's, 20 periods of 10 Hz odometry, 10
    # of 5 Hz water velocity. Lockstep (exact) does not use them.
    inputs:
      timeout:
        odometry: 2.0
        water_velocity: 2.0
        target: 2.0
        reference: 2.0
      frozen_time: 2.0
    # What the graph does once the path is complete (the vehicle at its end: path node
    # target.end_band, target.end_timeout), from the next instant on and for good (auv_common.mission; the autopilot says so on
    # mission/state and /diagnostics). stop: propeller stopped, fins neutral (the vehicle
    # coasts to rest on its drag, about 17 m from 1 m/s, then drifts with the current).
    # loiter: circle the path's end at its depth, clockwise, on a circle of loiter.radius
    # entered by a half circle of half that radius, at u_rd = loiter.speed. Read-only.
    # Measurement conditioning of odometry and water velocity, the same in every node
    # (auv_common.navigation, docs/field.md). off: the measurements as they come (the
    # paper's nodes saw the plant's exact state). complementary: attitude from the gyros
    # corrected towards the AHRS, position dead-reckoned on the DVL velocity corrected
    # towards the fixes, velocities and rates low-passed (two stages). Read-only.
    navigation:
      filter: "off"
      position_time_constant: 5.0   # s, north/east follow the fixes
      depth_time_constant: 2.0      # s, depth follows the pressure sensor
      attitude_time_constant: 2.0   # s, roll, pitch, heading follow the AHRS
      velocity_time_constant: 0.3   # s, each of two low-pass stages of u, v, w
      rate_time_constant: 0.2       # s, each of two low-pass stages of p, q, r
      latency: 0.0                  # s, age of the measurements (predicted over)
    mission:
      end_behaviour: stop
      loiter:
        radius: 20.0    # m
        speed: 1.0      # m/s

# The runner (python -m auv_bringup.run): what a run is.
/**/runner:
  ros__parameters:
    name: paper_method1          # run name, also the bag folder's name
    description: "Yao et al. 2019, method 1: improved ILOS + BASMC, REMUS-100, current [0.2, 0.2, 0] m/s, +/-20 % model uncertainty"
    duration: 350.0              # simulated s
    stop_at_path_end: true       # also end the run when the virtual target reaches the path's end
    record: true                 # record every topic to a rosbag2 (MCAP) folder
    startup_timeout: 30.0        # wall s for the graph to take its first step
    stall_timeout: 20.0          # wall s without a step before the run is declared stalled, naming
                                 # the node that holds it up (a slow node is no stall: docs/lockstep.md)
    progress_period: 1.0         # wall s between progress lines
    # Wall s the runner waits for discovery on its ROS domain before it starts anything:
    # a participant publishing the graph's topics or /clock there that has not shown up
    # by then is not seen before the start (the nodes and the runner still catch it as
    # a second publisher while the run goes). Fast DDS found one on this machine in
    # 0.2 s as a rule, up to 1 s loaded; above 3 s (its announcement period) it sees
    # every participant even after a lost first exchange. docs/faults.md.
    discovery_time: 1.0
    # Whether the nodes the runner starts offer the ROS 2 parameter services (what
    # `ros2 param` uses). They cost ~10 % of a lockstep step (make bench): off for runs,
    # on for a graph you want to inspect. Nodes started by hand always offer them.
    parameter_services: false
    # Niceness increment of the recorder process (0-19). Above 0 the lockstep chain gets
    # the CPU first and the recorder catches up in the gaps: recording slows the lockstep
    # less on a machine with fewer cores than processes (make bench), but a recorder
    # that falls more than the publishers' history (1000 messages) behind loses messages.
    recorder_nice: 0
    # Also start enu_view (the graph in ENU/FLU for RViz and Foxglove, REP-103), recorded.
    view: false
    # Also start live_view: the graph's topics on a Foxglove WebSocket (docs/graph.md,
    # "The view for RViz and Foxglove"); the enu/* topics and /tf carry data when view is
    # true too.
    live: false

# The live view (auv_bringup live_view; launch argument live:=true, runner.live): the
# graph's topics on a Foxglove WebSocket, ws://<host>:<port>.
/**/live_view:
  ros__parameters:
    # Address the server listens on: 127.0.0.1 is this machine only; 0.0.0.0 opens the
    # view to the network (no authentication: a network you trust).
    host: 127.0.0.1
    # TCP port (Foxglove's default 8765; 0: any free port, the node logs which).
    port: 8765
    # Full topic names to serve; empty: every topic of auv_common.interfaces (under the
    # namespace /auv, with /clock, /tf, /tf_static and /diagnostics).
    topics: []
