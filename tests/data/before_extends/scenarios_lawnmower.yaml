/**/runner:
  ros__parameters:
    name: lawnmower
    description: "Lawnmower survey, 5 legs of 80 m at 10 and 15 m depth, 0.25 m/s cross current"
    duration: 700.0
/**/path:
  ros__parameters:
    path:
      waypoints: [0.0, 0.0, 10.0,
                  80.0, 0.0, 10.0,
                  80.0, 20.0, 10.0,
                  0.0, 20.0, 10.0,
                  0.0, 40.0, 10.0,
                  80.0, 40.0, 10.0,
                  80.0, 60.0, 15.0,
                  0.0, 60.0, 15.0,
                  0.0, 80.0, 15.0,
                  80.0, 80.0, 15.0]
      segment_types: [line, line, line, line, line, line, line, line, line]
/**/plant:
  ros__parameters:
    initial:
      eta: [0.0, 0.0, 10.0, 0.0, 0.0, 0.0]
    current:
      velocity: [0.0, 0.25, 0.0]
    uncertainty:                          # the paper's +-20 % schedule over the longer run
      times: [0.0, 230.0, 460.0]
      multipliers: [1.2, 1.0, 0.8]
