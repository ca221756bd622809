# The configuration the project recommends for a vehicle at sea (docs/field.md):
# the paper's method 1 (improved ILOS (8) + BASMC (10)-(12)) on measured navigation data.
# Every node conditions its odometry and water velocity alike (navigation.*: attitude on
# the gyros corrected towards the AHRS, position dead-reckoned on the DVL velocity and
# corrected towards the fixes, velocities and rates low-passed), and the BASMC's surge
# switching term gets a boundary layer (no propeller bang-bang through the sqrt thrust
# map) and its differentiated reference a low-pass. Layer it after a scenario file (and
# a sensor preset to simulate the navigation):
#   python -m auv_bringup.run config/scenarios/paper_method1.yaml config/methods/field.yaml config/sensors/white_0.1m.yaml
/**:
  ros__parameters:
    navigation:
      filter: complementary
      position_time_constant: 20.0
      depth_time_constant: 2.0
      attitude_time_constant: 5.0
      velocity_time_constant: 0.6
      rate_time_constant: 0.2
      latency: 0.0
/**/guidance:
  ros__parameters:
    law: improved_ilos
/**/autopilot:
  ros__parameters:
    law: basmc
    basmc:
      layer_u: 0.3
      layer_r: 0.0
      layer_q: 0.0
      reference_time_constant: 0.5
