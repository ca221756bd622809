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


def decoupled_terms(vehicle, nu_r):
    """F-terms of (3) for `vehicle` (a VehicleParams) at the relative velocity `nu_r`."""
    u_r, v_r, w_r, p, q, r = (float(x) for x in nu_r)
    m = vehicle.mass
    return DecoupledTerms(
        F_u=vehicle.X_uu * abs(u_r) / (m - vehicle.X_udot),
        F_X=1.0 / (m - vehicle.X_udot),
        F_v=vehicle.Y_vv * abs(v_r) / (m - vehicle.Y_vdot),
        F_w=vehicle.Z_ww * abs(w_r) / (m - vehicle.Z_wdot),
        F_p=vehicle.K_pp * abs(p) / (vehicle.I_xx - vehicle.K_pdot),
        F_q=(vehicle.M_qq * abs(q) + vehicle.M_uq * u_r) / (vehicle.I_yy - vehicle.M_qdot),
        F_M=1.0 / (vehicle.I_yy - vehicle.M_qdot),
        F_r=(vehicle.N_rr * abs(r) + vehicle.N_ur * u_r) / (vehicle.I_zz - vehicle.N_rdot),
        F_N=1.0 / (vehicle.I_zz - vehicle.N_rdot),
    )


def restoring_pitch_moment(vehicle, theta):
    """M_HS = -z_g G sin(theta) of g(eta), N m (W = B = G)."""
    return -vehicle.z_g * vehicle.weight * math.sin(theta)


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
