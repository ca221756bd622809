# Defaults of the plant node (auv_dynamics plant): the paper's scenario. Units SI, angles
# in rad unless the name says deg. See docs/plant.md. The vehicle coefficients are the
# `vehicle.*` of remus100.yaml; `control_period` comes from run.yaml.
/**/plant:
  ros__parameters:
    # The plant owns the simulated clock (/clock): it runs on the wall clock itself.
    use_sim_time: false
    # lockstep: advance one control period when the command stamped t_k arrives, however
    # long it takes (simulated time stands still meanwhile: the load changes nothing).
    # realtime: advance one period per wall period with the latest command (a period
    # without a new command is a missed deadline).
    mode: lockstep
    # actuator: sensor_msgs/JointState actuator_cmd through the actuator model;
    # wrench: geometry_msgs/WrenchStamped wrench_cmd applied as X_tau, M_tau, N_tau.
    command_input: actuator
    # coupled: Prestero's 6-DOF model; decoupled: model (3) of docs/method.md (the controller's).
    model: coupled
    integration_step: 0.02          # s, RK4 step; must divide control_period (halving it
                                    # changes the validation figures by < 0.001 %,
                                    # docs/plant.md)
    step_timeout: 20.0              # lockstep: wall s without the command of t_k after which the
                                    # instant is reported held up, naming the node (ERROR; the
                                    # plant goes on waiting). A normal step takes ~5 ms, a loaded
                                    # 2-core machine's worst seen ~1 s (docs/faults.md)
    startup_republish_period: 0.25  # wall s between re-publications of t_0 before the first command
    start_subscribers: 0            # hold t_0 until odometry has this many subscribers (a monitor of yours, say)
    graph_subscribers: 0            # the same, set by the launch file: its graph's listeners (the larger counts)
    start_settle: 0.2               # wall s to wait after that (discovery of the other endpoints;
                                    # a t_0 one of them misses is re-published, see above)
    duration: 0.0                   # simulated s after which the plant stops advancing; 0 = unlimited
    stop_at_path_end: false         # lockstep: stay at the instant path/complete turns true (the launch file: end)
    exit_at_end: false              # end the process once stopped advancing (the launch file: true; docs/graph.md)
    end_readers: 0                  # with exit_at_end: status readers the exit waits for (the runner sets them; 0: one)
    diagnostics_period: 1.0         # simulated s between /diagnostics and plant/status messages
    initial:
      eta: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [x y z] m NED, [phi theta psi] rad
      nu: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]    # ABSOLUTE body velocity [u v w] m/s, [p q r] rad/s
      rpm: 0.0                               # propeller speed, rpm
      stern_plane: 0.0                       # rad
      rudder: 0.0                            # rad
    current:
      model: constant               # constant | gauss_markov
      velocity: [0.2, 0.2, 0.0]     # m/s in world_ned, the constant current
      seed: 1                       # seed of the Gauss-Markov current
      gauss_markov:                 # bounded first-order Gauss-Markov processes
        speed:                      # m/s
          mean: 0.28
          sigma: 0.05
          time_constant: 60.0       # s
          min: 0.0
          max: 0.5
        direction:                  # rad, the way it flows, from north towards east
          mean: 0.785398
          sigma: 0.2
          time_constant: 120.0
          min: 0.0
          max: 1.570796
        elevation:                  # rad, positive flowing downwards
          mean: 0.0
          sigma: 0.02
          time_constant: 60.0
          min: -0.05
          max: 0.05
    uncertainty:                    # multiplier on every hydrodynamic coefficient
      times: [0.0, 120.0, 240.0]    # s, start of each interval (the last is held)
      multipliers: [1.2, 1.0, 0.8]
    # The sensor model (auv_dynamics.sensors, docs/sensors.md): what the navigation gives
    # the autopilot. Off (the paper): odometry and water_velocity carry the truth. On: they
    # carry the measurements and the truth goes to truth/odometry, truth/water_velocity.
    # Presets to layer after a scenario: config/sensors/*.yaml.
    sensors:
      enabled: false
      seed: 1                       # Monte Carlo: the run seed
      position:                     # north, east: DVL-aided dead reckoning
        rate: 10.0                  # Hz (every sensor; on the control grid)
        latency: 0.0                # s (every sensor; whole control periods)
        noise: 0.0                  # m, white
        random_walk: 0.0            # m/sqrt(s), drift as a random walk
        drift_fraction: 0.0         # drift along a random direction per m travelled
        fix_period: 0.0             # s between position fixes; 0 = none
        fix_noise: 0.0              # m, error left by a fix
      depth:                        # pressure sensor
        rate: 10.0
        latency: 0.0
        noise: 0.0                  # m
        bias_sigma: 0.0             # m, a bias drawn per run
      attitude:                     # roll, pitch (AHRS)
        rate: 10.0
        latency: 0.0
        noise_deg: 0.0
        bias_sigma_deg: 0.0
      heading:                      # yaw (AHRS or compass)
        rate: 10.0
        latency: 0.0
        noise_deg: 0.0
        bias_sigma_deg: 0.0
      gyro:                         # body rates p, q, r
        rate: 10.0
        latency: 0.0
        noise_deg_s: 0.0
        bias_sigma_deg_s: 0.0
      dvl:                          # velocity over ground (bottom track), u v w
        rate: 10.0
        latency: 0.0
        noise: 0.0                  # m/s, the floor
        noise_fraction: 0.0         # std grows by this fraction of the speed
        dropout: 0.0                # probability a sample is missing (the last is held)
      water:                        # velocity relative to the water (water track)
        rate: 10.0
        latency: 0.0
        noise: 0.0
        noise_fraction: 0.0
        dropout: 0.0
