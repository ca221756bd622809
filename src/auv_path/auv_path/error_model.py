"""The Serret-Frenet error model of PAPER.md section 2: the vehicle's position and
attitude errors relative to the virtual target, expressed in {SF}."""

import math

import numpy as np

from auv_common.angles import wrap_to_pi
from auv_common.frames import rotation_matrix


def rotation_inertial_to_sf(theta_F, psi_F):
    """R1 of section 2: the rotation from {I} (NED) to {SF} for tangent elevation theta_F
    and azimuth psi_F (rad). Orthonormal; its first row is the path tangent."""
    ct, st = math.cos(theta_F), math.sin(theta_F)
    cp, sp = math.cos(psi_F), math.sin(psi_F)
    return np.array([[cp * ct, sp * ct, -st],
                     [-sp, cp, 0.0],
                     [cp * st, sp * st, ct]])


def ned_to_sf(vector, theta_F, psi_F):
    """R1 vector: a vector in {I} (NED) expressed in {SF}, as a tuple (the rows of
    `rotation_inertial_to_sf` written out: scalar arithmetic for the control loop)."""
    x, y, z = float(vector[0]), float(vector[1]), float(vector[2])
    ct, st = math.cos(theta_F), math.sin(theta_F)
    cp, sp = math.cos(psi_F), math.sin(psi_F)
    return (cp * ct * x + sp * ct * y - st * z,
            -sp * x + cp * y,
            cp * st * x + sp * st * y + ct * z)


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


def sf_angular_velocity(theta_F, q_F, r_F):
    """Angular velocity of {SF} relative to {I}, in {SF} axes, rad/s: [-tan(theta_F) r_F,
    q_F, r_F] (the frame has no roll; theta_F' = q_F, psi_F' = r_F / cos(theta_F))."""
    return np.array([-math.tan(theta_F) * r_F, q_F, r_F])


def error_rates(eta, nu, target_position, theta_F, psi_F, u_F, q_F, r_F):
    """Time derivatives (x_e', y_e', z_e', theta_e^B', psi_e^B') of `tracking_errors`,
    exactly from the kinematics (not the approximations of (5)).

    eta = [x y z phi theta psi], nu = [u v w p q r] absolute body velocity (FRD). With
    P_e1 = R1 (p - P_P): P_e1' = R1 J1(eta) nu_1 - [u_F, 0, 0] - omega_F x P_e1, omega_F of
    `sf_angular_velocity`. theta_e' = theta' - q_F and
    psi_e' = -q_F tan(theta_F) psi_e + cos(theta_F) psi' - r_F as in (6), with theta',
    psi' from J2 of (1) (roll included).
    """
    phi, theta, psi = float(eta[3]), float(eta[4]), float(eta[5])
    r1 = rotation_inertial_to_sf(theta_F, psi_F)
    cf, sf = math.cos(phi), math.sin(phi)
    ct = math.cos(theta)
    velocity = rotation_matrix(phi, theta, psi) @ np.asarray(nu[:3], dtype=float)
    p_e1 = position_error(eta[:3], target_position, theta_F, psi_F)
    p_e1_rate = r1 @ velocity - np.cross(sf_angular_velocity(theta_F, q_F, r_F), p_e1)
    p_e1_rate[0] -= u_F  # R1 (u_F t) = [u_F, 0, 0]
    q, r = float(nu[4]), float(nu[5])
    theta_rate = q * cf - r * sf
    psi_rate = (q * sf + r * cf) / ct
    _, psi_e = attitude_error(theta, psi, theta_F, psi_F)
    theta_e_rate = theta_rate - q_F
    psi_e_rate = -q_F * math.tan(theta_F) * psi_e + math.cos(theta_F) * psi_rate - r_F
    return (float(p_e1_rate[0]), float(p_e1_rate[1]), float(p_e1_rate[2]),
            theta_e_rate, psi_e_rate)
