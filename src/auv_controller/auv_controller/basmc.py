"""The backstepping adaptive sliding-mode autopilot (BASMC) of docs/method.md (9)-(12).

Surge (10), yaw (11) and pitch (12) laws on the decoupled model (3) with nominal
F-terms (auv_common.decoupled_model, VehicleParams of config), adaptive estimates
d_u_hat, d_r_hat, d_q_hat of the lumped disturbances, sig(x) = tanh(k7 x / 2).

Derivatives of the virtual controls (the paper does not say how it gets them): r_d_dot
and q_d_dot are differentiated ANALYTICALLY along (6) wherever the vehicle state enters
(theta' = q, psi_e' from (6) with the measured r, theta_e' = q - q_F), and with a
FILTERED DIFFERENTIATOR (auv_controller.differentiator, time constant
`diff_time_constant`, output clipped to `diff_limit`) for the reference signals whose
derivatives guidance does not publish: theta_ed_dot, psi_ed_dot, q_F, r_F. The clip
keeps the transient bounded when the reference jumps (path segment switch).

Anti-windup: conditional integration. When an actuator saturates and the adaptive law
would move its estimate in the direction that asks for still more of the saturated
force, the estimate is frozen for that step (its rate is 0); it integrates again as soon
as the demand is inside the limits or the error reverses.

Surge also carries the feedforward u_rd_dot (0 for the paper's constant u_rd), so that
V3 decreases for a time-varying u_rd too.
"""

import math
from dataclasses import dataclass

from auv_common.decoupled_model import decoupled_terms, restoring_pitch_moment
from auv_common.schema import POSITIVE, build, check_fields, param
from auv_controller.command import Command
from auv_controller.conditioning import SmoothedDifferentiator, switching

INTERNAL_FIELDS = (
    'u_re',                  # u_r - u_rd, m/s
    'theta_tilde',           # theta_e^B - theta_ed^B, rad
    'psi_tilde',             # psi_e^B - psi_ed^B, rad
    'r_d', 'r_d_dot',        # virtual yaw rate (11) and its derivative, rad/s, rad/s^2
    'r_e',                   # r - r_d, rad/s
    'q_d', 'q_d_dot',        # virtual pitch rate (12) and its derivative
    'q_e',                   # q - q_d, rad/s
    'd_u_hat', 'd_r_hat', 'd_q_hat',   # adaptive estimates, m/s^2, rad/s^2, rad/s^2
    'sig_u', 'sig_r', 'sig_q',         # sig(u_re), sig(r_e), sig(q_e)
    'theta_ed_ddot', 'psi_ed_ddot', 'q_F_dot', 'r_F_dot',  # differentiator outputs
    'X_tau_demand', 'M_tau_demand', 'N_tau_demand',        # the laws' output before saturation
    'sat_X', 'sat_M', 'sat_N',         # +1 / -1 saturated above / below, 0 inside
    'freeze_u', 'freeze_r', 'freeze_q',  # 1 while the estimate is held (anti-windup)
)


def sig(x, k7):
    """sig(x) = (1 - e^(-k7 x)) / (1 + e^(-k7 x)) = tanh(k7 x / 2), section 4."""
    return math.tanh(0.5 * k7 * x)



