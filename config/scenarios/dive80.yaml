# An infeasible path (beyond the paper): a level leg, then a straight dive at
# 80 deg from 5 m to 65 m. At u_rd = 1 m/s the REMUS-100 holds at most a 26.8 deg dive
# with the stern plane at its limit (auv_path.feasibility, docs/path.md), so the vehicle
# falls behind in depth; the target still reaches the end. The path node warns at start
# (path.feasibility: warn, the default; refuse stops it) and the completion says how far
# the vehicle is from the end:
#   python -m auv_batch.batch --fast config/scenarios/dive80.yaml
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
      eta: [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]   # at rest at the first waypoint, heading north
