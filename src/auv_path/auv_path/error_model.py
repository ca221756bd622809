"""The Serret-Frenet error model of PAPER.md section 2: the vehicle's position and
attitude errors relative to the virtual target, expressed in {SF}."""

import math

import numpy as np

from auv_common.angles import wrap_to_pi


def rotation_inertial_to_sf(theta_F, psi_F):
    """R1 of section 2: the rotation from {I} (NED) to {SF} for tangent elevation theta_F
    and azimuth psi_F (rad). Orthonormal; its first row is the path tangent."""
    ct, st = math.cos(theta_F), math.sin(theta_F)
    cp, sp = math.cos(psi_F), math.sin(psi_F)
    return np.array([[cp * ct, sp * ct, -st],
                     [-sp, cp, 0.0],
                     [cp * st, sp * st, ct]])


def position_error(position, target_position, theta_F, psi_F):
    """P_e1 = [x_e y_e z_e] = R1 (P_O1 - P_P1): vehicle minus target, in {SF}, m."""
    diff = np.asarray(position, dtype=float) - np.asarray(target_position, dtype=float)
    return rotation_inertial_to_sf(theta_F, psi_F) @ diff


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
