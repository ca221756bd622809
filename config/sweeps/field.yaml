# Paired Monte Carlo on measured data (docs/field.md): the paper's two methods
# and config/methods/field.yaml, each seed with its own draw of the 0.1 m white noise of
# config/sensors/white_0.1m.yaml (the run seed is the sensor seed), the current, the
# plant's coefficients (+-20 %) and the start, as the robustness sweep draws them.
#   python -m auv_batch.montecarlo config/sweeps/field.yaml --out runs/mc-field
sweep:
  name: field
  methods:                       # name: scenario file (relative to this file or config/)
    field: methods/field.yaml    # the defaults are the paper's scenario: method 1 + field
    method1: scenarios/paper_method1.yaml
    method2: scenarios/paper_method2.yaml
  runs: 100
  seed: 2000
  sample:
    current:
      speed: {uniform: [0.1, 0.35]}
      direction: {uniform: [0.0, 1.5708]}
      vertical: {uniform: [-0.01, 0.01]}
    coefficients:
      all: {uniform: [0.8, 1.2]}
    overrides:
      plant:
        current.model: {choice: [constant, gauss_markov]}
        current.gauss_markov.elevation.min: -0.1
        current.gauss_markov.elevation.max: 0.1
        uncertainty.times: [0.0]
        uncertainty.multipliers: [1.0]
        initial.eta: [{uniform: [-3.0, 3.0]}, {uniform: [-3.0, 3.0]}, {uniform: [0.0, 2.0]},
                      0.0, 0.0, {uniform: [-0.3, 0.3]}]
        # config/sensors/white_0.1m.yaml
        sensors.enabled: true
        sensors.position.latency: 0.1
        sensors.position.noise: 0.1
        sensors.depth.latency: 0.1
        sensors.depth.noise: 0.05
        sensors.attitude.latency: 0.1
        sensors.attitude.noise_deg: 0.1
        sensors.heading.latency: 0.1
        sensors.heading.noise_deg: 0.5
        sensors.gyro.latency: 0.1
        sensors.gyro.noise_deg_s: 0.2
        sensors.dvl.latency: 0.1
        sensors.dvl.noise: 0.02
        sensors.water.latency: 0.1
        sensors.water.noise: 0.02
  failure:
    require_complete: true
    max_rms_cross_track_m: 1.0
  compare:
    reference: field             # method 1 and method 2 each against field, seed by seed
    resamples: 10000
    confidence: 0.95
    seed: 0
