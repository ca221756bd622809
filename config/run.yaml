# Settings every node of the graph shares. Defaults of the paper's scenario.
/**:
  ros__parameters:
    use_sim_time: true
    # Control period, s: the plant advances one period per command (lockstep), and
    # every node integrates its adaptive laws with it. The paper gives no rate.
    control_period: 0.1
    # How nodes match their inputs: "exact" (same stamp, simulation) or "latest"
    # (the newest of each input, for a real vehicle whose sensors are not co-stamped).
    sync_mode: exact
