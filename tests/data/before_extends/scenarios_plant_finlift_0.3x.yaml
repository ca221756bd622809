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
