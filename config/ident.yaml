# Defaults of the identification manoeuvres (auv_ident maneuvers, docs/ident.md). Depths
# in m (NED, positive down), angles in deg where the name says so, times in s of the
# stamps (simulated time in lockstep, the driver's clock otherwise). The vehicle's limits
# (fin_angle_max_deg, prop_rpm_max) and fin sign (M_uuds) come from vehicle.*.
/**/maneuvers:
  ros__parameters:
    output: ""                    # bag folder of what was sent and received; "" = rosbag2_<date>
    depth: 20.0                   # working depth (room for the full stern-plane climb)
    depth_min: -1.0               # the band: outside it, abort (the start at 0 m is inside)
    depth_max: 60.0
    time_limit: 4000.0            # s after the first instant: abort
    settle: 10.0                  # s straight and level before each manoeuvre
    steady_time: 5.0              # s a response must stay within its tolerance
    # The circles and the pitch steps are flown at the mission's speeds, u_rd and
    # mission.loiter.speed (config/run.yaml, /**), at the rpm the ladder found for each.
    # Durations of the manoeuvres that end when steady are their bounds.
    dive:
      rpm: 1000.0
      duration: 300.0             # bound (also of each return to the working depth)
      band: 0.5                   # m about the working depth
      pitch_tol_deg: 0.5
    rpm_ladder:                   # the trim pass: steady speed per rpm
      rpm: [500.0, 800.0, 1100.0, 1500.0, 1300.0, 700.0]
      hold: 120.0                 # bound
      speed_tol: 0.003            # m/s
    circles:
      rudder_fraction: [0.3, 0.6, 1.0]   # of the fin limit, each to both sides
      hold: 400.0                 # bound
      turn_deg: 360.0             # heading change of a full-rudder circle (f of it at f)
      rate_tol_deg: 0.1           # deg/s
    zigzag:
      rpm: 1000.0
      angles_deg: [10.0, 20.0]    # 10/10 and 20/20 (the rudder clipped to the fin limit)
      switches: 4
      timeout: 60.0               # bound of the first leg
      leg_factor: 4.0             # bound of a later leg, times the first
    pitch_steps:
      stern_deg: [5.0, -5.0, 10.0, -10.0]
      hold: 4.0
      recover: 15.0
      steady_max: 60.0            # bound of the full stern-plane dive and climb
      pitch_tol_deg: 1.0          # of the flight-path elevation over 3 steady_time
      margin: 3.0                 # m: a dive or climb ends this close to the depth band
    depth_steps:
      rpm: 1200.0
      depths: [26.0, 20.0]
      hold: 35.0
    depth_hold:
      k_z: 0.15                   # rad/m
      pitch_max_deg: 20.0
      k_theta: 1.0                # rad/rad
      k_q: 1.0                    # rad/(rad/s)
    heading_hold:                 # the straight runs
      k_psi: 1.0                  # rad/rad
      k_r: 1.0                    # rad/(rad/s)
