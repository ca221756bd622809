/**/runner:
  ros__parameters:
    name: strong_current_3d
    description: "The paper's path, current [0.3, 0.3, 0.05] m/s, +-20 % model uncertainty"
/**/plant:
  ros__parameters:
    current:
      velocity: [0.3, 0.3, 0.05]
