"""The decoupled model (3) of docs/method.md: the model the autopilot assumes, with nominal
coefficients. The simulated plant can also run it (to check the controller exactly).

    u_r' = F_u u_r + F_X X_tau + d_u          v_r' = F_v v_r + d_v
    w_r' = F_w w_r + d_w                      p'   = F_p p + d_p
    q'   = F_q q + F_M M_HS + F_M M_tau + d_q r'   = F_r r + F_N N_tau + d_r
"""

import math
from typing import NamedTuple

import numpy as np


class DecoupledTerms(NamedTuple):
    """The F-terms of (3) at one relative velocity nu_r = [u_r v_r w_r p q r]."""

    F_u: float
    F_X: float
    F_v: float
    F_w: float
    F_p: float
    F_q: float
    F_M: float
    F_r: float
    F_N: float


def model_coefficients(vehicle):
    """The nominal coefficients of (3) for `vehicle` (a VehicleParams) as a plain tuple,
    the `model` argument of decoupled_terms_of and of the laws' kernel functions:
    (m - X_udot, X_uu, m - Y_vdot, Y_vv, m - Z_wdot, Z_ww, I_xx - K_pdot, K_pp,
    I_yy - M_qdot, M_qq, M_uq, I_zz - N_rdot, N_rr, N_ur, -z_g G)."""
    m = vehicle.mass
    return (m - vehicle.X_udot, vehicle.X_uu, m - vehicle.Y_vdot, vehicle.Y_vv,
            m - vehicle.Z_wdot, vehicle.Z_ww, vehicle.I_xx - vehicle.K_pdot, vehicle.K_pp,
            vehicle.I_yy - vehicle.M_qdot, vehicle.M_qq, vehicle.M_uq,
            vehicle.I_zz - vehicle.N_rdot, vehicle.N_rr, vehicle.N_ur,
            -vehicle.z_g * vehicle.weight)


def decoupled_terms_of(model, u_r, v_r, w_r, p, q, r):
    """The F-terms of (3), (F_u, F_X, F_v, F_w, F_p, F_q, F_M, F_r, F_N), at the relative
    velocity (u_r, v_r, w_r, p, q, r) for the coefficients `model` (model_coefficients):
    floats in and out, so that a compiled loop can run this source."""
    (m_u, X_uu, m_v, Y_vv, m_w, Z_ww, I_p, K_pp, I_q, M_qq, M_uq, I_r, N_rr, N_ur,
     _zgG) = model
    return (X_uu * abs(u_r) / m_u, 1.0 / m_u, Y_vv * abs(v_r) / m_v, Z_ww * abs(w_r) / m_w,
            K_pp * abs(p) / I_p, (M_qq * abs(q) + M_uq * u_r) / I_q, 1.0 / I_q,
            (N_rr * abs(r) + N_ur * u_r) / I_r, 1.0 / I_r)


def decoupled_terms(vehicle, nu_r):
    """F-terms of (3) for `vehicle` (a VehicleParams) at the relative velocity `nu_r`."""
    u_r, v_r, w_r, p, q, r = (float(x) for x in nu_r)
    return DecoupledTerms(*decoupled_terms_of(model_coefficients(vehicle), u_r, v_r, w_r,
                                              p, q, r))


def restoring_moment_of(model, theta):
    """M_HS = -z_g G sin(theta), N m, for the coefficients `model` (model_coefficients)."""
    return model[14] * math.sin(theta)


def restoring_pitch_moment(vehicle, theta):
    """M_HS = -z_g G sin(theta) of g(eta), N m (W = B = G)."""
    return restoring_moment_of(model_coefficients(vehicle), theta)


def decoupled_acceleration(vehicle, nu_r, phi, theta, X_tau, M_tau, N_tau, d=None):
    """nu_r' of (3) for the inputs X_tau (N), M_tau, N_tau (N m) and disturbance d (6,)."""
    f = decoupled_terms(vehicle, nu_r)
    u_r, v_r, w_r, p, q, r = (float(x) for x in nu_r)
    d = np.zeros(6) if d is None else np.asarray(d, dtype=float)
    return np.array([
        f.F_u * u_r + f.F_X * X_tau + d[0],
        f.F_v * v_r + d[1],
        f.F_w * w_r + d[2],
        f.F_p * p + d[3],
        f.F_q * q + f.F_M * restoring_pitch_moment(vehicle, theta) + f.F_M * M_tau + d[4],
        f.F_r * r + f.F_N * N_tau + d[5],
    ])
