"""An ILOS without the false equilibrium of (8): adaptation everywhere, bounded by projection.

The improved ILOS (8) switches its adaptation off outside the boundary layers Delta_y,
Delta_z. There it is plain LOS, whose equilibrium is y_e = Delta_psi (tan(beta) - beta_hat)
(z_e = -Delta_theta (tan(alpha) - alpha_hat)): when the estimate error exceeds
atan(Delta_y / Delta_psi) (18.4 deg with the paper's gains) that equilibrium lies outside
the layer, nothing moves the frozen estimate, and the vehicle holds a steady offset beside
the path (docs/guidance.md, "The false equilibrium").

`ProjectedILOS` keeps the LOS angles of (8) and its adaptive laws with two changes:

- the switch k_beta in {0, 1} becomes a smooth schedule g(y_e) h(psi_tilde) in (0, 1]
  (the same for k_alpha with z_e and theta_tilde), g(e) = 1/(1 + (e/w)^2): the gain falls
  off far from the path, as the paper's layer intends, and while the attitude lags its
  command (psi_tilde = psi_e^B - psi_ed^B, theta_tilde = theta_e^B - theta_ed^B large, a fin
  at its limit: conditional integration against windup, Astrom & Rundqwist 1989, ACC), but
  never to zero, so an estimate error always drives the estimate;
- each estimate's rate goes through the smooth projection of Pomet & Praly (1992, IEEE
  TAC 37(6):729) onto |estimate| <= bound: unchanged inside the bound or when it points
  inwards, scaled by 1 - (|estimate| - bound)/margin beyond it, so that the estimate stays
  within bound + margin and the rate (hence the fed-forward derivative of the LOS angle)
  stays continuous;
- beta_hat's rate is scaled by the measured surge speed over ground u (TrackingErrors.u,
  held at 0 when negative) instead of the constant u_rd: u is the factor that multiplies
  the estimate error in y_e_dot, so the Lyapunov derivative's cross term cancels at every
  speed, not only at u = u_rd; and a vehicle that starts from rest does not learn the
  current's drift across the path, which it has no speed yet to crab against, as a
  sideslip (that wound beta_hat up to twice tan(beta) on turn120_climb's first leg).
  alpha_hat keeps the paper's u_rd (measured: u there raises RMS z_e; docs/guidance.md).

An equilibrium needs both rates zero. y_e_dot = 0 puts the plain-LOS relation
y_e = Delta_psi (tan(beta) - beta_hat); beta_hat_dot = 0 needs y_e = 0 (k_beta > 0 and, the
vehicle under way, u > 0), unless the projection has stopped the estimate at its outer
edge |beta_hat| = bound + margin pushing outwards, i.e. with y_e of the sign of beta_hat,
which that relation forbids as long as the bound exceeds |tan(beta)|. So the only
equilibrium is y_e = 0, beta_hat = tan(beta) (and z_e = 0, alpha_hat = tan(alpha));
docs/guidance.md gives the Lyapunov function.

Same lockstep order and analytic derivatives as the laws of auv_guidance.ilos; one
instant's maths is `projected_ilos_step`, floats in and out, which the class calls.
Angles in rad, lengths in m, speeds in m/s, rates in rad/s.
"""

import math
from dataclasses import dataclass

from auv_common.schema import POSITIVE, build, param
from auv_guidance.ilos import (adaptive_los_output, check_inputs, los_pitch_error,
                               los_yaw_error, u_rd_field)

LAW = 'projected_ilos'


@dataclass(frozen=True)
class ProjectedILOSGains:
    """Gains of the projected ILOS (config/guidance.yaml, section projected).

    u_rd: desired relative surge speed, m/s; k3, k4: adaptation gains of alpha_hat,
    beta_hat, 1/m (> 0: with 0 the law is plain LOS and keeps its offset);
    delta_theta, delta_psi: look-ahead distances, m; width_z, width_y: widths w of the
    gain schedules g(e) = 1/(1 + (e/w)^2) in the position errors, m; lag_theta, lag_psi:
    widths of the same schedule in the attitude tracking errors theta_tilde, psi_tilde,
    rad; alpha_bound, beta_bound: projection bounds on |alpha_hat|, |beta_hat| (they
    estimate tan(alpha), tan(beta)); margin: the band beyond a bound over which the
    projection scales the outward rate to 0 (the estimate stays within bound + margin).
    All > 0.
    """

    u_rd: float = u_rd_field()
    k3: float = param('projected ILOS: adaptation gain k3 of alpha_hat', '1/m', **POSITIVE)
    k4: float = param('projected ILOS: adaptation gain k4 of beta_hat', '1/m', **POSITIVE)
    delta_theta: float = param('projected ILOS: vertical look-ahead Delta_theta', 'm',
                               **POSITIVE)
    delta_psi: float = param('projected ILOS: horizontal look-ahead Delta_psi', 'm',
                             **POSITIVE)
    width_z: float = param('projected ILOS: width of the schedule g(z_e) = 1/(1+(z_e/w)^2)',
                           'm', **POSITIVE)
    width_y: float = param('projected ILOS: width of the schedule g(y_e) = 1/(1+(y_e/w)^2)',
                           'm', **POSITIVE)
    lag_theta: float = param('projected ILOS: width of the schedule in theta_e - theta_ed',
                             'rad', **POSITIVE)
    lag_psi: float = param('projected ILOS: width of the schedule in psi_e - psi_ed', 'rad',
                           **POSITIVE)
    alpha_bound: float = param('projected ILOS: projection bound on |alpha_hat| (tan alpha)',
                               **POSITIVE)
    beta_bound: float = param('projected ILOS: projection bound on |beta_hat| (tan beta)',
                              **POSITIVE)
    margin: float = param('projected ILOS: band beyond a bound where the outward rate goes '
                          'to 0', **POSITIVE)

    @classmethod
    def from_parameters(cls, params, source='guidance parameters'):
        """From flat parameters u_rd and projected.* (ConfigError on a missing/bad key)."""
        return build(cls, 'projected.', params, source)


