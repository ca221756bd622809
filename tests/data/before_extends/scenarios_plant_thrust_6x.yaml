/**/runner:
  ros__parameters:
    name: plant_thrust_6x
    description: "The paper's scenario, plant thrust x6 of the autopilot's model"
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 23.16
