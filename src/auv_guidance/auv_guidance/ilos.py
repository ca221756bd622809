"""Line-of-sight guidance laws in the Serret-Frenet frame (pure Python, no ROS).

Two laws turn the tracking errors of docs/method.md §2 into the desired attitude errors
theta_ed^B, psi_ed^B that the autopilot tracks:

- `ImprovedILOS`: the improved ILOS (8) of the seed paper, with the adaptive estimates
  alpha_hat, beta_hat of the angle of attack and the sideslip, switched off outside the
  boundary layers Delta_z, Delta_y (there it is plain LOS).
- `ClassicILOS`: the integral LOS of Caharija et al. 2016 (IEEE TCST 24(5):1623), the
  seed's ref. [5] and its method 2, horizontally and, by analogy, vertically.

Both follow the lockstep protocol's Euler order: `step(errors, frame, dt)` FIRST advances
the internal states by dt with the derivatives computed at the previous instant, THEN
computes this instant's outputs and derivatives from the advanced states and the new
inputs. The derivatives of theta_ed^B and psi_ed^B are analytic (chain rule through (8)
and the adaptive or integral laws) from the measured rates of the position error (see
`auv_guidance.error_rates`): no differentiator, no filter, so nothing to wind up when the
path switches segment; a jump of q_F or r_F there changes the measured error rate by a
bounded amount (|jump| times the distance to the target), and the derivatives, being
bounded functions of it (|d theta_ed/dt| <= |d a/dt| / Delta), jump by a bounded amount.

Angles in rad, lengths in m, speeds in m/s, rates in rad/s.
"""

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from auv_common.angles import wrap_to_pi
from auv_common.schema import build, param
from auv_common.reference import Reference
from auv_path.error_model import sf_rows

# Largest |theta_F| accepted: psi_ed^B / cos(theta_F) must stay finite.
MAX_PATH_ELEVATION = math.radians(85.0)


# --- Inputs and outputs ---
class TrackingErrors(NamedTuple):
    """The errors of docs/method.md §2 at one instant and the rates the derivatives need.

    x_e, y_e, z_e: position error P_e1 in {SF}, m; theta_e, psi_e: attitude errors
    theta_e^B, psi_e^B (psi_e^B already scaled by cos theta_F), rad; y_e_dot, z_e_dot:
    the measured time derivatives of y_e and z_e, m/s; u: the measured surge speed over
    ground (body x of the absolute velocity), m/s, the speed that multiplies the attitude
    errors in y_e_dot and z_e_dot (k_y u_r, k_u u_r of (5)).
    """

    x_e: float
    y_e: float
    z_e: float
    theta_e: float
    psi_e: float
    y_e_dot: float
    z_e_dot: float
    u: float


class PathFrame(NamedTuple):
    """The {SF} frame at the virtual target: tangent elevation theta_F and azimuth psi_F
    (rad), and its rates q_F = u_F dtheta_F/ds, r_F = u_F cos(theta_F) dpsi_F/ds (rad/s)."""

    theta_F: float
    psi_F: float
    q_F: float
    r_F: float


class GuidanceOutput(NamedTuple):
    """One instant's result: the reference and the law's internals.

    internals / internal_rates are in the order of the law's INTERNAL_FIELDS; a rate is
    the time derivative of an integrated state and 0 for the other fields.
    """

    reference: Reference
    internals: tuple
    internal_rates: tuple


def reference_from(u_rd, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot, errors, frame):
    """The full Reference from the desired attitude errors and their derivatives.

    theta_d = theta_F + theta_ed^B and psi_d = psi_F + psi_ed^B / cos(theta_F) (the R2
    scaling of section 2 undone), wrapped to [-pi, pi); their derivatives use
    dtheta_F/dt = q_F and dpsi_F/dt = r_F / cos(theta_F).
    """
    c, t = math.cos(frame.theta_F), math.tan(frame.theta_F)
    return Reference(
        u_rd=u_rd, u_rd_dot=0.0,
        theta_ed=theta_ed, theta_ed_dot=theta_ed_dot,
        psi_ed=psi_ed, psi_ed_dot=psi_ed_dot,
        theta_d=frame.theta_F + theta_ed, theta_d_dot=frame.q_F + theta_ed_dot,
        psi_d=wrap_to_pi(frame.psi_F + psi_ed / c),
        psi_d_dot=(frame.r_F + psi_ed_dot + psi_ed * t * frame.q_F) / c,
        theta_e=errors.theta_e, psi_e=errors.psi_e,
        theta_F=frame.theta_F, psi_F=frame.psi_F, q_F=frame.q_F, r_F=frame.r_F)


