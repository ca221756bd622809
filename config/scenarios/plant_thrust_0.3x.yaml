# The paper's path, current and +-20 % model-uncertainty schedule, but the plant's
# propeller gives 0.3x the thrust the autopilot's model says (prop_thrust_nominal 1.158
# N at 1500 rpm against 3.86 N). The vehicle.* keys of the plant section reach only the
# plant: the autopilot keeps the nominal vehicle.* of remus100.yaml (docs/autopilot.md).
# At full thrust this plant makes only 0.86 m/s through the water (u_rd = 1 m/s cannot
# be reached: the propeller stays at its limit), hence the longer duration. Method 1 by
# default; add a file of config/methods/ for another method.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: plant_thrust_0.3x
    description: "The paper's scenario, plant thrust x0.3 of the autopilot's model"
    duration: 450.0
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 1.158
