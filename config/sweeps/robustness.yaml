# Monte Carlo robustness of the paper's two methods (docs/batch.md: the format).
#   python -m auv_batch.montecarlo config/sweeps/robustness.yaml --out runs/mc
sweep:
  name: robustness
  methods:                       # name: scenario file (relative to this file or config/)
    method1: scenarios/paper_method1.yaml
    method2: scenarios/paper_method2.yaml
  runs: 200                      # runs per method; run i has seed = seed + i
  seed: 1000
  sample:
    current:                     # -> plant current.velocity [speed cos dir, speed sin dir, vertical]
      speed: {uniform: [0.1, 0.35]}        # m/s, horizontal
      direction: {uniform: [0.0, 1.5708]}  # rad, the way it flows, from north towards east
      vertical: {uniform: [-0.01, 0.01]}   # m/s, positive down
    coefficients:                # factors on the PLANT's hydrodynamic coefficients
      all: {uniform: [0.8, 1.2]}           # each coefficient its own draw
    overrides:                   # any scenario parameter: {section: {dotted.name: spec}}
      plant:
        current.model: {choice: [constant, gauss_markov]}
        current.gauss_markov.elevation.min: -0.1
        current.gauss_markov.elevation.max: 0.1
        # the per-coefficient factors replace the paper's single multiplier schedule
        uncertainty.times: [0.0]
        uncertainty.multipliers: [1.0]
        initial.eta: [{uniform: [-3.0, 3.0]}, {uniform: [-3.0, 3.0]}, {uniform: [0.0, 2.0]},
                      0.0, 0.0, {uniform: [-0.3, 0.3]}]
  failure:
    require_complete: true       # the path's end not reached within runner.duration
    max_rms_cross_track_m: 1.0   # sqrt(RMS y_e^2 + RMS z_e^2) after convergence
  compare:                       # the report's paired comparison (seed by seed)
    reference: method1           # each other method against it (default: the first)
    resamples: 10000             # percentile bootstrap over seeds
    confidence: 0.95
    seed: 0                      # of the bootstrap's numpy default_rng
