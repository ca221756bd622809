# The paper's path, current and +-20 % model-uncertainty schedule, but the plant's
# propeller gives 3x the thrust the autopilot's model says (prop_thrust_nominal 11.58 N
# at 1500 rpm against 3.86 N). The vehicle.* keys of the plant section reach only the
# plant: the autopilot keeps the nominal vehicle.* of remus100.yaml (docs/autopilot.md).
# Method 1 by default; add a file of config/methods/ for another method.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: plant_thrust_3x
    description: "The paper's scenario, plant thrust x3 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 11.58