def adaptation_schedule(error, width):
    """g(e) = 1 / (1 + (e/w)^2): the share of the adaptation gain at error e, in (0, 1]."""
    r = error / width
    return 1.0 / (1.0 + r * r)


def smooth_projection(estimate, rate, bound, margin):
    """(projected rate, factor) of the scalar smooth projection (Pomet & Praly 1992) onto
    |estimate| <= bound: factor = 1 - min(1, (|estimate| - bound)/margin) when the estimate
    is beyond the bound and the rate points outwards, else 1; projected rate = factor rate.

    It keeps |estimate| <= bound + margin, is continuous in (estimate, rate), and never
    moves the estimate away from any value inside the bound: for |x| <= bound,
    (estimate - x) (projected rate - rate) <= 0.
    """
    excess = (abs(estimate) - bound) / margin
    if excess <= 0.0 or estimate * rate <= 0.0:
        return rate, 1.0
    factor = max(0.0, 1.0 - excess)
    return factor * rate, factor


def alpha_hat_rate(z_e, theta_tilde, alpha_hat, gains):
    """d alpha_hat/dt = Proj(-k_alpha k3 u_rd Delta_theta z_e / sqrt(Delta_theta^2 +
    (z_e - Delta_theta alpha_hat)^2)) with k_alpha = g(z_e; w_z) g(theta_tilde; lag_theta),
    rad/s (theta_tilde = theta_e^B - theta_ed^B, rad). Returns (rate, k_alpha x the
    projection's factor: the share of the full gain applied)."""
    g = gains
    return alpha_rate(z_e, theta_tilde, alpha_hat, g.k3, g.u_rd, g.delta_theta, g.width_z,
                      g.lag_theta, g.alpha_bound, g.margin)


def alpha_rate(z_e, theta_tilde, alpha_hat, k3, u_rd, delta_theta, width_z, lag_theta,
               alpha_bound, margin):
    """alpha_hat_rate of the gains' floats (a compiled loop can run this source)."""
    d = delta_theta
    a = z_e - d * alpha_hat
    k = adaptation_schedule(z_e, width_z) * adaptation_schedule(theta_tilde, lag_theta)
    raw = -k * k3 * u_rd * d * z_e / math.sqrt(d * d + a * a)
    rate, factor = smooth_projection(alpha_hat, raw, alpha_bound, margin)
    return rate, k * factor


def beta_hat_rate(y_e, theta_e, psi_tilde, beta_hat, u, gains):
    """d beta_hat/dt = Proj(k_beta k4 max(u, 0) cos(theta_e^B) Delta_psi y_e /
    sqrt(Delta_psi^2 + (y_e + Delta_psi beta_hat)^2)) with k_beta = g(y_e; w_y)
    g(psi_tilde; lag_psi), rad/s (psi_tilde = psi_e^B - psi_ed^B, rad; u the surge speed
    over ground, m/s). Returns (rate, k_beta x the projection's factor)."""
    g = gains
    return beta_rate(y_e, theta_e, psi_tilde, beta_hat, u, g.k4, g.delta_psi, g.width_y,
                     g.lag_psi, g.beta_bound, g.margin)


def beta_rate(y_e, theta_e, psi_tilde, beta_hat, u, k4, delta_psi, width_y, lag_psi,
              beta_bound, margin):
    """beta_hat_rate of the gains' floats (a compiled loop can run this source)."""
    d = delta_psi
    a = y_e + d * beta_hat
    k = adaptation_schedule(y_e, width_y) * adaptation_schedule(psi_tilde, lag_psi)
    speed = max(u, 0.0)
    raw = k * k4 * speed * math.cos(theta_e) * d * y_e / math.sqrt(d * d + a * a)
    rate, factor = smooth_projection(beta_hat, raw, beta_bound, margin)
    return rate, k * factor


