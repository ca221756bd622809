"""The vehicle's equations: Prestero's coupled nonlinear 6-DOF REMUS-100 model
(docs/method.md (1)-(2), docs/vehicle.md), written as a pure right-hand side of plain
floats so that it is fast in CPython and compiles (numba) without change. The plant
(auv_dynamics) integrates it; the feasibility check (auv_path) solves its steady states
and the identification (auv_ident) fits its coefficients, neither needing the simulator.
The decoupled model (3) the autopilot assumes is auv_common.decoupled_model; the
propeller law that gives tau is auv_common.propeller.

State x = (x, y, z, phi, theta, psi, u_r, v_r, w_r, p, q, r): the pose eta in {I} (NED,
m and rad) and the body velocity RELATIVE TO THE WATER nu_r (FRD, m/s and rad/s). The
plant integrates nu_r, not nu; nu = nu_r + [J1^T v_c^I, 0, 0, 0].

Dynamics (Fossen's relative-velocity form of Prestero's equations):

    (M_RB + M_A) nu_r' = tau_RB(nu_r) + tau_hydro(nu_r) + tau_HS(eta) + tau + tau_FK

* tau_RB: the rigid-body Coriolis/centripetal terms of the Newton-Euler equations about
  the CB (origin) with the CG at r_g, evaluated at nu_r. For a current constant in {I}
  this is exact (M_RB nu' + C_RB(nu) nu = M_RB nu_r' + C_RB(nu_r) nu_r, Fossen 2011
  Property 8.1).
* tau_FK: the current-acceleration (Froude-Krylov) term for a current that varies in
  time. With a_c = J1^T dv_c^I/dt (the current's acceleration in body axes), the
  pressure gradient of the accelerating water pushes (B/g) a_c at the CB and the
  rigid body needs M_RB [a_c, 0] to keep up, so tau_FK = [(B/g - m) a_c, -m r_g x a_c].
  A neutrally buoyant body with CG = CB moving with the water keeps moving with it.
* tau_hydro: Prestero's sums: quadratic drag (C.2, C.3), added-mass cross terms
  (C.6, C.8), combined body lift + fin + added-mass terms (B.1, B.2) and fin lift
  (C.10, u_r^2 delta). The u-coupled added-mass terms (Y_ura, Z_uqa, M_uqa, M_uwa, N_uva,
  N_ura) are contained in the combined terms (Y_ur, Z_uq, M_uq, M_uw, N_uv, N_ur) and are
  not added again; the others (X_wq, X_qq, X_vr, X_rr, Y_wp, Y_pq, Z_vp, Z_rp, M_vp,
  M_rp, N_wp, N_pq) are. tests/test_dynamics_model.py checks these cross
  terms against Fossen's matrix form of the added-mass Coriolis force built from M_A.
* tau_HS: weight at the CG and buoyancy at the CB (W and B are parameters).
* tau: propeller thrust X and torque K, or the generalized forces of a wrench command.

Kinematics (1): eta' = J(eta) nu_r + [v_c^I, 0, 0, 0].
"""

import math

import numpy as np

# Beyond this pitch the Euler-angle kinematics (1) are too close to their singularity.
THETA_LIMIT = math.radians(85.0)


class AttitudeSingularityError(RuntimeError):
    """The pitch angle theta came too close to +-90 deg (Euler-angle singularity of J2)."""


def check_pitch(theta):
    """Raise AttitudeSingularityError when |theta| exceeds THETA_LIMIT (85 deg)."""
    if not abs(theta) < THETA_LIMIT:
        raise AttitudeSingularityError(
            f'pitch angle theta = {math.degrees(theta):.2f} deg is beyond +-85 deg: the '
            'Euler-angle kinematics J2 of (1) are singular at theta = +-90 deg')


def rigid_body_mass_matrix(vehicle):
    """M_RB about the CB (origin) with the CG at (x_g, y_g, z_g), 6x6 array."""
    m = vehicle.mass
    xg, yg, zg = vehicle.x_g, vehicle.y_g, vehicle.z_g
    return np.array([
        [m, 0.0, 0.0, 0.0, m * zg, -m * yg],
        [0.0, m, 0.0, -m * zg, 0.0, m * xg],
        [0.0, 0.0, m, m * yg, -m * xg, 0.0],
        [0.0, -m * zg, m * yg, vehicle.I_xx, 0.0, 0.0],
        [m * zg, 0.0, -m * xg, 0.0, vehicle.I_yy, 0.0],
        [-m * yg, m * xg, 0.0, 0.0, 0.0, vehicle.I_zz]])


