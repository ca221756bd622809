# Sensor preset (docs/sensors.md): the first white-noise case of the field table. White noise only:
# position 0.1 m north/east, depth 0.05 m, heading 0.5 deg, roll and pitch 0.1 deg, body
# rates 0.2 deg/s, velocity over ground and relative to the water 0.02 m/s; every sensor at
# 10 Hz with 0.1 s of delay. Layer it after a scenario:
#   python -m auv_batch.batch config/scenarios/paper_method1.yaml config/sensors/white_0.1m.yaml
/**/plant:
  ros__parameters:
    sensors:
      enabled: true
      position:
        rate: 10.0
        latency: 0.1
        noise: 0.1
        random_walk: 0.0
        drift_fraction: 0.0
        fix_period: 0.0
        fix_noise: 0.0
      depth:
        rate: 10.0
        latency: 0.1
        noise: 0.05
        bias_sigma: 0.0
      attitude:
        rate: 10.0
        latency: 0.1
        noise_deg: 0.1
        bias_sigma_deg: 0.0
      heading:
        rate: 10.0
        latency: 0.1
        noise_deg: 0.5
        bias_sigma_deg: 0.0
      gyro:
        rate: 10.0
        latency: 0.1
        noise_deg_s: 0.2
        bias_sigma_deg_s: 0.0
      dvl:
        rate: 10.0
        latency: 0.1
        noise: 0.02
        noise_fraction: 0.0
        dropout: 0.0
      water:
        rate: 10.0
        latency: 0.1
        noise: 0.02
        noise_fraction: 0.0
        dropout: 0.0
