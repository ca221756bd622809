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
      eta: [0.0, 0.0, 30.0, 0.0, 0.0, 0.0]
