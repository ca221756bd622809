# The paper's path, current and +-20 % model-uncertainty schedule, but the plant's fins
# give 0.3x the lift the autopilot's model says (fin-lift coefficients Y_uudr, Z_uuds,
# M_uuds, N_uudr x0.3). The vehicle.* keys of the plant section reach only the plant:
# the autopilot keeps the nominal vehicle.* of remus100.yaml (docs/autopilot.md). Method
# 1 by default; add a file of config/methods/ for another method.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: plant_finlift_0.3x
    description: "The paper's scenario, plant fin lift x0.3 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      Y_uudr: 2.892
      Z_uuds: -2.892
      M_uuds: -1.845
      N_uudr: -1.845