_ERROR_NAMES = TrackingErrors._fields
_FRAME_NAMES = PathFrame._fields


def check_inputs(errors, frame, dt):
    """ValueError naming the input that is not usable (non-finite, dt < 0, steep path)."""
    for record, names in ((errors, _ERROR_NAMES), (frame, _FRAME_NAMES)):
        for name in names:
            value = getattr(record, name)
            if not math.isfinite(value):
                raise ValueError(f'guidance input {name} is not finite: {value}')
    if not math.isfinite(dt) or dt < 0.0:
        raise ValueError(f'guidance time step dt must be finite and >= 0, got {dt}')
    if abs(frame.theta_F) > MAX_PATH_ELEVATION:
        raise ValueError(f'path elevation theta_F = {frame.theta_F:.4f} rad is steeper than '
                         f'{MAX_PATH_ELEVATION:.4f} rad: psi_d = psi_F + psi_ed/cos(theta_F) '
                         'is undefined')


# --- Gains ---
def u_rd_field():
    """The field u_rd of every law's gains: the mission's speed, parameter `u_rd` (in
    `/**` of config/run.yaml), not under the law's section."""
    return param('desired relative surge speed u_rd', 'm/s', low=0.0, low_open=True,
                 key='u_rd')


@dataclass(frozen=True)
class ImprovedILOSGains:
    """Gains of (8) (docs/method.md §3; the paper's values in config/guidance.yaml).

    u_rd: desired relative surge speed, m/s (it also scales the adaptive laws);
    k3, k4: adaptation gains of alpha_hat and beta_hat, 1/m (0 turns adaptation off:
    plain LOS); delta_theta, delta_psi: look-ahead distances Delta_theta, Delta_psi, m;
    delta_z, delta_y: boundary layers Delta_z, Delta_y, m (adaptation only inside).
    """

    u_rd: float = u_rd_field()
    k3: float = param('improved ILOS: adaptation gain k3 of alpha_hat', '1/m', low=0.0)
    k4: float = param('improved ILOS: adaptation gain k4 of beta_hat', '1/m', low=0.0)
    delta_theta: float = param('improved ILOS: vertical look-ahead Delta_theta', 'm',
                               low=0.0, low_open=True)
    delta_psi: float = param('improved ILOS: horizontal look-ahead Delta_psi', 'm',
                             low=0.0, low_open=True)
    delta_z: float = param('improved ILOS: boundary layer Delta_z (alpha_hat adapts inside)',
                           'm', low=0.0, low_open=True)
    delta_y: float = param('improved ILOS: boundary layer Delta_y (beta_hat adapts inside)',
                           'm', low=0.0, low_open=True)

    @classmethod
    def from_parameters(cls, params, source='guidance parameters'):
        """From flat parameters u_rd and improved.* (ConfigError on a missing/bad key)."""
        return build(cls, 'improved.', params, source)


@dataclass(frozen=True)
class ClassicILOSGains:
    """Gains of the classic ILOS (Caharija et al. 2016) in each plane.

    u_rd: desired relative surge speed, m/s; delta_y, delta_z: look-ahead distances of
    the horizontal and vertical LOS, m; sigma_y, sigma_z: integral gains, m/s (>= 0).
    """

    u_rd: float = u_rd_field()
    delta_y: float = param('classic ILOS: horizontal look-ahead Delta', 'm',
                           low=0.0, low_open=True)
    delta_z: float = param('classic ILOS: vertical look-ahead Delta', 'm',
                           low=0.0, low_open=True)
    sigma_y: float = param('classic ILOS: horizontal integral gain sigma', 'm/s', low=0.0)
    sigma_z: float = param('classic ILOS: vertical integral gain sigma', 'm/s', low=0.0)

    @classmethod
    def from_parameters(cls, params, source='guidance parameters'):
        """From flat parameters u_rd and classic.* (ConfigError on a missing/bad key)."""
        return build(cls, 'classic.', params, source)


# --- The improved ILOS (8) ---
def los_pitch_error(z_e, alpha_hat, delta_theta):
    """theta_ed^B = atan((z_e - alpha_c) / Delta_theta), alpha_c = Delta_theta alpha_hat (8)."""
    return math.atan((z_e - delta_theta * alpha_hat) / delta_theta)


def los_yaw_error(y_e, beta_hat, delta_psi):
    """psi_ed^B = -atan((y_e + beta_c) / Delta_psi) with beta_c = Delta_psi beta_hat, (8)."""
    return -math.atan((y_e + delta_psi * beta_hat) / delta_psi)


