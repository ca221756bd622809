# The paper's path, current and +-20 % model-uncertainty schedule, but the plant's
# propeller gives 6x the thrust the autopilot's model says (prop_thrust_nominal 23.16 N
# at 1500 rpm against 3.86 N). The vehicle.* keys of the plant section reach only the
# plant: the autopilot keeps the nominal vehicle.* of remus100.yaml (docs/autopilot.md).
# With this plant the paper's BASMC chatters the propeller between 0 and
# ~880 rpm throughout the run (at 0 on 51 % of the instants; it starts at about 5x thrust,
# at 3x its surge loop rings but settles); the PID and the basmc_aware law hold the speed
# (docs/autopilot.md).
# Method 1 by default; add a file of config/methods/ for another method.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: plant_thrust_6x
    description: "The paper's scenario, plant thrust x6 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 23.16
