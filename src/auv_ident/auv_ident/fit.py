"""The least-squares fit of the vehicle's coefficients from manoeuvre samples.

Model: the coupled 6-DOF model of the plant and of the feasibility check
(auv_common.vehicle_model, docs/method.md (2)), whose subset the autopilot's decoupled model (3)
uses. At each pair of consecutive instants k, k+1 the equation error is, per degree of
freedom j of surge, sway, heave, pitch and yaw,

    e_j = [M(theta) (nu_r[k+1] - nu_r[k]) / dt]_j - F_j(x_mid, act_mid; theta)

with M = M_RB + M_A the mass matrix, F the model's generalized force (drag, lift, fins,
propeller, restoring, Coriolis) at the mid-point of the two instants, and theta the
coefficients fitted (FITTED). Both terms are linear in theta, so the fit is a linear
least-squares problem, bounded (scipy.optimize.lsq_linear) so that the coefficients keep
the physics' signs (SIGNS: drag and damping dissipative, thrust and the restoring
moment positive, fin effectiveness of the sign the data show); each row is weighted by the residual
spread of its degree of freedom (two passes), and each coefficient has a prior, the
described vehicle's value with a standard deviation of `prior_sd` times its size, so
that what the data do not hold (a direction no manoeuvre excites) stays where the
description put it. The coefficients not fitted (mass, inertia, added masses, the
added-mass cross terms, geometry, limits) are the described vehicle's.

Why the coupled model rather than (3) alone: the feasibility check predicts turns and
climbs with the coupled model, and (3) would push the sway-yaw coupling (N_uv u v) into
the yaw damping; fitted in the coupled model, the same coefficients serve the autopilot
((3) takes N_rr, N_ur, N_uudr, M_qq, M_uq, M_uuds, z_g, X_uu and the thrust from them)
and the feasibility check. The data fix ratios of forces to inertia: the mass is the
described weight, and the inertias and added masses stay as described.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, stats

from auv_common import propeller
from auv_common.vehicle_model import coupled_coefficients, generalized_force, mass_matrix

# Coefficients fitted, by the degree of freedom whose equation holds them (z_g is in
# several: the restoring moment of pitch and roll and the rigid-body terms).
FITTED = {
    'surge': ('X_uu', 'prop_thrust_nominal', 'X_vr', 'X_rr'),
    'sway': ('Y_vv', 'Y_uv', 'Y_ur', 'Y_uudr'),
    'heave': ('Z_ww', 'Z_uw', 'Z_uq', 'Z_uuds'),
    'pitch': ('M_ww', 'M_uw', 'M_uq', 'M_qq', 'M_uuds', 'z_g'),
    'yaw': ('N_vv', 'N_uv', 'N_ur', 'N_rr', 'N_uudr'),
}
# The physics' signs (Prestero's axes, docs/method.md (2)): -1 a coefficient <= 0, +1 >= 0.
# Quadratic drag and damping dissipate (X_uu, Y_vv, Z_ww, M_qq, N_rr); the lift's
# damping of a sideslip, angle of attack, pitch rate and yaw rate opposes it (Y_uv,
# Z_uw, M_uq, N_ur); the propeller pushes forward and the centre of gravity is below
# the centre of buoyancy (z_g, a restoring moment). Not bounded: the coupling terms
# whose sign the body's shape sets (the Munk moments M_uw, N_uv; Y_ur, Z_uq, M_ww,
# N_vv, X_vr, X_rr).
SIGNS = {'X_uu': -1, 'Y_vv': -1, 'Z_ww': -1, 'M_qq': -1, 'N_rr': -1,
         'Y_uv': -1, 'Z_uw': -1, 'M_uq': -1, 'N_ur': -1,
         'prop_thrust_nominal': +1, 'z_g': +1}
# Fin effectiveness: of the sign the data show (the unbounded fit's), whatever the
# description says; the report names a sign that differs from the description's.
FINS = ('Y_uudr', 'Z_uuds', 'M_uuds', 'N_uudr')
DOFS = {'surge': 0, 'sway': 1, 'heave': 2, 'pitch': 4, 'yaw': 5}
MIN_SPEED = 0.3     # m/s: instants slower than this are left out (fins say little)


@dataclass
class Coefficient:
    name: str
    prior: float
    value: float
    ci95: float          # half width of the 95 % confidence interval (0 on a bound)
    bound: str = ''      # '' or the bound it sits on ('<= 0', '>= 0'): the data did not
                         # determine it; the unbounded fit would have crossed it
    unbounded: float = math.nan   # the unbounded fit's value


@dataclass
class FitResult:
    vehicle: object          # the identified VehicleParams
    prior: object            # the described VehicleParams
    coefficients: list       # [Coefficient]
    residuals: dict          # dof -> (rms before (prior), rms after, R^2 after), N or N m
    rows: int                # instants used
    measured: dict           # dof -> array: M nu_r' (N or N m)
    predicted: dict          # dof -> array: F of the identified vehicle
    t: np.ndarray            # the instants' mid-points, s


def _pairs(samples):
    """(dt, mid-point states, mid-point actuators, nu_r differences) of the consecutive
    instants of each Samples, instants slower than MIN_SPEED and gaps beyond 3 median
    periods left out."""
    dts, xs, acts, dnus, ts = [], [], [], [], []
    for s in samples:
        dt = np.diff(s.t)
        if len(dt) == 0:
            continue
        period = float(np.median(dt))
        keep = (dt > 0.0) & (dt < 3.0 * period)
        keep &= (np.minimum(s.nu_r[:-1, 0], s.nu_r[1:, 0]) > MIN_SPEED)
        x = np.hstack([s.eta, s.nu_r])
        mid = 0.5 * (x[:-1] + x[1:])
        # thrust goes with n|n|: its mid-point value is the mean of the ends' n|n|
        nn = propeller.signed_square(s.act[:, 0])
        act = np.column_stack([0.5 * (nn[:-1] + nn[1:]), 0.5 * (s.act[:-1, 1:] + s.act[1:, 1:])])
        dts.append(dt[keep])
        xs.append(mid[keep])
        acts.append(act[keep])
        dnus.append((s.nu_r[1:] - s.nu_r[:-1])[keep])
        ts.append(0.5 * (s.t[:-1] + s.t[1:])[keep])
    if not dts:
        return None
    return (np.concatenate(dts), np.vstack(xs), np.vstack(acts), np.vstack(dnus),
            np.concatenate(ts))


def equation_error(vehicle, pairs):
    """(rows, 6) of M nu_r' and of F for `vehicle` at the instants of `pairs`."""
    dt, x, act, dnu, _ = pairs
    coefficients = coupled_coefficients(vehicle)
    # propeller thrust and torque per n|n| (n rad/s), as the plant applies them
    thrust, torque = propeller.gains_rad_s(vehicle)
    force = np.empty((len(dt), 6))
    for k in range(len(dt)):
        nn, ds, dr = act[k]
        force[k] = generalized_force(x[k], coefficients, thrust * nn, torque * nn, 0.0, 0.0,
                                     ds, dr, 0.0, 0.0, 0.0)
    inertial = (dnu / dt[:, None]) @ mass_matrix(vehicle).T
    return inertial, force


