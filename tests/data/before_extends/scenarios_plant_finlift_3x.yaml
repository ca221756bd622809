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
