# Defaults of the guidance node (auv_guidance, docs/guidance.md).
/**/guidance:
  ros__parameters:
    # Guidance law, one of the registry's (auv_guidance.laws.REGISTRY): improved_ilos
    # (method 1, (8) of the seed paper), classic_ilos (method 2, Caharija et al. 2016) or
    # projected_ilos (beyond the paper, below).
    law: improved_ilos
    # The desired relative surge speed u_rd (both laws hand it to the autopilot; the
    # improved law's adaptive laws are scaled by it) is the mission's: config/run.yaml.
    # Improved ILOS (8): the paper's gains.
    improved:
      k3: 0.02          # adaptation gain of alpha_hat, 1/m
      k4: 0.05          # adaptation gain of beta_hat, 1/m
      delta_theta: 6.0  # vertical look-ahead Delta_theta, m
      delta_psi: 6.0    # horizontal look-ahead Delta_psi, m
      delta_z: 2.0      # boundary layer Delta_z, m: alpha_hat adapts only while |z_e| <= Delta_z
      delta_y: 2.0      # boundary layer Delta_y, m: beta_hat adapts only while |y_e| <= Delta_y
    # Classic ILOS (Caharija et al. 2016), horizontal and vertical. Look-aheads equal to
    # the improved law's (same plain-LOS part, a fair comparison); sigma = u_rd / 4
    # makes the loop linearised about the path (s^2 + (U/Delta) s + U sigma/Delta^2)
    # critically damped, and is inside Caharija's bound 0 < sigma < U_rd - 2 V_max
    # (0.43 m/s for the paper's current of 0.28 m/s). Checked on the kinematic loop:
    # python -m auv_guidance.kinematic_loop.
    classic:
      delta_y: 6.0      # horizontal look-ahead Delta, m
      delta_z: 6.0      # vertical look-ahead Delta, m
      sigma_y: 0.25     # horizontal integral gain sigma, m/s
      sigma_z: 0.25     # vertical integral gain sigma, m/s
    # Projected ILOS (beyond the paper; docs/guidance.md): the LOS angles of (8) with
    # adaptation on everywhere (a smooth schedule instead of the boundary layers) and
    # the estimates bounded by smooth projection, so no offset equilibrium is left;
    # beta_hat adapts at the measured surge speed over ground (not u_rd), so not from rest.
    # Look-ahead and gain across track: linearised about the path the loop is
    # s^2 + (U/Delta_psi) s + k4 U^2, zeta = 0.59 and omega_n = 0.26 rad/s (the paper's
    # k4 = 0.05, Delta_psi = 6: zeta = 0.37); in depth the paper's values. width_y = 1.5:
    # less integration of a large approach error (turn120_climb's start; docs/guidance.md).
    projected:
      k3: 0.02          # adaptation gain of alpha_hat, 1/m (> 0)
      k4: 0.07          # adaptation gain of beta_hat, 1/m (> 0)
      delta_theta: 6.0  # vertical look-ahead Delta_theta, m
      delta_psi: 3.2    # horizontal look-ahead Delta_psi, m
      width_z: 2.0      # width w_z of the schedule g(z_e) = 1/(1 + (z_e/w_z)^2), m
      width_y: 1.5      # width w_y of the schedule g(y_e) = 1/(1 + (y_e/w_y)^2), m
      lag_theta: 0.2    # width of the same schedule in theta_e^B - theta_ed^B, rad (anti-windup)
      lag_psi: 0.3      # width of the same schedule in psi_e^B - psi_ed^B, rad (anti-windup)
      alpha_bound: 0.4  # projection bound on |alpha_hat| (estimates tan(alpha))
      beta_bound: 0.7   # projection bound on |beta_hat| (estimates tan(beta))
      margin: 0.1       # band beyond a bound where the outward rate falls to 0