def _bounds(names, theta0, unbounded):
    """(lower, upper) of the step theta - theta0 that keeps each coefficient of `names`
    on its SIGNS side of 0 (a fin's on the side of its `unbounded` value)."""
    lower = np.full(len(names), -np.inf)
    upper = np.full(len(names), np.inf)
    for i, name in enumerate(names):
        sign = SIGNS.get(name)
        if name in FINS:
            sign = 1 if unbounded[i] >= 0.0 else -1
        if sign == -1:
            upper[i] = -theta0[i]
        elif sign == 1:
            lower[i] = -theta0[i]
    return lower, upper


def _bound_text(lower, upper, on_bound):
    """'<= 0' / '>= 0' for a coefficient on its bound, else ''."""
    if not on_bound:
        return ''
    return '<= 0' if np.isfinite(upper) else '>= 0'


def _linearized(prior, pairs, names, rows):
    """(theta0, e0, A) of the equation error in the coefficients `names`: the prior's
    values, its error (N, dofs) and the exact differences A (N, dofs, params), with
    e = e0 + A (theta - theta0) (the error is linear in theta)."""
    theta0 = np.array([getattr(prior, n) for n in names])

    def error(theta):
        vehicle = prior.replace(**dict(zip(names, (float(v) for v in theta))))
        inertial, force = equation_error(vehicle, pairs)
        return (inertial - force)[:, rows]

    e0 = error(theta0)
    steps = np.where(np.abs(theta0) > 1e-6, np.abs(theta0), 1e-3)
    columns = []
    for i, h in enumerate(steps):
        theta = theta0.copy()
        theta[i] += h
        columns.append((error(theta) - e0) / h)
    return theta0, e0, np.stack(columns, axis=-1)


def _system(A, e0, scale, prior_sigma):
    """(lhs, rhs) of the weighted least-squares step with the priors' rows."""
    count = A.shape[-1]
    lhs = np.vstack([(A / scale[None, :, None]).reshape(-1, count),
                     np.diag(1.0 / prior_sigma)])
    rhs = np.concatenate([(-e0 / scale).ravel(), np.zeros(count)])
    return lhs, rhs