def alpha_hat_rate(z_e, alpha_hat, k3, u_rd, delta_theta, delta_z):
    """d alpha_hat/dt of (8):
    -k_alpha k3 u_rd Delta_theta z_e / sqrt(Delta_theta^2 + (z_e - alpha_c)^2),
    k_alpha = 1 inside the boundary layer |z_e| <= Delta_z, else 0. Returns (rate 1/s, k_alpha)."""
    k_alpha = 1.0 if abs(z_e) <= delta_z else 0.0
    d = delta_theta
    a = z_e - d * alpha_hat
    return -k_alpha * k3 * u_rd * d * z_e / math.sqrt(d * d + a * a), k_alpha


def beta_hat_rate(y_e, theta_e, beta_hat, k4, u_rd, delta_psi, delta_y):
    """d beta_hat/dt of (8):
    k_beta k4 u_rd cos(theta_e^B) Delta_psi y_e / sqrt(Delta_psi^2 + (y_e + beta_c)^2),
    k_beta = 1 inside the boundary layer |y_e| <= Delta_y, else 0. Returns (rate 1/s, k_beta)."""
    k_beta = 1.0 if abs(y_e) <= delta_y else 0.0
    d = delta_psi
    a = y_e + d * beta_hat
    return (k_beta * k4 * u_rd * math.cos(theta_e) * d * y_e
            / math.sqrt(d * d + a * a)), k_beta


def improved_ilos_step(alpha_hat, beta_hat, alpha_dot, beta_dot, y_e, z_e, theta_e, dt,
                       u_rd, k3, k4, delta_theta, delta_psi, delta_z, delta_y):
    """One instant of the improved ILOS (8), floats in and out (no objects: a compiled
    loop can run this source): the estimates advanced by explicit Euler over dt with the
    previous instant's rates alpha_dot, beta_dot, then the LOS angles theta_ed^B,
    psi_ed^B and the new rates at this instant. Returns (alpha_hat, beta_hat, theta_ed,
    psi_ed, alpha_dot, beta_dot, k_alpha, k_beta)."""
    alpha_hat += dt * alpha_dot
    beta_hat += dt * beta_dot
    theta_ed = los_pitch_error(z_e, alpha_hat, delta_theta)
    psi_ed = los_yaw_error(y_e, beta_hat, delta_psi)
    alpha_dot, k_alpha = alpha_hat_rate(z_e, alpha_hat, k3, u_rd, delta_theta, delta_z)
    beta_dot, k_beta = beta_hat_rate(y_e, theta_e, beta_hat, k4, u_rd, delta_psi, delta_y)
    return alpha_hat, beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha, k_beta


def los_pitch_error_rate(z_e, z_e_dot, alpha_hat, alpha_hat_dot, delta_theta):
    """d theta_ed^B/dt, analytic (chain rule through (8)):
    Delta (z_e_dot - Delta alpha_hat_dot) / (Delta^2 + (z_e - Delta alpha_hat)^2), rad/s."""
    d = delta_theta
    a = z_e - d * alpha_hat
    return d * (z_e_dot - d * alpha_hat_dot) / (d * d + a * a)


def los_yaw_error_rate(y_e, y_e_dot, beta_hat, beta_hat_dot, delta_psi):
    """d psi_ed^B/dt, analytic (chain rule through (8)):
    -Delta (y_e_dot + Delta beta_hat_dot) / (Delta^2 + (y_e + Delta beta_hat)^2), rad/s."""
    d = delta_psi
    a = y_e + d * beta_hat
    return -d * (y_e_dot + d * beta_hat_dot) / (d * d + a * a)


def adaptive_los_output(errors, frame, gains, alpha_hat, beta_hat, theta_ed, psi_ed,
                        alpha_dot, beta_dot, k_alpha, k_beta):
    """The GuidanceOutput of an adaptive LOS law of the form (8) (the improved ILOS and
    the projected ILOS): the derivatives of theta_ed^B = los_pitch_error(...) and
    psi_ed^B = los_yaw_error(...) through the estimates' rates alpha_dot, beta_dot, the
    reference, and the internals (alpha_hat, beta_hat, k_alpha, k_beta, x_e, y_e, z_e)
    with their rates. `gains`: u_rd, delta_theta, delta_psi."""
    theta_ed_dot = los_pitch_error_rate(errors.z_e, errors.z_e_dot, alpha_hat, alpha_dot,
                                        gains.delta_theta)
    psi_ed_dot = los_yaw_error_rate(errors.y_e, errors.y_e_dot, beta_hat, beta_dot,
                                    gains.delta_psi)
    reference = reference_from(gains.u_rd, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot,
                               errors, frame)
    internals = (alpha_hat, beta_hat, k_alpha, k_beta, errors.x_e, errors.y_e, errors.z_e)
    rates = (alpha_dot, beta_dot, 0.0, 0.0, 0.0, errors.y_e_dot, errors.z_e_dot)
    return GuidanceOutput(reference, internals, rates)


