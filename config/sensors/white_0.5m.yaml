# Sensor preset (docs/sensors.md): the second white-noise case of the field table: as white_0.1m.yaml
# but position 0.5 m north/east and 0.2 s of delay on every sensor.
/**/plant:
  ros__parameters:
    sensors:
      enabled: true
      position:
        rate: 10.0
        latency: 0.2
        noise: 0.5
        random_walk: 0.0
        drift_fraction: 0.0
        fix_period: 0.0
        fix_noise: 0.0
      depth:
        rate: 10.0
        latency: 0.2
        noise: 0.05
        bias_sigma: 0.0
      attitude:
        rate: 10.0
        latency: 0.2
        noise_deg: 0.1
        bias_sigma_deg: 0.0
      heading:
        rate: 10.0
        latency: 0.2
        noise_deg: 0.5
        bias_sigma_deg: 0.0
      gyro:
        rate: 10.0
        latency: 0.2
        noise_deg_s: 0.2
        bias_sigma_deg_s: 0.0
      dvl:
        rate: 10.0
        latency: 0.2
        noise: 0.02
        noise_fraction: 0.0
        dropout: 0.0
      water:
        rate: 10.0
        latency: 0.2
        noise: 0.02
        noise_fraction: 0.0
        dropout: 0.0