@dataclass(frozen=True)
class BASMCGains:
    """Gains of (10)-(12) (names of docs/method.md) and of the reference differentiator.

    k5, k9, k12: adaptation gains of d_u_hat, d_r_hat, d_q_hat (1/s units of the error);
    k6, k10, k13: feedback gains of u_re, r_e, q_e, 1/s; k8, k11: kinematic gains of
    psi_tilde, theta_tilde, 1/s; k7: sigmoid slope; eps1 (m/s^2), eps2, eps3 (rad/s^2):
    sliding terms; diff_time_constant (s) and diff_limit (rad/s^2) of the differentiator.
    For measured data (auv_controller.conditioning, docs/field.md; 0, the default, is the
    paper's law): layer_u (m/s), layer_r, layer_q (rad/s), the boundary layers of the
    switching terms; reference_time_constant (s), the low-pass of the differentiated
    reference signals.
    """

    k5: float = param('BASMC: adaptation gain of d_u_hat (10)', **POSITIVE)
    k6: float = param('BASMC: surge feedback gain (10)', '1/s', **POSITIVE)
    k7: float = param('BASMC: sigmoid slope, sig(x) = tanh(k7 x / 2)', **POSITIVE)
    k8: float = param('BASMC: yaw kinematic gain of r_d (11)', '1/s', **POSITIVE)
    k9: float = param('BASMC: adaptation gain of d_r_hat (11)', **POSITIVE)
    k10: float = param('BASMC: yaw-rate feedback gain (11)', '1/s', **POSITIVE)
    k11: float = param('BASMC: pitch kinematic gain of q_d (12)', '1/s', **POSITIVE)
    k12: float = param('BASMC: adaptation gain of d_q_hat (12)', **POSITIVE)
    k13: float = param('BASMC: pitch-rate feedback gain (12)', '1/s', **POSITIVE)
    eps1: float = param('BASMC: surge sliding gain epsilon_1 (10)', 'm/s^2', low=0.0)
    eps2: float = param('BASMC: yaw sliding gain epsilon_2 (11)', 'rad/s^2', low=0.0)
    eps3: float = param('BASMC: pitch sliding gain epsilon_3 (12)', 'rad/s^2', low=0.0)
    diff_time_constant: float = param('BASMC: time constant of the reference differentiator',
                                      's', **POSITIVE)
    diff_limit: float = param('BASMC: clip of the differentiator output', 'rad/s^2',
                              **POSITIVE)
    layer_u: float = param('BASMC: boundary layer of the surge switching term (0: '
                           'tanh(k7 x/2))', 'm/s', default=0.0, low=0.0)
    layer_r: float = param('BASMC: boundary layer of the yaw switching term (0: paper)',
                           'rad/s', default=0.0, low=0.0)
    layer_q: float = param('BASMC: boundary layer of the pitch switching term (0: paper)',
                           'rad/s', default=0.0, low=0.0)
    reference_time_constant: float = param('BASMC: low-pass of the differentiated reference '
                                           'signals (0: none, the paper)', 's', default=0.0,
                                           low=0.0)

    def __post_init__(self):
        check_fields(self, 'basmc.')

    @classmethod
    def from_parameters(cls, params, source='autopilot'):
        """From the flat parameters basmc.* (ConfigError naming a missing or bad key)."""
        return build(cls, 'basmc.', params, source)

    @classmethod
    def paper(cls, diff_time_constant, diff_limit):
        """The gains of docs/method.md §6 (errata applied: k11 = 0.1) with the given
        differentiator settings (the paper has none)."""
        return cls(k5=0.1, k6=1.0, k7=25.0, k8=0.1, k9=0.1, k10=1.0, k11=0.1, k12=0.1,
                   k13=1.0, eps1=0.3, eps2=0.1, eps3=0.1,
                   diff_time_constant=diff_time_constant, diff_limit=diff_limit)


def check_inputs(eta, nu_r, dt):
    """(eta, nu_r) as tuples of 6 floats; ValueError naming what is not usable."""
    eta = tuple(float(v) for v in eta)
    nu_r = tuple(float(v) for v in nu_r)
    if len(eta) != 6 or len(nu_r) != 6:
        raise ValueError(f'eta and nu_r must have 6 elements, got {len(eta)}, {len(nu_r)}')
    if not all(map(math.isfinite, eta + nu_r)):
        raise ValueError('eta or nu_r has non-finite values')
    if not (math.isfinite(dt) and dt >= 0.0):
        raise ValueError(f'time step must be finite and >= 0, got {dt}')
    if abs(math.cos(eta[4])) < 1e-3:
        raise ValueError(f'pitch angle {eta[4]} rad is at +-90 deg: the yaw law (11) is singular')
    return eta, nu_r


