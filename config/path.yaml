# Defaults of the path node: the desired path (docs/method.md §6, Table 1) and the
# virtual target (7). See docs/path.md for how the path is built from these.
/**/path:
  ros__parameters:
    path:
      # Waypoints, NED (x north, y east, z down), m: flat [x1, y1, z1, x2, y2, z2, ...].
      waypoints: [0.0, -20.0, 5.0,
                  0.0, -20.0, 45.0,
                  80.0, -20.0, 45.0,
                  80.0, 0.0, 45.0,
                  40.0, 0.0, 45.0,
                  40.0, 20.0, 45.0,
                  80.0, 20.0, 45.0]
      # One per leg (waypoint i to i+1): 'line' or 'helix'.
      segment_types: [helix, line, line, line, line, line]
      # Radius of the arcs that round every corner (and the helix-line junctions), m.
      fillet_radius: 10.0
      # How corners and helix-line junctions are rounded (docs/path.md): arc (circular
      # fillets and junction arcs: the paper's path, curvature steps at their ends) or
      # clothoid (curvature-continuous: Euler spirals; corners keep the fillets' tangent
      # points, junction turns keep the peak curvature 1 / fillet_radius).
      transition: arc
      clothoid:
        spiral_length: 6.0    # m over which each spiral ramps the curvature (clothoid only)
      helix:
        radius: 20.0          # m
        pitch: 40.0           # depth gained per turn, m (positive = descending)
        turns: 1.0            # number of turns
        sense: clockwise      # seen from above: clockwise (psi increasing) | counterclockwise
        start_heading: 0.0    # azimuth at the start of a helix that begins the path, rad
      # Spacing of the poses of the published nav_msgs/Path, m.
      sample_spacing: 0.5
      # At start, the path is checked against what the vehicle (vehicle.*) holds at u_rd
      # (smallest turn and vertical radius, steepest climb and dive with a fin at its
      # limit; docs/path.md): warn (log every segment that asks for more) or refuse (the
      # node does not start, a scenario is not loaded).
      feasibility: warn
      # The mission's current, m/s: the check and the fit allow for it plus
      # feasibility_current_margin (below u_rd): the path's radii and slopes are what the
      # vehicle holds over ground with a current this strong from behind. The paper's
      # |[0.2, 0.2, 0]| = 0.283 m/s (config/plant.yaml's current). The scenario loader
      # refuses a fitted path (fit_to_vehicle) whose plant current is stronger, and warns
      # for a path only checked; a real vehicle's driver gives the mission's current.
      feasibility_current: 0.283
      # Added to feasibility_current for the check and the fit, m/s (>= 0): a current
      # forecast is not exact, and a crab angle that changes in a turn needs fin too.
      feasibility_current_margin: 0.05
      # An identified vehicle file (auv_ident's identify writes it) whose
      # '# maneuvering.*' table of what the vehicle did at each speed gives the limits of
      # the check and the fit, interpolated at u_rd (docs/path.md); '': the model's
      # steady states of vehicle.*. A file name, absolute or from the working directory.
      maneuvering_table: ''
      # Fit the path to the vehicle (auv_path.fitting, docs/path.md): where the path asks
      # for more than the vehicle (vehicle.* at u_rd, in feasibility_current) holds with
      # the margin, steep line legs are laid down (their end waypoint moves along the
      # leg, the later ones with it), the helix radius and the fillet radius grow, and
      # legs too short for the grown fillets are lengthened (the same way). The node
      # logs each change. A path already within the margin is kept as it is.
      fit_to_vehicle: false
      # Radii at least fit_margin times the smallest the vehicle holds, climb and dive at
      # most 1 / fit_margin of the steepest (>= 1; the paper's path keeps 1.5 for the
      # REMUS-100).
      fit_margin: 1.5
    target:
      k1: 0.1                 # adaptive gain of (7): d_x_hat rate = k1 x_e, 1/s^2
      k2: 0.2                 # along-track gain of (7), 1/s
      # Where the target starts: path_start (at s0, the paper: waypoint 1) or nearest
      # (the point of the path nearest to the vehicle at the first odometry).
      start: path_start
      s0: 0.0                 # initial arc length for start = path_start, m
      # The path is complete when the vehicle is within this distance of the path's end
      # point, m: a target at the end holds there until it is (auv_path.mission_target).
      end_band: 3.0
      # s the target holds at the end for a vehicle outside end_band; then the state is
      # named (`end not reached: 8.4 m from the end`, WARN) and the path is complete
      # anyway, so that the end behaviour starts. At u_rd = 1 m/s, 30 s lets a vehicle
      # up to ~30 m behind the end close in (lags of 2-17 m are seen on fitted paths and
      # after outages), and bounds how far one that misses the end goes on before stop.
      end_timeout: 30.0
    # Where a run that happened as configured keeps the vehicle (auv_path.envelope): the
    # path node reports a breach on /diagnostics (WARN, counted) and the runner's verdict
    # calls such a run degraded (docs/faults.md). Checked until the path's end (with
    # mission.end_behaviour stop; for good with loiter). The paper's runs stay within
    # 22 m (the start, 20 m off the path's first waypoint) and at z >= 0.
    envelope:
      max_path_distance: 50.0 # m, hypot(y_e, z_e): the distance from the path
      min_depth: 0.0          # m, world_ned z: the vehicle above it (z < 0: out of the water) leaves the envelope
      # m: a declared depth sigma (odometry pose covariance (z, z)) beyond this is no depth
      # sensor's (a pressure sensor's is centimetres): named, and the surface check uses
      # this instead of switching itself off
      max_depth_sigma: 1.0
