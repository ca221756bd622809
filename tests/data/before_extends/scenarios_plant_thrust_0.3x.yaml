/**/runner:
  ros__parameters:
    name: plant_thrust_0.3x
    description: "The paper's scenario, plant thrust x0.3 of the autopilot's model"
    duration: 450.0
/**/plant:
  ros__parameters:
    vehicle:
      prop_thrust_nominal: 1.158
