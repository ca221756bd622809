/**/runner:
  ros__parameters:
    name: start_off_away
    description: "The paper's path, start 30 m west of waypoint 1 heading west"
    duration: 450.0
/**/plant:
  ros__parameters:
    initial:
      eta: [0.0, -50.0, 5.0, 0.0, 0.0, -1.5708]