def kernel_gains(gains):
    """The ProjectedILOSGains as the plain tuple of projected_ilos_step's gains, in the
    order of the fields (u_rd, k3, k4, delta_theta, delta_psi, width_z, width_y,
    lag_theta, lag_psi, alpha_bound, beta_bound, margin)."""
    g = gains
    return (g.u_rd, g.k3, g.k4, g.delta_theta, g.delta_psi, g.width_z, g.width_y,
            g.lag_theta, g.lag_psi, g.alpha_bound, g.beta_bound, g.margin)


def projected_ilos_step(alpha_hat, beta_hat, alpha_dot, beta_dot, y_e, z_e, theta_e, psi_e,
                        u, dt, u_rd, k3, k4, delta_theta, delta_psi, width_z, width_y,
                        lag_theta, lag_psi, alpha_bound, beta_bound, margin):
    """One instant of the projected ILOS, floats in and out (no objects: a compiled loop
    can run this source): the estimates advanced by explicit Euler over dt with the
    previous instant's rates and held within bound + margin, then the LOS angles of (8)
    and the new rates. Returns (alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot,
    beta_dot, k_alpha, k_beta), as auv_guidance.ilos.improved_ilos_step."""
    a_max, b_max = alpha_bound + margin, beta_bound + margin
    alpha_hat = min(a_max, max(-a_max, alpha_hat + dt * alpha_dot))
    beta_hat = min(b_max, max(-b_max, beta_hat + dt * beta_dot))
    theta_ed = los_pitch_error(z_e, alpha_hat, delta_theta)
    psi_ed = los_yaw_error(y_e, beta_hat, delta_psi)
    alpha_dot, k_alpha = alpha_rate(z_e, theta_e - theta_ed, alpha_hat, k3, u_rd,
                                    delta_theta, width_z, lag_theta, alpha_bound, margin)
    beta_dot, k_beta = beta_rate(y_e, theta_e, psi_e - psi_ed, beta_hat, u, k4, delta_psi,
                                 width_y, lag_psi, beta_bound, margin)
    return alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha, k_beta


def _inside(value, bound, name):
    """float(value), or ValueError if |value| exceeds bound."""
    if not abs(value) <= bound:
        raise ValueError(f'projected ILOS: initial {name} = {value} is outside the '
                         f'projection bound {bound} (bound + margin)')
    return float(value)


class ProjectedILOS:
    """The projected ILOS: the LOS angles of (8), adaptation on everywhere with the smooth
    schedules k_alpha, k_beta in (0, 1] (beta_hat's scaled by the surge speed over ground),
    the estimates kept bounded by smooth projection.

    States alpha_hat, beta_hat (they converge to tan(alpha), tan(beta)), integrated by
    explicit Euler in the protocol's order and held within bound + margin (the continuous
    law guarantees it; the Euler step is clipped there, which only acts if one step's
    increment exceeds the margin).
    """

    LAW = LAW
    INTERNAL_FIELDS = ('alpha_hat', 'beta_hat', 'k_alpha', 'k_beta', 'x_e', 'y_e', 'z_e')

    def __init__(self, gains, alpha_hat=0.0, beta_hat=0.0):
        """`alpha_hat`, `beta_hat`: initial estimates (within bound + margin)."""
        self.gains = gains
        self.alpha_hat = _inside(alpha_hat, gains.alpha_bound + gains.margin, 'alpha_hat')
        self.beta_hat = _inside(beta_hat, gains.beta_bound + gains.margin, 'beta_hat')
        self._alpha_hat_dot = 0.0  # derivatives computed at the previous instant
        self._beta_hat_dot = 0.0

    def retune(self, gains):
        """New gains from the next step on; alpha_hat, beta_hat are kept (the next step
        clips them into the new bound + margin if it is smaller)."""
        self.gains = gains

    @property
    def look_ahead(self):
        """(horizontal, vertical) look-ahead distances Delta_psi, Delta_theta, m."""
        return self.gains.delta_psi, self.gains.delta_theta

    def step(self, errors, frame, dt):
        """Advance the estimates by dt (previous derivatives), then the output at this
        instant (the maths in projected_ilos_step)."""
        check_inputs(errors, frame, dt)
        (self.alpha_hat, self.beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
         k_beta) = projected_ilos_step(
            self.alpha_hat, self.beta_hat, self._alpha_hat_dot, self._beta_hat_dot,
            errors.y_e, errors.z_e, errors.theta_e, errors.psi_e, errors.u, dt,
            *kernel_gains(self.gains))
        self._alpha_hat_dot, self._beta_hat_dot = alpha_dot, beta_dot
        return adaptive_los_output(errors, frame, self.gains, self.alpha_hat, self.beta_hat,
                                   theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha, k_beta)
