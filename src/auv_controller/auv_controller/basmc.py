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

One instant's maths is `basmc_step`, floats and plain tuples in and out (a pure kernel:
auv_controller.kernel_law), which the class BASMC calls.
"""

import math
from dataclasses import dataclass

from auv_common.decoupled_model import decoupled_terms_of, restoring_moment_of
from auv_common.schema import POSITIVE, build, check_fields, param
from auv_controller.actuators import map_demand
from auv_controller.conditioning import smoothing_step, switching
from auv_controller.differentiator import check_time_step, dirty_derivative
from auv_controller.kernel_law import KernelLaw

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


def surge_law(k6, k7, eps1, layer_u, F_u, F_X, u_r, u_rd, u_rd_dot, d_u_hat):
    """(X_tau demand N, u_re, sig(u_re)) of (10), with the feedforward u_rd_dot; F_u, F_X
    the F-terms of (3) at nu_r."""
    u_re = u_r - u_rd
    s = switching(u_re, k7, layer_u)
    return (u_rd_dot - F_u * u_r - d_u_hat - k6 * u_re - eps1 * s) / F_X, u_re, s


def yaw_virtual_control(k8, theta, q, r, theta_F, psi_e, psi_ed, psi_ed_dot, q_F, r_F,
                        psi_ed_dd, q_F_dot, r_F_dot):
    """(r_d, r_d_dot, psi_tilde) of (11): r_d = c h with c = cos(theta)/cos(theta_F),
    differentiated along (6) (theta' = q, theta_F' = q_F, psi_e' from (6) with r);
    psi_ed_dd, q_F_dot, r_F_dot are the differentiator's estimates."""
    ct, st = math.cos(theta), math.sin(theta)
    ctF, stF, ttF = math.cos(theta_F), math.sin(theta_F), math.tan(theta_F)
    c = ct / ctF
    psi_t = psi_e - psi_ed
    h = psi_ed_dot + q_F * ttF * psi_e + r_F - k8 * psi_t
    psi_e_dot = -q_F * psi_e * ttF + r / c - r_F
    c_dot = (-st * q * ctF + ct * stF * q_F) / (ctF * ctF)
    h_dot = (psi_ed_dd + q_F_dot * ttF * psi_e
             + q_F * q_F * psi_e / (ctF * ctF)
             + q_F * ttF * psi_e_dot + r_F_dot - k8 * (psi_e_dot - psi_ed_dot))
    return c * h, c_dot * h + c * h_dot, psi_t


def yaw_law(k7, k10, eps2, layer_r, F_r, F_N, theta, r, theta_F, r_d, r_d_dot, psi_tilde,
            d_r_hat):
    """(N_tau demand N m, r_e, sig(r_e)) of (11)."""
    r_e = r - r_d
    s = switching(r_e, k7, layer_r)
    coupling = (math.cos(theta_F) / math.cos(theta)) * psi_tilde
    return (r_d_dot - F_r * r - coupling - d_r_hat - k10 * r_e - eps2 * s) / F_N, r_e, s


def pitch_virtual_control(k11, q, theta_e, theta_ed, theta_ed_dot, q_F, theta_ed_dd,
                          q_F_dot):
    """(q_d, q_d_dot, theta_tilde) of (12), q_d differentiated along (6): theta_e' = q - q_F."""
    theta_t = theta_e - theta_ed
    q_d = theta_ed_dot + q_F - k11 * theta_t
    q_d_dot = theta_ed_dd + q_F_dot - k11 * ((q - q_F) - theta_ed_dot)
    return q_d, q_d_dot, theta_t


def pitch_law(k7, k13, eps3, layer_q, F_q, F_M, q, M_hs, q_d, q_d_dot, theta_tilde,
              d_q_hat):
    """(M_tau demand N m, q_e, sig(q_e)) of (12); M_hs the restoring moment M_HS, N m."""
    q_e = q - q_d
    s = switching(q_e, k7, layer_q)
    return (q_d_dot - F_q * q - F_M * M_hs - theta_tilde - d_q_hat - k13 * q_e
            - eps3 * s) / F_M, q_e, s


# --- The kernel: one instant of the BASMC, floats and plain tuples in and out ---
def kernel_gains(gains):
    """The BASMCGains as the plain tuple basmc_step takes, in the order of the fields."""
    g = gains
    return (g.k5, g.k6, g.k7, g.k8, g.k9, g.k10, g.k11, g.k12, g.k13, g.eps1, g.eps2, g.eps3,
            g.diff_time_constant, g.diff_limit, g.layer_u, g.layer_r, g.layer_q,
            g.reference_time_constant)


def initial_state():
    """The state of basmc_step before the first instant: (started, (d_u_hat, d_r_hat,
    d_q_hat), their rates, the reference differentiator's state (reference_derivatives))."""
    zeros = (0.0, 0.0, 0.0, 0.0)
    return False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (False, zeros, zeros, zeros)


def reference_derivatives(diff, x, dt, time_constant, limit, smoothing, started):
    """The derivative estimates of the 4 reference signals x = (theta_ed_dot, psi_ed_dot,
    q_F, r_F) at this instant (the dirty derivative of auv_controller.differentiator
    behind the low-pass conditioning.smoothing_step when smoothing > 0, one channel at a
    time), and the differentiator's new state diff = (smoothed started, smoothed x, x_f,
    rates). Returns (diff, (theta_ed_ddot, psi_ed_ddot, q_F_dot, r_F_dot))."""
    smoothed_started, smoothed, x_f, rate = diff
    if smoothing > 0.0:
        x = (smoothing_step(smoothed[0], x[0], dt, smoothing, smoothed_started),
             smoothing_step(smoothed[1], x[1], dt, smoothing, smoothed_started),
             smoothing_step(smoothed[2], x[2], dt, smoothing, smoothed_started),
             smoothing_step(smoothed[3], x[3], dt, smoothing, smoothed_started))
        smoothed, smoothed_started = x, True
    f0, r0, d0 = dirty_derivative(x_f[0], rate[0], x[0], dt, time_constant, limit, started)
    f1, r1, d1 = dirty_derivative(x_f[1], rate[1], x[1], dt, time_constant, limit, started)
    f2, r2, d2 = dirty_derivative(x_f[2], rate[2], x[2], dt, time_constant, limit, started)
    f3, r3, d3 = dirty_derivative(x_f[3], rate[3], x[3], dt, time_constant, limit, started)
    return ((smoothed_started, smoothed, (f0, f1, f2, f3), (r0, r1, r2, r3)),
            (d0, d1, d2, d3))


def frozen_rate(sat, rate):
    """Conditional integration: 0 where the rate (of an estimate entering its force with
    a negative sign) has the sign opposite to the saturation flag, else the rate; and
    1.0 / 0.0 for frozen or not. Returns (rate, frozen)."""
    if sat * rate < 0.0:
        return 0.0, 1.0
    return rate, 0.0


def basmc_step(state, ref, eta, nu_r, dt, gains, model, mapping):
    """One instant of the BASMC (10)-(12), dt s after the previous one (0 on the first):
    the estimates advanced with the previous instant's rates (protocol order), then the
    laws, the actuators and the rates for the next instant. Floats and plain tuples in and
    out (a compiled loop can run this source): state (initial_state()), ref (the 16 values
    of an auv_common.reference.Reference), eta, nu_r (6 floats each), gains
    (kernel_gains), model (auv_common.decoupled_model.model_coefficients), mapping
    (ActuatorMapping.constants). Returns (state, (X_tau, M_tau, N_tau, prop_speed,
    stern_plane, rudder), the internals in INTERNAL_FIELDS order)."""
    (k5, k6, k7, k8, k9, k10, k11, k12, k13, eps1, eps2, eps3, diff_T, diff_limit, layer_u,
     layer_r, layer_q, reference_T) = gains
    (u_rd, theta_ed, psi_ed, _theta_d, _psi_d, theta_e, psi_e, theta_F, _psi_F, q_F, r_F,
     u_rd_dot, theta_ed_dot, psi_ed_dot, _theta_d_dot, _psi_d_dot) = ref
    started, d_hat, d_rate, diff = state
    # 1. Advance the states with the rates of the previous instant.
    if started:
        d_hat = (d_hat[0] + dt * d_rate[0], d_hat[1] + dt * d_rate[1],
                 d_hat[2] + dt * d_rate[2])
    diff, (theta_ed_dd, psi_ed_dd, q_F_dot, r_F_dot) = reference_derivatives(
        diff, (theta_ed_dot, psi_ed_dot, q_F, r_F), dt, diff_T, diff_limit, reference_T,
        started)
    d_u_hat, d_r_hat, d_q_hat = d_hat

    # 2. Outputs of this instant.
    u_r, q, r, theta = nu_r[0], nu_r[4], nu_r[5], eta[4]
    F_u, F_X, _F_v, _F_w, _F_p, F_q, F_M, F_r, F_N = decoupled_terms_of(
        model, nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5])
    X_dem, u_re, sig_u = surge_law(k6, k7, eps1, layer_u, F_u, F_X, u_r, u_rd, u_rd_dot,
                                   d_u_hat)
    r_d, r_d_dot, psi_t = yaw_virtual_control(k8, theta, q, r, theta_F, psi_e, psi_ed,
                                              psi_ed_dot, q_F, r_F, psi_ed_dd, q_F_dot,
                                              r_F_dot)
    N_dem, r_e, sig_r = yaw_law(k7, k10, eps2, layer_r, F_r, F_N, theta, r, theta_F, r_d,
                                r_d_dot, psi_t, d_r_hat)
    q_d, q_d_dot, theta_t = pitch_virtual_control(k11, q, theta_e, theta_ed, theta_ed_dot,
                                                  q_F, theta_ed_dd, q_F_dot)
    M_dem, q_e, sig_q = pitch_law(k7, k13, eps3, layer_q, F_q, F_M, q,
                                  restoring_moment_of(model, theta), q_d, q_d_dot, theta_t,
                                  d_q_hat)
    prop, stern, rudder, X, M, N, sat_X, sat_M, sat_N = map_demand(X_dem, M_dem, N_dem, u_r,
                                                                   mapping)

    # 3. Rates for the next instant, with conditional integration. Each estimate
    # enters its force with a negative sign (F_X, F_M, F_N > 0), so a rate of sign
    # opposite to the saturation flag would push the force further into the limit.
    rate_u, freeze_u = frozen_rate(sat_X, k5 * u_re)
    rate_r, freeze_r = frozen_rate(sat_N, k9 * r_e)
    rate_q, freeze_q = frozen_rate(sat_M, k12 * q_e)
    internals = (u_re, theta_t, psi_t, r_d, r_d_dot, r_e, q_d, q_d_dot, q_e,
                 d_u_hat, d_r_hat, d_q_hat, sig_u, sig_r, sig_q,
                 theta_ed_dd, psi_ed_dd, q_F_dot, r_F_dot, X_dem, M_dem, N_dem,
                 float(sat_X), float(sat_M), float(sat_N), freeze_u, freeze_r, freeze_q)
    return ((True, d_hat, (rate_u, rate_r, rate_q), diff), (X, M, N, prop, stern, rudder),
            internals)


class BASMC(KernelLaw):
    """The BASMC autopilot: `step(reference, eta, nu_r, dt) -> Command`, the maths in
    basmc_step.

    gains: BASMCGains; vehicle: the NOMINAL VehicleParams (the F-terms of (3));
    mapping: an auv_controller.actuators.ActuatorMapping.
    State (basmc_step's): d_u_hat, d_r_hat, d_q_hat and the differentiator, advanced by
    explicit Euler (protocol order: advance by dt with the rates of the previous instant,
    then compute); retune keeps it.
    """

    LAW = 'basmc'
    INTERNAL_FIELDS = INTERNAL_FIELDS
    KERNEL = staticmethod(basmc_step)
    KERNEL_GAINS = staticmethod(kernel_gains)
    INITIAL_STATE = staticmethod(initial_state)

    @property
    def d_hat(self):
        """(d_u_hat, d_r_hat, d_q_hat): the adaptive estimates."""
        return self.state[1]

    def check(self, dt):
        """The reference differentiator's limit on dt."""
        check_time_step(dt, self.gains.diff_time_constant)
