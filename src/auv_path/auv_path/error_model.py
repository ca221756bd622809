"""The Serret-Frenet error model of docs/method.md §2: the vehicle's position and
attitude errors relative to the virtual target, expressed in {SF}."""

import math

from auv_common.angles import wrap_to_pi
from auv_common.frames import body_to_ned


def sf_rows(theta_F, psi_F):
    """R1 of section 2, the rotation from {I} (NED) to {SF} for tangent elevation theta_F
    and azimuth psi_F (rad), as three row tuples: the path tangent t, normal n and
    binormal b (the one definition of its entries)."""
    ct, st = math.cos(theta_F), math.sin(theta_F)
    cp, sp = math.cos(psi_F), math.sin(psi_F)
    return ((cp * ct, sp * ct, -st),
            (-sp, cp, 0.0),
            (cp * st, sp * st, ct))


def ned_to_sf(vector, theta_F, psi_F):
    """R1 vector: a vector in {I} (NED) expressed in {SF}, as a tuple (scalar arithmetic
    for the control loop)."""
    x, y, z = float(vector[0]), float(vector[1]), float(vector[2])
    t, n, b = sf_rows(theta_F, psi_F)
    return (t[0] * x + t[1] * y + t[2] * z,
            n[0] * x + n[1] * y + n[2] * z,
            b[0] * x + b[1] * y + b[2] * z)


def position_error(position, target_position, theta_F, psi_F):
    """P_e1 = (x_e, y_e, z_e) = R1 (P_O1 - P_P1): vehicle minus target, in {SF}, m."""
    diff = (float(position[0]) - float(target_position[0]),
            float(position[1]) - float(target_position[1]),
            float(position[2]) - float(target_position[2]))
    return ned_to_sf(diff, theta_F, psi_F)


def attitude_error(theta, psi, theta_F, psi_F):
    """(theta_e^B, psi_e^B) = R2 (P_O2^B - P_P2) with R2 = diag(1, cos theta_F), rad.

    The yaw difference is wrapped to [-pi, pi) before the cos(theta_F) scaling, so that a
    vehicle heading 359 deg on a path heading 1 deg has a 2 deg error, not -358.
    """
    return theta - theta_F, math.cos(theta_F) * wrap_to_pi(psi - psi_F)


def tracking_errors(eta, target_position, theta_F, psi_F):
    """(x_e, y_e, z_e, theta_e^B, psi_e^B) of the vehicle pose eta = [x y z phi theta psi]."""
    x_e, y_e, z_e = position_error(eta[:3], target_position, theta_F, psi_F)
    theta_e, psi_e = attitude_error(eta[4], eta[5], theta_F, psi_F)
    return float(x_e), float(y_e), float(z_e), theta_e, psi_e


def position_error_rate(eta, nu, target_position, theta_F, psi_F, u_F, q_F, r_F):
    """(x_e', y_e', z_e'), m/s, exactly from the kinematics, of the vehicle
    eta = [x y z phi theta psi] (NED) moving with absolute body velocity nu = [u v w ...]
    (FRD), relative to the target at target_position (NED, m) moving along the path at
    u_F (m/s) with {SF} rates q_F, r_F (rad/s).

    P_e1' = R1 J1(eta) nu_1 - [u_F, 0, 0] - omega_F x P_e1, with the angular velocity of
    {SF} omega_F = [-tan(theta_F) r_F, q_F, r_F] in {SF} axes (no roll; theta_F' = q_F,
    psi_F' = r_F / cos(theta_F)). Written out with p' = J1 nu_1 and the rows t, n, b of R1:
        x_e' = t . p' - u_F + r_F y_e - q_F z_e
        y_e' = n . p' - r_F x_e - r_F tan(theta_F) z_e
        z_e' = b . p' + q_F x_e + r_F tan(theta_F) y_e
    """
    p_dot = body_to_ned(eta[3], eta[4], eta[5], nu[0], nu[1], nu[2])
    x_e, y_e, z_e = position_error(eta[:3], target_position, theta_F, psi_F)
    t_dot, n_dot, b_dot = ned_to_sf(p_dot, theta_F, psi_F)
    tan_f = math.tan(theta_F)
    return (t_dot - u_F + r_F * y_e - q_F * z_e,
            n_dot - r_F * x_e - r_F * tan_f * z_e,
            b_dot + q_F * x_e + r_F * tan_f * y_e)


def error_rates(eta, nu, target_position, theta_F, psi_F, u_F, q_F, r_F):
    """Time derivatives (x_e', y_e', z_e', theta_e^B', psi_e^B') of `tracking_errors`,
    exactly from the kinematics (not the approximations of (5)).

    eta = [x y z phi theta psi], nu = [u v w p q r] absolute body velocity (FRD); the
    position part is `position_error_rate`. theta_e' = theta' - q_F and
    psi_e' = -q_F tan(theta_F) psi_e + cos(theta_F) psi' - r_F as in (6), with theta',
    psi' from J2 of (1) (roll included).
    """
    x_e_rate, y_e_rate, z_e_rate = position_error_rate(eta, nu, target_position, theta_F,
                                                       psi_F, u_F, q_F, r_F)
    phi, theta, psi = float(eta[3]), float(eta[4]), float(eta[5])
    cf, sf = math.cos(phi), math.sin(phi)
    q, r = float(nu[4]), float(nu[5])
    theta_rate = q * cf - r * sf
    psi_rate = (q * sf + r * cf) / math.cos(theta)
    _, psi_e = attitude_error(theta, psi, theta_F, psi_F)
    theta_e_rate = theta_rate - q_F
    psi_e_rate = -q_F * math.tan(theta_F) * psi_e + math.cos(theta_F) * psi_rate - r_F
    return x_e_rate, y_e_rate, z_e_rate, theta_e_rate, psi_e_rate