def surge_law(g, f, u_r, ref, d_u_hat):
    """(X_tau demand N, u_re, sig(u_re)) of (10), with the feedforward u_rd_dot.
    g: BASMCGains, f: DecoupledTerms at nu_r."""
    u_re = u_r - ref.u_rd
    s = switching(u_re, g.k7, g.layer_u)
    return (ref.u_rd_dot - f.F_u * u_r - d_u_hat - g.k6 * u_re - g.eps1 * s) / f.F_X, u_re, s


def yaw_virtual_control(g, theta, q, r, ref, psi_ed_dd, q_F_dot, r_F_dot):
    """(r_d, r_d_dot, psi_tilde) of (11): r_d = c h with c = cos(theta)/cos(theta_F),
    differentiated along (6) (theta' = q, theta_F' = q_F, psi_e' from (6) with r);
    psi_ed_dd, q_F_dot, r_F_dot are the differentiator's estimates."""
    ct, st = math.cos(theta), math.sin(theta)
    ctF, stF, ttF = math.cos(ref.theta_F), math.sin(ref.theta_F), math.tan(ref.theta_F)
    c = ct / ctF
    psi_t = ref.psi_e - ref.psi_ed
    h = ref.psi_ed_dot + ref.q_F * ttF * ref.psi_e + ref.r_F - g.k8 * psi_t
    psi_e_dot = -ref.q_F * ref.psi_e * ttF + r / c - ref.r_F
    c_dot = (-st * q * ctF + ct * stF * ref.q_F) / (ctF * ctF)
    h_dot = (psi_ed_dd + q_F_dot * ttF * ref.psi_e
             + ref.q_F * ref.q_F * ref.psi_e / (ctF * ctF)
             + ref.q_F * ttF * psi_e_dot + r_F_dot - g.k8 * (psi_e_dot - ref.psi_ed_dot))
    return c * h, c_dot * h + c * h_dot, psi_t


def yaw_law(g, f, theta, r, ref, r_d, r_d_dot, psi_tilde, d_r_hat):
    """(N_tau demand N m, r_e, sig(r_e)) of (11)."""
    r_e = r - r_d
    s = switching(r_e, g.k7, g.layer_r)
    coupling = (math.cos(ref.theta_F) / math.cos(theta)) * psi_tilde
    return (r_d_dot - f.F_r * r - coupling - d_r_hat - g.k10 * r_e - g.eps2 * s) / f.F_N, r_e, s


def pitch_virtual_control(g, q, ref, theta_ed_dd, q_F_dot):
    """(q_d, q_d_dot, theta_tilde) of (12), q_d differentiated along (6): theta_e' = q - q_F."""
    theta_t = ref.theta_e - ref.theta_ed
    q_d = ref.theta_ed_dot + ref.q_F - g.k11 * theta_t
    q_d_dot = theta_ed_dd + q_F_dot - g.k11 * ((q - ref.q_F) - ref.theta_ed_dot)
    return q_d, q_d_dot, theta_t


def pitch_law(g, f, q, M_hs, q_d, q_d_dot, theta_tilde, d_q_hat):
    """(M_tau demand N m, q_e, sig(q_e)) of (12); M_hs the restoring moment M_HS, N m."""
    q_e = q - q_d
    s = switching(q_e, g.k7, g.layer_q)
    return (q_d_dot - f.F_q * q - f.F_M * M_hs - theta_tilde - d_q_hat - g.k13 * q_e
            - g.eps3 * s) / f.F_M, q_e, s


