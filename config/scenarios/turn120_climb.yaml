# Sharp turns with a climb (beyond the paper): a triangle of 60 m legs at 30 m depth
# whose corners turn by 120 deg; the second leg climbs 10 m (9.6 deg). The paper's
# current and +-20 % model uncertainty. Method 1 by default (config/methods/ for others).
/**/runner:
  ros__parameters:
    name: turn120_climb
    description: "Two 120 deg turns, one climbing leg, current [0.2, 0.2, 0] m/s"
    duration: 260.0
/**/path:
  ros__parameters:
    path:
      waypoints: [0.0, 0.0, 30.0,
                  60.0, 0.0, 30.0,
                  30.0, 51.9615, 20.0,
                  0.0, 0.0, 20.0]
      segment_types: [line, line, line]
/**/plant:
  ros__parameters:
    initial:
      eta: [0.0, 0.0, 30.0, 0.0, 0.0, 0.0]   # at rest at the first waypoint, heading north