def _solve(names, theta0, e0, A, prior_sigma):
    """(delta, delta_free, lower, upper, lhs): the bounded step (two passes, each row
    weighted by the residual spread of its degree of freedom), the unbounded one, the
    bounds of the step and the last pass's weighted system."""
    scale = np.sqrt(np.mean(e0 ** 2, axis=0)) + 1e-9
    delta_free = None
    for _ in range(2):
        lhs, rhs = _system(A, e0, scale, prior_sigma)
        delta_free, *_ = linalg.lstsq(lhs, rhs)
        lower, upper = _bounds(names, theta0, theta0 + delta_free)
        delta = optimize.lsq_linear(lhs, rhs, bounds=(lower, upper), method='bvls',
                                    tol=1e-12).x
        after = e0 + A @ delta
        scale = np.sqrt(np.mean(after ** 2, axis=0)) + 1e-9
    lhs, _ = _system(A, e0, scale, prior_sigma)
    return delta, delta_free, lower, upper, lhs


def _covariance(lhs, delta, lower, upper):
    """(covariance, on_bound) of the step. On a bound: the coefficient's interval is not
    the data's (it is held there); the others' are those of the fit with the bound ones
    fixed."""
    on_bound = np.array([(np.isfinite(lo) and d <= lo + 1e-9 * max(1.0, abs(lo))) or
                         (np.isfinite(hi) and d >= hi - 1e-9 * max(1.0, abs(hi)))
                         for d, lo, hi in zip(delta, lower, upper)], dtype=bool)
    covariance = np.zeros((len(delta), len(delta)))
    free = ~on_bound
    if free.any():
        sub = lhs[:, free]
        covariance[np.ix_(free, free)] = linalg.pinv(sub.T @ sub)
    return covariance, on_bound


def _residuals(fitted, e0, inertial, force):
    """(residuals, measured, predicted) per degree of freedom: rms before and after and
    R^2 after, and the measured and predicted generalized forces."""
    residuals, measured, predicted = {}, {}, {}
    for column, dof in enumerate(fitted):
        j = DOFS[dof]
        spread = np.sum((inertial[:, j] - inertial[:, j].mean()) ** 2) or 1.0
        r2 = 1.0 - np.sum((inertial[:, j] - force[:, j]) ** 2) / spread
        residuals[dof] = (float(np.sqrt(np.mean(e0[:, column] ** 2))),
                          float(np.sqrt(np.mean((inertial[:, j] - force[:, j]) ** 2))),
                          float(r2))
        measured[dof], predicted[dof] = inertial[:, j], force[:, j]
    return residuals, measured, predicted


def fit(samples, prior, prior_sd=1.0, fitted=FITTED):
    """FitResult of a list of Samples against the described VehicleParams `prior`.
    ValueError when the samples hold too few instants."""
    pairs = _pairs(samples)
    names = [n for dof in fitted for n in fitted[dof]]
    if pairs is None or len(pairs[0]) < 10 * len(names):
        raise ValueError(f'{0 if pairs is None else len(pairs[0])} usable instants (moving '
                         f'faster than {MIN_SPEED} m/s): too few to fit {len(names)} '
                         'coefficients; record the manoeuvres first')
    theta0, e0, A = _linearized(prior, pairs, names, [DOFS[d] for d in fitted])
    prior_sigma = prior_sd * np.where(np.abs(theta0) > 1e-6, np.abs(theta0), 1.0)
    delta, delta_free, lower, upper, lhs = _solve(names, theta0, e0, A, prior_sigma)
    covariance, on_bound = _covariance(lhs, delta, lower, upper)
    z = stats.norm.ppf(0.975)
    theta = theta0 + delta
    vehicle = prior.replace(**dict(zip(names, (float(v) for v in theta))))
    inertial, force = equation_error(vehicle, pairs)
    residuals, measured, predicted = _residuals(fitted, e0, inertial, force)
    coefficients = [
        Coefficient(n, float(p), float(v), float(z * math.sqrt(max(c, 0.0))),
                    _bound_text(lo, hi, b), float(p + f))
        for n, p, v, c, lo, hi, b, f in zip(names, theta0, theta, np.diag(covariance),
                                             lower + theta0, upper + theta0, on_bound,
                                             delta_free)]
    vehicle.check()
    return FitResult(vehicle, prior, coefficients, residuals, len(pairs[0]), measured,
                     predicted, pairs[4])