def added_mass_matrix(vehicle):
    """M_A of the C.5 added-mass derivatives (Fossen's sign: M_A = -[derivatives]), 6x6."""
    M_A = np.zeros((6, 6))
    M_A[0, 0] = -vehicle.X_udot
    M_A[1, 1], M_A[1, 5] = -vehicle.Y_vdot, -vehicle.Y_rdot
    M_A[2, 2], M_A[2, 4] = -vehicle.Z_wdot, -vehicle.Z_qdot
    M_A[3, 3] = -vehicle.K_pdot
    M_A[4, 2], M_A[4, 4] = -vehicle.M_wdot, -vehicle.M_qdot
    M_A[5, 1], M_A[5, 5] = -vehicle.N_vdot, -vehicle.N_rdot
    return M_A


def mass_matrix(vehicle):
    """M = M_RB + M_A of (2), 6x6."""
    return rigid_body_mass_matrix(vehicle) + added_mass_matrix(vehicle)


def coupled_coefficients(vehicle):
    """The flat tuple of numbers `coupled_rhs` needs (compute once per parameter set).

    Includes the inverse of M = M_RB + M_A (36 numbers, row-major), so that the rhs
    never inverts or allocates a matrix.
    """
    v = vehicle
    minv = np.linalg.inv(mass_matrix(v))
    return (v.mass, v.x_g, v.y_g, v.z_g, v.x_b, v.y_b, v.z_b, v.weight, v.buoyancy,
            v.buoyancy / v.g, v.I_xx, v.I_yy, v.I_zz,
            v.X_uu, v.X_wq, v.X_qq, v.X_vr, v.X_rr,
            v.Y_vv, v.Y_rr, v.Y_uv, v.Y_ur, v.Y_wp, v.Y_pq, v.Y_uudr,
            v.Z_ww, v.Z_qq, v.Z_uw, v.Z_uq, v.Z_vp, v.Z_rp, v.Z_uuds,
            v.K_pp,
            v.M_ww, v.M_qq, v.M_uw, v.M_uq, v.M_vp, v.M_rp, v.M_uuds,
            v.N_vv, v.N_rr, v.N_uv, v.N_ur, v.N_wp, v.N_pq, v.N_uudr,
            tuple(float(e) for e in minv.ravel()))


def coupled_rhs(x, c, X_ext, K_ext, M_ext, N_ext, delta_s, delta_r,
                vc_n, vc_e, vc_d, ac_n, ac_e, ac_d):
    """Time derivative of the 12-state x = (eta, nu_r) of the coupled model: the
    kinematics (1) and nu_r' = M^-1 F of (2), F the `generalized_force`.

    c: `coupled_coefficients(vehicle)`. X_ext, K_ext (N, N m): propeller thrust and
    torque (or the wrench's X_tau); M_ext, N_ext (N m): extra pitch and yaw moments (the
    wrench's M_tau, N_tau; 0 with fins). delta_s, delta_r (rad): stern plane and rudder.
    vc_* (m/s): current in {I}; ac_* (m/s^2): its time derivative in {I}.
    Returns a tuple of 12 floats. Pure function of its arguments.
    """
    phi, theta, psi, u, v, w, p, q, r = x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    ss, cs = math.sin(psi), math.cos(psi)
    # J1 of (1), {B} -> {I}
    j11, j12, j13 = cs * ct, cs * st * sf - ss * cf, cs * st * cf + ss * sf
    j21, j22, j23 = ss * ct, ss * st * sf + cs * cf, ss * st * cf - cs * sf
    j31, j32, j33 = -st, ct * sf, ct * cf
    # Kinematics (1)
    dx = j11 * u + j12 * v + j13 * w + vc_n
    dy = j21 * u + j22 * v + j23 * w + vc_e
    dz = j31 * u + j32 * v + j33 * w + vc_d
    tmp = q * sf + r * cf
    dphi = p + tmp * st / ct
    dtheta = q * cf - r * sf
    dpsi = tmp / ct
    # Current acceleration in {B}: a_c = J1^T dv_c/dt
    acx = j11 * ac_n + j21 * ac_e + j31 * ac_d
    acy = j12 * ac_n + j22 * ac_e + j32 * ac_d
    acz = j13 * ac_n + j23 * ac_e + j33 * ac_d
    X, Y, Z, K, M, N = generalized_force(x, c, X_ext, K_ext, M_ext, N_ext, delta_s, delta_r,
                                         acx, acy, acz)
    mi = c[-1]
    return (dx, dy, dz, dphi, dtheta, dpsi,
            mi[0] * X + mi[1] * Y + mi[2] * Z + mi[3] * K + mi[4] * M + mi[5] * N,
            mi[6] * X + mi[7] * Y + mi[8] * Z + mi[9] * K + mi[10] * M + mi[11] * N,
            mi[12] * X + mi[13] * Y + mi[14] * Z + mi[15] * K + mi[16] * M + mi[17] * N,
            mi[18] * X + mi[19] * Y + mi[20] * Z + mi[21] * K + mi[22] * M + mi[23] * N,
            mi[24] * X + mi[25] * Y + mi[26] * Z + mi[27] * K + mi[28] * M + mi[29] * N,
            mi[30] * X + mi[31] * Y + mi[32] * Z + mi[33] * K + mi[34] * M + mi[35] * N)


