/**/runner:
  ros__parameters:
    name: plant_thrust_3x
    description: "The paper's scenario, plant thrust x3 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 11.58
