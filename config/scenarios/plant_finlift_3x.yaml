# The paper's path, current and +-20 % model-uncertainty schedule, but the plant's fins
# give 3x the lift the autopilot's model says (fin-lift coefficients Y_uudr, Z_uuds,
# M_uuds, N_uudr x3). The vehicle.* keys of the plant section reach only the plant: the
# autopilot keeps the nominal vehicle.* of remus100.yaml (docs/autopilot.md). Method 1
# by default; add a file of config/methods/ for another method.
# The paper's BASMC limit-cycles all three actuators on this plant (the stern plane on 92 %
# of the run); the PID and the basmc_aware law do not (docs/autopilot.md).
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: plant_finlift_3x
    description: "The paper's scenario, plant fin lift x3 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      Y_uudr: 28.92
      Z_uuds: -28.92
      M_uuds: -18.45
      N_uudr: -18.45