class BASMC:
    """The BASMC autopilot: `step(reference, eta, nu_r, dt) -> Command`.

    gains: BASMCGains; vehicle: the NOMINAL VehicleParams (the F-terms of (3));
    mapping: an auv_controller.actuators.ActuatorMapping.
    State: d_u_hat, d_r_hat, d_q_hat and the differentiator, advanced by explicit Euler
    (protocol order: advance by dt with the rates of the previous instant, then compute).
    """

    INTERNAL_FIELDS = INTERNAL_FIELDS

    def __init__(self, gains, vehicle, mapping):
        self.gains = gains
        self.vehicle = vehicle
        self.mapping = mapping
        self.d_hat = (0.0, 0.0, 0.0)     # d_u_hat, d_r_hat, d_q_hat
        self._d_hat_rate = (0.0, 0.0, 0.0)
        self._started = False
        self.differentiator = SmoothedDifferentiator(4, gains.diff_time_constant,
                                                     gains.diff_limit,
                                                     gains.reference_time_constant)

    def retune(self, gains, mapping):
        """New gains and actuator mapping from the next step on; the estimates and the
        differentiator's state are kept (a parameter change at run time)."""
        self.gains = gains
        self.mapping = mapping
        self.differentiator.retune(gains.diff_time_constant, gains.diff_limit,
                                   gains.reference_time_constant)

    def step(self, reference, eta, nu_r, dt):
        """The command of this instant, dt seconds after the previous one (0 on the first).

        reference: auv_common.reference.Reference; eta = [x y z phi theta psi] (NED,
        rad); nu_r = [u_r v_r w_r p q r] relative to the water (m/s, rad/s).
        """
        g = self.gains
        eta, nu_r = check_inputs(eta, nu_r, dt)
        ref = reference
        # 1. Advance the states with the rates of the previous instant.
        if self._started:
            self.d_hat = tuple(d + dt * rate for d, rate in zip(self.d_hat, self._d_hat_rate))
        self._started = True
        theta_ed_dd, psi_ed_dd, q_F_dot, r_F_dot = self.differentiator.step(
            [ref.theta_ed_dot, ref.psi_ed_dot, ref.q_F, ref.r_F], dt)
        d_u_hat, d_r_hat, d_q_hat = self.d_hat

        # 2. Outputs of this instant.
        u_r, q, r = nu_r[0], nu_r[4], nu_r[5]
        theta = eta[4]
        f = decoupled_terms(self.vehicle, nu_r)

        X_dem, u_re, sig_u = surge_law(g, f, u_r, ref, d_u_hat)
        r_d, r_d_dot, psi_t = yaw_virtual_control(g, theta, q, r, ref, psi_ed_dd, q_F_dot,
                                                  r_F_dot)
        N_dem, r_e, sig_r = yaw_law(g, f, theta, r, ref, r_d, r_d_dot, psi_t, d_r_hat)
        q_d, q_d_dot, theta_t = pitch_virtual_control(g, q, ref, theta_ed_dd, q_F_dot)
        M_dem, q_e, sig_q = pitch_law(g, f, q, restoring_pitch_moment(self.vehicle, theta),
                                      q_d, q_d_dot, theta_t, d_q_hat)

        act = self.mapping.map(X_dem, M_dem, N_dem, u_r)

        # 3. Rates for the next instant, with conditional integration. Each estimate
        # enters its force with a negative sign (F_X, F_M, F_N > 0), so a rate of sign
        # opposite to the saturation flag would push the force further into the limit.
        rate = (g.k5 * u_re, g.k9 * r_e, g.k12 * q_e)
        freeze = tuple(sat * d < 0.0 for sat, d in zip((act.sat_X, act.sat_N, act.sat_M), rate))
        self._d_hat_rate = tuple(0.0 if f else d for f, d in zip(freeze, rate))

        internals = dict(zip(INTERNAL_FIELDS, map(float, (
            u_re, theta_t, psi_t, r_d, r_d_dot, r_e, q_d, q_d_dot, q_e,
            d_u_hat, d_r_hat, d_q_hat, sig_u, sig_r, sig_q,
            theta_ed_dd, psi_ed_dd, q_F_dot, r_F_dot, X_dem, M_dem, N_dem,
            act.sat_X, act.sat_M, act.sat_N,
            freeze[0], freeze[1], freeze[2]))))
        return Command(X_tau=act.X, M_tau=act.M, N_tau=act.N, prop_speed=act.prop_speed,
                       stern_plane=act.stern_plane, rudder=act.rudder,
                       internals=internals)