def generalized_force(x, c, X_ext, K_ext, M_ext, N_ext, delta_s, delta_r, acx, acy, acz):
    """F of (2), M nu_r' = F (6 floats, N and N m) at the 12-state x: hydrostatics, the
    rigid-body terms moved to the right-hand side, Prestero's force and moment sums and
    the Froude-Krylov term of the current's acceleration ac* (m/s^2, in {B}). c, X_ext ..
    delta_r as in `coupled_rhs`."""
    (m, xg, yg, zg, xb, yb, zb, W, B, m_disp, Ixx, Iyy, Izz,
     X_uu, X_wq, X_qq, X_vr, X_rr,
     Y_vv, Y_rr, Y_uv, Y_ur, Y_wp, Y_pq, Y_uudr,
     Z_ww, Z_qq, Z_uw, Z_uq, Z_vp, Z_rp, Z_uuds,
     K_pp,
     M_ww, M_qq, M_uw, M_uq, M_vp, M_rp, M_uuds,
     N_vv, N_rr, N_uv, N_ur, N_wp, N_pq, N_uudr, _) = c
    phi, theta, u, v, w, p, q, r = x[3], x[4], x[6], x[7], x[8], x[9], x[10], x[11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    # Hydrostatics: weight at the CG, buoyancy at the CB; g_b = direction of gravity in {B}
    gx, gy, gz = -st, ct * sf, ct * cf
    WB = W - B
    mx, my, mz = W * xg - B * xb, W * yg - B * yb, W * zg - B * zb
    # Rigid-body terms (Newton-Euler about the CB, moved to the right-hand side)
    ax = w * q - v * r
    ay = u * r - w * p
    az = v * p - u * q
    cx = p * (xg * p + yg * q + zg * r) - xg * (p * p + q * q + r * r)
    cy = q * (xg * p + yg * q + zg * r) - yg * (p * p + q * q + r * r)
    cz = r * (xg * p + yg * q + zg * r) - zg * (p * p + q * q + r * r)
    fx = m * (ax + cx)
    fy = m * (ay + cy)
    fz = m * (az + cz)
    uu = u * u
    ua, va, wa, pa, qa, ra = abs(u), abs(v), abs(w), abs(p), abs(q), abs(r)
    # Force and moment sums (Prestero's), plus Froude-Krylov
    dm = m_disp - m
    X = (WB * gx + X_uu * u * ua + X_wq * w * q + X_qq * q * q + X_vr * v * r + X_rr * r * r
         + X_ext - fx + dm * acx)
    Y = (WB * gy + Y_vv * v * va + Y_rr * r * ra + Y_uv * u * v + Y_ur * u * r + Y_wp * w * p
         + Y_pq * p * q + Y_uudr * uu * delta_r - fy + dm * acy)
    Z = (WB * gz + Z_ww * w * wa + Z_qq * q * qa + Z_uw * u * w + Z_uq * u * q + Z_vp * v * p
         + Z_rp * r * p + Z_uuds * uu * delta_s - fz + dm * acz)
    K = (my * gz - mz * gy + K_pp * p * pa + K_ext
         - ((Izz - Iyy) * q * r + m * (yg * az - zg * ay)) - m * (yg * acz - zg * acy))
    M = (mz * gx - mx * gz + M_ww * w * wa + M_qq * q * qa + M_uw * u * w + M_uq * u * q
         + M_vp * v * p + M_rp * r * p + M_uuds * uu * delta_s + M_ext
         - ((Ixx - Izz) * r * p + m * (zg * ax - xg * az)) - m * (zg * acx - xg * acz))
    N = (mx * gy - my * gx + N_vv * v * va + N_rr * r * ra + N_uv * u * v + N_ur * u * r
         + N_wp * w * p + N_pq * p * q + N_uudr * uu * delta_r + N_ext
         - ((Iyy - Ixx) * p * q + m * (xg * ay - yg * ax)) - m * (xg * acy - yg * acx))
    return X, Y, Z, K, M, N


def kinematics(eta, nu_r, current_ned):
    """eta' of (1) = J(eta) nu_r + [v_c^I, 0, 0, 0] (6 floats)."""
    phi, theta, psi = eta[3], eta[4], eta[5]
    u, v, w, p, q, r = nu_r
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    ss, cs = math.sin(psi), math.cos(psi)
    tmp = q * sf + r * cf
    return ((cs * ct) * u + (cs * st * sf - ss * cf) * v + (cs * st * cf + ss * sf) * w
            + current_ned[0],
            (ss * ct) * u + (ss * st * sf + cs * cf) * v + (ss * st * cf - cs * sf) * w
            + current_ned[1],
            -st * u + ct * sf * v + ct * cf * w + current_ned[2],
            p + tmp * st / ct, q * cf - r * sf, tmp / ct)

