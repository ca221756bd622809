# A lawnmower survey at two depths (beyond the paper): five 80 m survey legs, north and
# south in turn, joined by 20 m cross legs (each turn is two 90 deg corners with the
# 10 m fillets, so no straight part is left between them). Legs 1-3 at 10 m, a cross leg
# that descends 5 m (14 deg), legs 4-5 at 15 m. The current is a 0.25 m/s cross current
# (towards the east): on every survey leg the vehicle crabs into it, and the crab angle
# flips sign at every turn. Method 1 by default; add a file of config/methods/ for
# another method:
#   python -m auv_batch.batch config/scenarios/lawnmower.yaml config/methods/method2.yaml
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
      eta: [0.0, 0.0, 10.0, 0.0, 0.0, 0.0]   # at rest at the first waypoint, heading north
    current:
      velocity: [0.0, 0.25, 0.0]
    uncertainty:                          # the paper's +-20 % schedule over the longer run
      times: [0.0, 230.0, 460.0]
      multipliers: [1.2, 1.0, 0.8]
