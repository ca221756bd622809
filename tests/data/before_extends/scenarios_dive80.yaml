/**/runner:
  ros__parameters:
    name: dive80
    description: "A level leg, then an 80 deg dive to 65 m: infeasible at u_rd = 1 m/s"
    duration: 300.0
/**/path:
  ros__parameters:
    path:
      waypoints: [0.0, 0.0, 5.0,
                  30.0, 0.0, 5.0,
                  40.5796, 0.0, 65.0]
      segment_types: [line, line]
/**/plant:
  ros__parameters:
    initial:
      eta: [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]
