# Defaults of the autopilot node (auv_controller autopilot); see docs/autopilot.md.
# The nominal vehicle model is the vehicle.* of remus100.yaml.
/**/autopilot:
  ros__parameters:
    # Control law: "basmc" (the paper's (10)-(12), method 1) or "pid" (baseline, method 2).
    law: basmc
    actuators:
      # X_tau < 0: false = the propeller stops (n = 0); true = it turns backwards.
      reverse_thrust: false
      # m/s: the fin laws use max(|u_r|, min_speed), so fin angles stay finite as u_r -> 0.
      min_speed: 0.3
    basmc:
      # The paper's gains (PAPER.md section 5; errata: the first "k12" is k11), except
      # k13: with the paper's k13 = 1 the pitch loop falls into a limit cycle on
      # Prestero's coupled model (stern plane bang-bang between +-13.6 deg, ~10 s period,
      # theta_e std 9.8 deg from t = 140 s), whose Munk moment M_uw makes pitch open-loop
      # unstable (+0.44 +- 0.16j 1/s), a term (3) leaves to d_q. k13 = 2 removes it
      # (theta_e std 0.37 deg). config/scenarios/paper_method1_exact_gains.yaml runs k13 = 1.
      k5: 0.1      # adaptation of d_u_hat
      k6: 1.0      # surge feedback, 1/s
      k7: 25.0     # sigmoid slope, sig(x) = tanh(k7 x / 2)
      k8: 0.1      # yaw kinematic gain, 1/s
      k9: 0.1      # adaptation of d_r_hat
      k10: 1.0     # yaw-rate feedback, 1/s
      k11: 0.1     # pitch kinematic gain, 1/s
      k12: 0.1     # adaptation of d_q_hat
      k13: 2.0     # pitch-rate feedback, 1/s (paper: 1.0, see above)
      eps1: 0.3    # m/s^2, surge sliding term
      eps2: 0.1    # rad/s^2, yaw sliding term
      eps3: 0.1    # rad/s^2, pitch sliding term
      # Filtered differentiator of the reference signals theta_ed_dot, psi_ed_dot, q_F,
      # r_F (not in the paper): time constant, s (must be >= control_period), and the
      # clip of its output, rad/s^2 (bounds the transient of a reference jump).
      diff_time_constant: 0.3
      diff_limit: 0.5
    pid:
      # Pole placement on the decoupled model (3) linearised at u_r = 1 m/s
      # (docs/autopilot.md). Units: surge N/(m/s), N/m, N/(m/s^2); pitch and yaw N m/rad,
      # N m/(rad s), N m/(rad/s). i_max bounds the integrator (error units times s).
      surge: {kp: 20.0, ki: 4.0, kd: 0.0, i_max: 1.5}
      pitch: {kp: 4.0, ki: 1.0, kd: 12.0, i_max: 2.0}
      yaw: {kp: 4.0, ki: 0.2, kd: 12.0, i_max: 7.5}
      # Differentiator of u_r for the surge D term: time constant, s; output clip, m/s^2.
      diff_time_constant: 0.3
      diff_limit: 2.0
    # Safe state (docs/faults.md): commanded on a rejected input (non-finite, malformed,
    # stale), a non-finite command, or no new instant for reference_timeout wall seconds
    # after the first one. Well above a normal lockstep step (~5 ms) and above the plant's
    # step_timeout (1 s), so a slow step is first the plant's missed deadline.
    safe:
      reference_timeout: 2.0    # wall s
      propeller: 0.0            # rad/s (0: stopped)
      stern_plane: 0.0          # rad (0: neutral)
      rudder: 0.0               # rad (0: neutral)
      wrench: [0.0, 0.0, 0.0]   # wrench_cmd [X_tau N, M_tau N m, N_tau N m]
