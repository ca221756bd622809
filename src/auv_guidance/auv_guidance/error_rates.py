"""Measured rates of the Serret-Frenet position error (pure numpy, no ROS).

The derivatives of theta_ed^B and psi_ed^B need d/dt of y_e and z_e. Model (5) gives
them only up to the unknown k_u, k_y, alpha and beta; the kinematics of the measured
motion give them exactly. With P_e1 = R1 (P_O1 - P_P1) (PAPER.md section 2),

    d P_e1/dt = dR1/dt (P_O1 - P_P1) + R1 (J1(eta) nu_1 - u_F t),

where nu_1 = [u v w] is the absolute body velocity, t the path tangent (first row of R1)
and dR1/dt follows from dtheta_F/dt = q_F and dpsi_F/dt = r_F / cos(theta_F). Written out
with the rows t, n, b of R1:

    x_e_dot = t . p_dot - u_F + r_F y_e - q_F z_e
    y_e_dot = n . p_dot - r_F x_e - r_F tan(theta_F) z_e
    z_e_dot = b . p_dot + q_F x_e + r_F tan(theta_F) y_e

On a straight level path with the vehicle's velocity at sideslip beta and attack alpha
this is (5) with beta, alpha read as tan(beta) = v/u, tan(alpha) = -w/u.
"""

import math

from auv_common.frames import body_to_ned
from auv_guidance.ilos import PathFrame, TrackingErrors
from auv_path.error_model import ned_to_sf, position_error, tracking_errors


def position_error_rate(eta, nu, target_position, theta_F, psi_F, u_F, q_F, r_F):
    """(x_e_dot, y_e_dot, z_e_dot), m/s, of the vehicle eta = [x y z phi theta psi] (NED)
    moving with absolute body velocity nu = [u v w ...] (FRD) relative to the target at
    target_position (NED, m) moving along the path at u_F (m/s) with {SF} rates q_F, r_F (rad/s).
    """
    p_dot = body_to_ned(eta[3], eta[4], eta[5], nu[0], nu[1], nu[2])
    x_e, y_e, z_e = position_error(eta[:3], target_position, theta_F, psi_F)
    t_dot, n_dot, b_dot = ned_to_sf(p_dot, theta_F, psi_F)   # t, n, b: the rows of R1
    tan_f = math.tan(theta_F)
    x_e_dot = t_dot - u_F + r_F * y_e - q_F * z_e
    y_e_dot = n_dot - r_F * x_e - r_F * tan_f * z_e
    z_e_dot = b_dot + q_F * x_e + r_F * tan_f * y_e
    return float(x_e_dot), float(y_e_dot), float(z_e_dot)


def guidance_inputs(eta, nu, target_position, theta_F, psi_F, u_F, q_F, r_F):
    """(TrackingErrors, PathFrame) of one instant for ImprovedILOS/ClassicILOS.step from the
    vehicle (eta NED, absolute body velocity nu FRD) and the target (P_P NED m, theta_F,
    psi_F rad, u_F m/s, q_F, r_F rad/s): what the node and a batch runner both call."""
    x_e, y_e, z_e, theta_e, psi_e = tracking_errors(eta, target_position, theta_F, psi_F)
    _, y_e_dot, z_e_dot = position_error_rate(eta, nu, target_position, theta_F, psi_F,
                                              u_F, q_F, r_F)
    return (TrackingErrors(x_e, y_e, z_e, theta_e, psi_e, y_e_dot, z_e_dot),
            PathFrame(theta_F, psi_F, q_F, r_F))