class ImprovedILOS:
    """The improved ILOS guidance (8) with the adaptive alpha_hat, beta_hat.

    States: alpha_hat, beta_hat (rad; in the exact kinematics they converge to tan(alpha),
    tan(beta), which (5) writes as alpha, beta to first order), integrated by explicit
    Euler in the protocol's order.
    """

    LAW = 'improved_ilos'
    INTERNAL_FIELDS = ('alpha_hat', 'beta_hat', 'k_alpha', 'k_beta', 'x_e', 'y_e', 'z_e')

    def __init__(self, gains, alpha_hat=0.0, beta_hat=0.0):
        self.gains = gains
        self.alpha_hat = float(alpha_hat)
        self.beta_hat = float(beta_hat)
        self._alpha_hat_dot = 0.0  # derivatives computed at the previous instant
        self._beta_hat_dot = 0.0

    def retune(self, gains):
        """New gains from the next step on; alpha_hat, beta_hat are kept."""
        self.gains = gains

    @property
    def look_ahead(self):
        """(horizontal, vertical) look-ahead distances Delta_psi, Delta_theta, m."""
        return self.gains.delta_psi, self.gains.delta_theta

    def step(self, errors, frame, dt):
        """Advance the estimates by dt (previous derivatives), then the output at this instant."""
        check_inputs(errors, frame, dt)
        g = self.gains
        (self.alpha_hat, self.beta_hat, theta_ed, psi_ed, alpha_dot, beta_dot, k_alpha,
         k_beta) = improved_ilos_step(
            self.alpha_hat, self.beta_hat, self._alpha_hat_dot, self._beta_hat_dot,
            errors.y_e, errors.z_e, errors.theta_e, dt, g.u_rd, g.k3, g.k4, g.delta_theta,
            g.delta_psi, g.delta_z, g.delta_y)
        self._alpha_hat_dot, self._beta_hat_dot = alpha_dot, beta_dot
        return adaptive_los_output(errors, frame, g, self.alpha_hat, self.beta_hat, theta_ed,
                                   psi_ed, alpha_dot, beta_dot, k_alpha, k_beta)


# --- The classic ILOS of Caharija et al. 2016 ---
def ilos_angle(error, integral, delta, sigma):
    """atan((e + sigma e_int) / Delta): the LOS angle of the classic ILOS, rad."""
    return math.atan((error + sigma * integral) / delta)


def ilos_integral_rate(error, integral, delta, sigma):
    """d e_int/dt = Delta e / ((e + sigma e_int)^2 + Delta^2) (Caharija et al. 2016), m/s."""
    a = error + sigma * integral
    return delta * error / (a * a + delta * delta)


def ilos_angle_rate(error, error_dot, integral, integral_dot, delta, sigma):
    """d/dt atan((e + sigma e_int)/Delta), analytic:
    Delta (e_dot + sigma e_int_dot) / ((e + sigma e_int)^2 + Delta^2), rad/s."""
    a = error + sigma * integral
    return delta * (error_dot + sigma * integral_dot) / (a * a + delta * delta)


def classic_ilos_step(y_int, z_int, y_int_dot, z_int_dot, y_e, z_e, y_e_dot, z_e_dot,
                      theta_F, q_F, dt, delta_y, sigma_y, delta_z, sigma_z):
    """One instant of the classic ILOS (ClassicILOS), floats in and out (a compiled loop
    can run this source): the integrals advanced by explicit Euler over dt with the
    previous instant's rates, then the angles and the new rates. Returns (y_int, z_int,
    y_int_dot, z_int_dot, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot)."""
    y_int += dt * y_int_dot
    z_int += dt * z_int_dot
    y_int_dot = ilos_integral_rate(y_e, y_int, delta_y, sigma_y)
    z_int_dot = ilos_integral_rate(z_e, z_int, delta_z, sigma_z)
    chi = -ilos_angle(y_e, y_int, delta_y, sigma_y)   # psi_d - psi_F
    chi_dot = -ilos_angle_rate(y_e, y_e_dot, y_int, y_int_dot, delta_y, sigma_y)
    theta_ed = ilos_angle(z_e, z_int, delta_z, sigma_z)
    theta_ed_dot = ilos_angle_rate(z_e, z_e_dot, z_int, z_int_dot, delta_z, sigma_z)
    c = math.cos(theta_F)
    psi_ed = c * wrap_to_pi(chi)
    psi_ed_dot = c * chi_dot - math.sin(theta_F) * q_F * chi
    return y_int, z_int, y_int_dot, z_int_dot, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot


class ClassicILOS:
    """The ILOS of Caharija et al. 2016 in both planes (method 2's guidance).

    Horizontal: psi_d = psi_F - atan((y_e + sigma_y y_int)/Delta_y),
    y_int_dot = Delta_y y_e / ((y_e + sigma_y y_int)^2 + Delta_y^2).
    Vertical (the same law, z_e down and pitch nose up): theta_d = theta_F +
    atan((z_e + sigma_z z_int)/Delta_z),
    z_int_dot = Delta_z z_e / ((z_e + sigma_z z_int)^2 + Delta_z^2).
    Expressed in the reference's fields as theta_ed^B = theta_d - theta_F and
    psi_ed^B = cos(theta_F) wrap(psi_d - psi_F), so either autopilot can track it.
    """

    LAW = 'classic_ilos'
    INTERNAL_FIELDS = ('y_int', 'z_int', 'x_e', 'y_e', 'z_e')

    def __init__(self, gains, y_int=0.0, z_int=0.0):
        self.gains = gains
        self.y_int = float(y_int)
        self.z_int = float(z_int)
        self._y_int_dot = 0.0
        self._z_int_dot = 0.0

    def retune(self, gains):
        """New gains from the next step on; the integrals are kept."""
        self.gains = gains

    @property
    def look_ahead(self):
        """(horizontal, vertical) look-ahead distances Delta_y, Delta_z, m."""
        return self.gains.delta_y, self.gains.delta_z

    def step(self, errors, frame, dt):
        """Advance the integrators by dt (previous derivatives), then the output at this instant."""
        check_inputs(errors, frame, dt)
        g = self.gains
        (self.y_int, self.z_int, y_int_dot, z_int_dot, theta_ed, theta_ed_dot, psi_ed,
         psi_ed_dot) = classic_ilos_step(
            self.y_int, self.z_int, self._y_int_dot, self._z_int_dot, errors.y_e,
            errors.z_e, errors.y_e_dot, errors.z_e_dot, frame.theta_F, frame.q_F, dt,
            g.delta_y, g.sigma_y, g.delta_z, g.sigma_z)
        self._y_int_dot, self._z_int_dot = y_int_dot, z_int_dot

        reference = reference_from(g.u_rd, theta_ed, theta_ed_dot, psi_ed, psi_ed_dot,
                                   errors, frame)
        internals = (self.y_int, self.z_int, errors.x_e, errors.y_e, errors.z_e)
        rates = (y_int_dot, z_int_dot, 0.0, errors.y_e_dot, errors.z_e_dot)
        return GuidanceOutput(reference, internals, rates)


def los_point(errors, frame, reference, target_position, look_ahead):
    """The line-of-sight point (NED, m) the desired attitude aims at: in {SF}, a look-ahead
    Delta_h along the path from the vehicle and on the line of the desired heading and
    pitch, (x_e + Delta_h, y_e + Delta_h tan(psi_ed^B / cos theta_F),
    z_e - Delta_v tan(theta_ed^B)); (8) gives (x_e + Delta_psi, -beta_c, alpha_c), the
    classic ILOS (x_e + Delta, -sigma y_int, -sigma z_int). For tools (markers), not the
    control loop. `look_ahead`: (Delta_h, Delta_v) of the law."""
    delta_h, delta_v = look_ahead
    chi = reference.psi_ed / math.cos(frame.theta_F)
    local = (errors.x_e + delta_h, errors.y_e + delta_h * math.tan(chi),
             errors.z_e - delta_v * math.tan(reference.theta_ed))
    t, n, b = sf_rows(frame.theta_F, frame.psi_F)
    return tuple(float(target_position[i]) + t[i] * local[0] + n[i] * local[1]
                 + b[i] * local[2] for i in range(3))


def with_speed(gains, u_rd):
    """The same gains with the desired speed u_rd (m/s): the loiter speed at the end of
    the mission (auv_common.mission)."""
    return replace(gains, u_rd=float(u_rd))
