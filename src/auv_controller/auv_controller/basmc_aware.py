"""The actuator-aware BASMC (`law: basmc_aware`): the backstepping adaptive sliding-mode
autopilot of docs/method.md (9)-(12) made command-filtered (Farrell, Polycarpou, Sharma, Dong,
"Command filtered backstepping", IEEE TAC 54(6):1391-1395, 2009), so that it asks of the
propeller and the fins only what they can deliver. Design and argument: docs/autopilot.md.

1. Reference shaping. u_rd and the paper's virtual controls r_d (11), q_d (12) (here
   r_d0, q_d0) pass through second-order command filters (auv_controller.command_filter)
   whose rate limits are a share `authority` of the acceleration the actuators give at
   the present speed by the nominal model (F_N N_max(u_r), F_M M_max(u_r),
   F_u u_r + F_X X_min/max) and whose magnitude limits are the rates of a turn of radius
   `turn_radius` (|r_c|, |q_c| <= u / turn_radius). They give u_c, r_c, q_c and their
   exact derivatives (no differentiator): a step of r_F or q_F at a segment switch
   becomes a ramp the fins can follow. theta_d is kept within +-`pitch_max`.
2. Rate- and magnitude-limited commands (actuators.map_demand_rate_limited): the plant's
   limiters never act, and the law knows the force it achieves (X, M, N).
3. Anti-windup on the achieved command: compensating signals (Farrell 2009)
       xi_u'     = -k6 xi_u + (a_X - a_u)
       xi_psi'   = -k8 xi_psi + g1 (r_c - r_d0) + g1 xi_r,     g1 = cos(theta_F)/cos(theta)
       xi_r'     = -k10 xi_r + (a_N - a_r)
       xi_theta' = -k11 xi_theta + (q_c - q_d0) + xi_q
       xi_q'     = -k13 xi_q + (a_M - a_q)
   (a_u, a_r, a_q the accelerations the laws ask for, a_X, a_N, a_M those the achieved
   forces give) take out of the errors what the filters and the limits cause. The
   compensated errors z = error - xi drive the adaptation, the sliding terms and the
   backstepping cross terms: nothing winds up while an actuator is at a limit.
4. Boundary layers matched to the control period and the gain uncertainty: the sliding
   term is eps sat(z / phi) with phi = eps / (K - k), K = loop_gain_margin /
   (input_gain_max * control_period): for a plant whose thrust or fin lift is up to
   input_gain_max times the model's, the discrete loop gain stays <= loop_gain_margin < 1
   (no step-to-step sign alternation: no chattering limit cycle).
5. The model's damping is fed forward at the shaped reference, F(x_c) x_c, instead of
   being cancelled at the measured state: the vehicle's own monotone damping acts on the
   errors, and a plant whose fins are stronger than the model's gets no positive
   feedback from an over-cancelled damping.
6. Estimated effectiveness b_hat in [input_gain_min, 1] of thrust, rudder and stern
   plane (the demand is a / (b_hat F)): rho = 1 / b_hat adapts as
   rho' = -gamma z a_ach - sigma (rho - 1) (a_ach the achieved acceleration; leakage
   sigma towards the model's effectiveness), projected. It only ever raises the loop
   gain, for a plant weaker than the model; item 4 covers the stronger ones.

The laws (errors u_re = u_r - u_c, r_e = r - r_c, q_e = q - q_c; psi_tilde, theta_tilde
as in (9), theta_ed shaped; lambda_psi, lambda_theta the cross-term weights):
    a_u = u_c' - F_u(u_c) u_c - d_u_hat - k6 u_re - eps1 sat(z_u / phi_u)
    a_r = r_c' - F_r(r_c) r_c - lambda_psi g1 z_psi - d_r_hat - k10 r_e
          - eps2 sat(z_r / phi_r)
    a_q = q_c' - F_q(q_c) q_c - F_M M_HS - lambda_theta z_theta - d_q_hat - k13 q_e
          - eps3 sat(z_q / phi_q)
    X0 = a_u / (b_u F_X),  N0 = a_r / (b_r F_N),  M0 = a_q / (b_q F_M),
    d_hat' = (k5 z_u, k9 z_r, k12 z_q)
With V = 1/2 (z_u^2 + lambda_psi z_psi^2 + z_r^2 + lambda_theta z_theta^2 + z_q^2)
+ sum d_tilde^2 / (2 k) + sum b rho_tilde^2 / (2 gamma) (each channel on its own), the
nominal part of V' is
-k6 z_u^2 - lambda_psi k8 z_psi^2 - k10 z_r^2 - lambda_theta k11 z_theta^2 - k13 z_q^2
- sum eps z sat(z / phi) <= 0 for constant d, whatever the limits do; the damping fed
forward adds z (D(x) - D(x_c)) <= 0 while no limit acts (docs/autopilot.md).

One instant's maths is `aware_step` (its stages advance, shaped_references,
accelerations, next_rates), floats and plain tuples in and out (a pure kernel:
auv_controller.kernel_law), which the class AwareBASMC calls.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

from auv_common.decoupled_model import decoupled_terms_of, restoring_moment_of
from auv_common.schema import POSITIVE, build, check_fields, param
from auv_controller.actuators import fin_speed_of, map_demand_rate_limited, moment_range, \
    thrust_range
from auv_controller.basmc import pitch_virtual_control, yaw_virtual_control
from auv_controller.command_filter import clip, command_filter_step
from auv_controller.kernel_law import KernelLaw

INTERNAL_FIELDS = (
    'u_c', 'u_c_dot',          # shaped surge reference and its rate, m/s, m/s^2
    'u_re',                    # u_r - u_c, m/s
    'theta_ed_shaped',         # theta_ed^B kept within the pitch limit, rad
    'theta_tilde', 'psi_tilde',  # theta_e - theta_ed (shaped), psi_e - psi_ed, rad
    'r_d_raw', 'q_d_raw',      # the paper's virtual controls r_d (11), q_d (12), rad/s
    'r_d', 'r_d_dot',          # the filtered yaw-rate command r_c and its rate
    'q_d', 'q_d_dot',          # the filtered pitch-rate command q_c and its rate
    'r_e', 'q_e',              # r - r_c, q - q_c, rad/s
    'xi_u', 'xi_psi', 'xi_r', 'xi_theta', 'xi_q',   # compensating signals
    'z_u', 'z_psi', 'z_r', 'z_theta', 'z_q',        # compensated errors
    'd_u_hat', 'd_r_hat', 'd_q_hat',                # adaptive estimates
    'b_u_hat', 'b_r_hat', 'b_q_hat',  # estimated effectiveness of thrust, rudder, stern plane
    'X_tau_demand', 'M_tau_demand', 'N_tau_demand',  # X0, M0, N0
    'sat_X', 'sat_M', 'sat_N',  # +1 / -1: demand above / below what the actuator achieves
)


def sat(x):
    """The saturation function of the boundary layer: x clipped to [-1, 1]."""
    return clip(x, -1.0, 1.0)


_SHARE = {'low': 0.0, 'low_open': True, 'high': 1.0, 'high_open': True}  # (0, 1)

@dataclass(frozen=True)
class AwareGains:
    """Gains of the actuator-aware BASMC (docs/autopilot.md), SI units.

    k5, k9, k12: adaptation gains of d_u_hat, d_r_hat, d_q_hat; k6, k10, k13: feedback
    gains of u_re, r_e, q_e (1/s); k8, k11: kinematic gains (1/s); yaw_coupling,
    pitch_coupling: weights lambda of the kinematic errors in V, the gains of the
    backstepping cross terms (1/s^2; the paper's law has 1); eps1 (m/s^2), eps2, eps3
    (rad/s^2): sliding gains; input_gain_min, input_gain_max: the range of the ratio of
    the plant's thrust and fin lift to the model's that the law is designed for (the
    effectiveness estimate covers [input_gain_min, 1], the boundary layers [1,
    input_gain_max]); input_gain_adaptation: gamma of rho = 1 / b_hat (s^3/rad^2 for the
    fins); input_gain_leakage: sigma of its leakage towards 1, 1/s; loop_gain_margin: the
    discrete loop gain allowed at input_gain_max (< 1); control_period: T, s (the
    graph's); filter_frequency: omega of the command filters, rad/s; authority: share
    (0, 1] of the actuators' acceleration the shaped references may use; turn_radius: m,
    the tightest turn (horizontal and vertical) they ask for; pitch_max: rad, the
    steepest pitch they ask for.

    Scaled with the control period (period_gain_share, period_filter_share, both in
    (0, 1)): the gains given are those of a fast loop; the law uses
    k6, k10, k13 <= period_gain_share * K (K = loop_gain, below) and
    filter_frequency <= period_filter_share / T, so that the same parameters run at
    2-20 Hz (`capped` lists what the period capped, for the node's log).
    """

    k5: float = param('aware BASMC: adaptation gain of d_u_hat', **POSITIVE)
    k6: float = param('aware BASMC: surge feedback gain', '1/s', **POSITIVE)
    k8: float = param('aware BASMC: yaw kinematic gain', '1/s', **POSITIVE)
    k9: float = param('aware BASMC: adaptation gain of d_r_hat', **POSITIVE)
    k10: float = param('aware BASMC: yaw-rate feedback gain', '1/s', **POSITIVE)
    k11: float = param('aware BASMC: pitch kinematic gain', '1/s', **POSITIVE)
    k12: float = param('aware BASMC: adaptation gain of d_q_hat', **POSITIVE)
    k13: float = param('aware BASMC: pitch-rate feedback gain', '1/s', **POSITIVE)
    yaw_coupling: float = param('aware BASMC: cross-term gain (weight of psi_tilde in V)',
                                '1/s^2', **POSITIVE)
    pitch_coupling: float = param('aware BASMC: cross-term gain (weight of theta_tilde in '
                                  'V)', '1/s^2', **POSITIVE)
    eps1: float = param('aware BASMC: surge sliding gain', 'm/s^2', low=0.0)
    eps2: float = param('aware BASMC: yaw sliding gain', 'rad/s^2', low=0.0)
    eps3: float = param('aware BASMC: pitch sliding gain', 'rad/s^2', low=0.0)
    input_gain_min: float = param('aware BASMC: smallest plant/model thrust or fin-lift '
                                  'ratio (lower bound of the effectiveness estimate; the '
                                  'nominal gain is 1)', low=0.0, low_open=True, high=1.0)
    input_gain_max: float = param('aware BASMC: largest plant/model thrust or fin-lift ratio '
                                  '(the boundary layers are designed for it; the nominal '
                                  'gain is 1)', low=1.0)
    input_gain_adaptation: float = param('aware BASMC: adaptation gain of 1 / effectiveness',
                                         **POSITIVE)
    input_gain_leakage: float = param('aware BASMC: leakage of 1 / effectiveness towards 1',
                                      '1/s', low=0.0)
    loop_gain_margin: float = param('aware BASMC: discrete loop gain allowed at that ratio',
                                    **_SHARE)
    control_period: float = param('control period of the graph', 's', key='control_period',
                                  **POSITIVE)
    filter_frequency: float = param('aware BASMC: natural frequency of the command filters',
                                    'rad/s', **POSITIVE)
    authority: float = param('aware BASMC: share of the actuator acceleration the shaped '
                             'references may use', low=0.0, low_open=True, high=1.0)
    turn_radius: float = param('aware BASMC: tightest turn the shaped rates ask for', 'm',
                               **POSITIVE)
    pitch_max: float = param('aware BASMC: steepest pitch the shaped reference asks for '
                             '(below pi/2)', 'rad', low=0.0, low_open=True,
                             high=0.5 * math.pi, high_open=True)
    period_gain_share: float = param('aware BASMC: k6, k10, k13 capped at this share of the '
                                     'loop gain the control period allows', **_SHARE)
    period_filter_share: float = param('aware BASMC: filter_frequency capped at this share '
                                       'of 1 / control_period', **_SHARE)

    def __post_init__(self):
        check_fields(self, 'basmc_aware.')
        capped = []
        for key, cap, unit in (
                ('k6', self.period_gain_share * self.loop_gain, '1/s'),
                ('k10', self.period_gain_share * self.loop_gain, '1/s'),
                ('k13', self.period_gain_share * self.loop_gain, '1/s'),
                ('filter_frequency', self.period_filter_share / self.control_period,
                 'rad/s')):
            if getattr(self, key) > cap:
                capped.append(f'{key} {getattr(self, key):g} -> {cap:.4g} {unit}')
                object.__setattr__(self, key, cap)
        object.__setattr__(self, 'capped', tuple(capped))
        if self.filter_frequency * self.control_period >= 1.0:
            raise ValueError(f'basmc_aware.filter_frequency = {self.filter_frequency} rad/s: '
                             f'the command filters need filter_frequency * control_period < 1 '
                             f'(control_period = {self.control_period} s)')
        K = self.loop_gain
        for key in ('k6', 'k10', 'k13'):
            if getattr(self, key) >= K:
                raise ValueError(
                    f'basmc_aware.{key} = {getattr(self, key)} 1/s must be below loop_gain_'
                    f'margin / (input_gain_max * control_period) = {K:.4g} 1/s (the loop '
                    f'gain the control period allows)')

    @classmethod
    def from_parameters(cls, params, source='autopilot'):
        """From the flat parameters basmc_aware.* and control_period (ConfigError naming a
        missing or bad key)."""
        return build(cls, 'basmc_aware.', params, source)

    @property
    def loop_gain(self):
        """K = loop_gain_margin / (input_gain_max * control_period), 1/s: the largest
        linear gain of each loop (feedback plus boundary layer)."""
        return self.loop_gain_margin / (self.input_gain_max * self.control_period)

    def boundary_layers(self):
        """(phi_u m/s, phi_r, phi_q rad/s) = eps / (K - k): the boundary layers that make
        the loop gain inside them K (0 where eps = 0: no sliding term)."""
        K = self.loop_gain
        return tuple(eps / (K - k) for eps, k in ((self.eps1, self.k6), (self.eps2, self.k10),
                                                   (self.eps3, self.k13)))


def sliding(eps, z, phi):
    """eps sat(z / phi): the boundary-layer sliding term (0 for eps = 0)."""
    return eps * sat(z / phi) if eps > 0.0 else 0.0


# --- The kernel: one instant of the aware BASMC, floats and plain tuples in and out ---
def kernel_gains(gains):
    """The AwareGains as the plain tuple aware_step takes (after the control period's
    caps): k5, k6, k8, k9, k10, k11, k12, k13, yaw_coupling, pitch_coupling, eps1, eps2,
    eps3, input_gain_min, input_gain_adaptation, input_gain_leakage, filter_frequency,
    authority, turn_radius, pitch_max and the boundary layers phi_u, phi_r, phi_q."""
    g = gains
    return (g.k5, g.k6, g.k8, g.k9, g.k10, g.k11, g.k12, g.k13, g.yaw_coupling,
            g.pitch_coupling, g.eps1, g.eps2, g.eps3, g.input_gain_min,
            g.input_gain_adaptation, g.input_gain_leakage, g.filter_frequency, g.authority,
            g.turn_radius, g.pitch_max) + g.boundary_layers()


FILTER_AT_REST = (0.0, 0.0, 0.0, 0.0)   # (x1, x2, x1', x2') of a command filter


def initial_state():
    """The state of aware_step before the first instant: (started, d_hat (3), xi (5),
    b_hat (3), the rates of the three (d_hat, xi, rho = 1 / b_hat), the three command
    filters (x1, x2, x1', x2') of surge, yaw rate and pitch rate, the previous command
    (prop_speed, stern_plane, rudder)). At the first instant the actuators are taken to be
    at rest and neutral (the plant's default start, plant.initial)."""
    return (False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0),
            ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
            (FILTER_AT_REST, FILTER_AT_REST, FILTER_AT_REST), (0.0, 0.0, 0.0))


def advance(d_hat, xi, b_hat, rates, dt, input_gain_min):
    """The estimates, compensating signals and effectiveness advanced by explicit Euler
    over dt with the previous instant's rates (rho = 1 / b_hat kept in [1, 1 /
    input_gain_min]). Returns (d_hat, xi, b_hat)."""
    d_rate, xi_rate, rho_rate = rates
    d_hat = (d_hat[0] + dt * d_rate[0], d_hat[1] + dt * d_rate[1], d_hat[2] + dt * d_rate[2])
    xi = (xi[0] + dt * xi_rate[0], xi[1] + dt * xi_rate[1], xi[2] + dt * xi_rate[2],
          xi[3] + dt * xi_rate[3], xi[4] + dt * xi_rate[4])
    top = 1.0 / input_gain_min
    b_hat = (1.0 / clip(1.0 / b_hat[0] + dt * rho_rate[0], 1.0, top),
             1.0 / clip(1.0 / b_hat[1] + dt * rho_rate[1], 1.0, top),
             1.0 / clip(1.0 / b_hat[2] + dt * rho_rate[2], 1.0, top))
    return d_hat, xi, b_hat


def shaped_limits_of(F_u, F_X, F_M, F_N, u_r, authority, turn_radius, model, mapping):
    """((lower, upper), (rate_lower, rate_upper)) of the surge, yaw-rate and pitch-rate
    command filters at relative surge speed u_r, from the nominal model's F-terms."""
    x_min, x_max = thrust_range(mapping)
    drag = F_u * u_r                                     # m/s^2, <= 0 going forward
    u_max = math.sqrt(x_max / abs(model[1]))             # speed at full thrust (X_uu), m/s
    surge_rate = (min(authority * (drag + F_X * x_min), 0.0),
                  max(authority * (drag + F_X * x_max), 0.0))
    M_max, N_max = moment_range(u_r, mapping)
    rate_max = fin_speed_of(u_r, mapping) / turn_radius
    return (((0.0, u_max), surge_rate),
            ((-rate_max, rate_max), (-authority * F_N * N_max, authority * F_N * N_max)),
            ((-rate_max, rate_max), (-authority * F_M * M_max, authority * F_M * M_max)))


def filter_step(state, x0, dt, limits, frequency, start, started):
    """A command filter (damping 1) of the shaped references at this instant: (x_c, x_c',
    the filter's new state (x1, x2, x1', x2'))."""
    (lower, upper), (rate_lower, rate_upper) = limits
    x1, x2, rate1, rate2 = command_filter_step((state[0], state[1]), (state[2], state[3]),
                                               started, x0, dt, lower, upper, rate_lower,
                                               rate_upper, frequency, 1.0, start)
    return x1, x2, (x1, x2, rate1, rate2)


def shaped_references(ref, theta, u_r, q, r, f, dt, filters, started, gains, model,
                      mapping):
    """Item 1: the shaped pitch error, the paper's virtual controls r_d0, q_d0 and the
    filtered commands u_c, r_c, q_c with their rates. Returns (theta_ed (shaped), psi_t,
    theta_t, r_d0, q_d0, (u_c, u_c_dot, r_c, r_c_dot, q_c, q_c_dot), filters)."""
    (_k5, _k6, k8, _k9, _k10, k11, _k12, _k13, _yc, _pc, _e1, _e2, _e3, _b_min, _gamma,
     _sigma, frequency, authority, turn_radius, pitch_max, _phi_u, _phi_r, _phi_q) = gains
    (u_rd, theta_ed, psi_ed, _theta_d, _psi_d, theta_e, psi_e, theta_F, _psi_F, q_F, r_F,
     _u_rd_dot, theta_ed_dot, psi_ed_dot, _theta_d_dot, _psi_d_dot) = ref
    F_u, F_X, _F_v, _F_w, _F_p, _F_q, F_M, _F_r, F_N = f
    theta_ed, theta_ed_dot = shaped_pitch_error(theta_ed, theta_ed_dot, theta_F, q_F,
                                                pitch_max)
    r_d0, _unused, psi_t = yaw_virtual_control(k8, theta, q, r, theta_F, psi_e, psi_ed,
                                               psi_ed_dot, q_F, r_F, 0.0, 0.0, 0.0)
    q_d0, _unused, theta_t = pitch_virtual_control(k11, q, theta_e, theta_ed, theta_ed_dot,
                                                   q_F, 0.0, 0.0)
    u_limits, r_limits, q_limits = shaped_limits_of(F_u, F_X, F_M, F_N, u_r, authority,
                                                    turn_radius, model, mapping)
    u_c, u_c_dot, filter_u = filter_step(filters[0], u_rd, dt, u_limits, frequency, u_r,
                                         started)
    r_c, r_c_dot, filter_r = filter_step(filters[1], r_d0, dt, r_limits, frequency, r,
                                         started)
    q_c, q_c_dot, filter_q = filter_step(filters[2], q_d0, dt, q_limits, frequency, q,
                                         started)
    return (theta_ed, psi_t, theta_t, r_d0, q_d0, (u_c, u_c_dot, r_c, r_c_dot, q_c, q_c_dot),
            (filter_u, filter_r, filter_q))


def accelerations(z, errors, commands, d_hat, g1, theta, nu_r, f, gains, model):
    """Item 3: the accelerations (a_u, a_r, a_q) the laws ask for, from the compensated
    errors z = (z_u, z_psi, z_r, z_theta, z_q), the errors (u_re, r_e, q_e) and the
    filtered commands. The damping of (3) is fed forward at the shaped reference, not
    cancelled at the measured state: the vehicle's own damping, monotone in u_r, q, r (at
    the measured u_r for q and r), acts on the errors."""
    (_k5, k6, _k8, _k9, k10, _k11, _k12, k13, yaw_coupling, pitch_coupling, eps1, eps2,
     eps3, _b_min, _gamma, _sigma, _freq, _authority, _radius, _pitch_max, phi_u, phi_r,
     phi_q) = gains
    z_u, z_psi, z_r, z_theta, z_q = z
    u_re, r_e, q_e = errors
    u_c, u_c_dot, r_c, r_c_dot, q_c, q_c_dot = commands
    d_u_hat, d_r_hat, d_q_hat = d_hat
    F_u_c = decoupled_terms_of(model, u_c, 0.0, 0.0, 0.0, 0.0, 0.0)[0]
    fc = decoupled_terms_of(model, nu_r[0], nu_r[1], nu_r[2], nu_r[3], q_c, r_c)
    a_u = (u_c_dot - F_u_c * u_c - d_u_hat - k6 * u_re - sliding(eps1, z_u, phi_u))
    a_r = (r_c_dot - fc[7] * r_c - yaw_coupling * g1 * z_psi - d_r_hat - k10 * r_e
           - sliding(eps2, z_r, phi_r))
    a_q = (q_c_dot - fc[5] * q_c - f[6] * restoring_moment_of(model, theta)
           - pitch_coupling * z_theta - d_q_hat - k13 * q_e
           - sliding(eps3, z_q, phi_q))
    return a_u, a_r, a_q


def next_rates(z, xi, achieved, asked, g1, raw, commands, b_hat, gains):
    """Item 3 and 6: the rates of d_hat, xi and rho = 1 / b_hat for the next instant from
    the compensated errors z, the achieved accelerations (g_u, g_r, g_q), the asked ones
    (a_u, a_r, a_q), the raw virtual controls (r_d0, q_d0) and the filtered commands."""
    (k5, k6, k8, k9, k10, k11, k12, k13, _yc, _pc, _e1, _e2, _e3, input_gain_min, gamma,
     leakage, _freq, _authority, _radius, _pitch_max, _phi_u, _phi_r, _phi_q) = gains
    z_u, _z_psi, z_r, _z_theta, z_q = z
    xi_u, xi_psi, xi_r, xi_theta, xi_q = xi
    g_u, g_r, g_q = achieved
    a_u, a_r, a_q = asked
    r_d0, q_d0 = raw
    _u_c, _u_c_dot, r_c, _r_c_dot, q_c, _q_c_dot = commands
    d_rate = (k5 * z_u, k9 * z_r, k12 * z_q)
    xi_rate = (-k6 * xi_u + (g_u - a_u),
               -k8 * xi_psi + g1 * (r_c - r_d0) + g1 * xi_r,
               -k10 * xi_r + (g_r - a_r),
               -k11 * xi_theta + (q_c - q_d0) + xi_q,
               -k13 * xi_q + (g_q - a_q))
    # rho = 1 / b_hat: rho' = -gamma z a (the achieved acceleration as regressor),
    # projected onto [1, 1 / input_gain_min].
    rho_rate = (effectiveness_rate(b_hat[0], gamma * z_u * g_u, leakage, input_gain_min),
                effectiveness_rate(b_hat[1], gamma * z_r * g_r, leakage, input_gain_min),
                effectiveness_rate(b_hat[2], gamma * z_q * g_q, leakage, input_gain_min))
    return d_rate, xi_rate, rho_rate


def aware_step(state, ref, eta, nu_r, dt, gains, model, mapping):
    """One instant of the actuator-aware BASMC, dt s after the previous one (0 on the
    first): the states advanced with the previous instant's rates (protocol order), the
    shaped references, the compensated errors and the laws, the demands through the
    estimated effectiveness, the rate-limited actuators and the next rates. Floats and
    plain tuples in and out (a compiled loop can run this source); the arguments and the
    result as for auv_controller.basmc.basmc_step, gains kernel_gains, state
    initial_state()."""
    started, d_hat, xi, b_hat, rates, filters, previous = state
    if started:
        d_hat, xi, b_hat = advance(d_hat, xi, b_hat, rates, dt, gains[13])
    u_r, q, r, theta = nu_r[0], nu_r[4], nu_r[5], eta[4]
    f = decoupled_terms_of(model, nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5])
    theta_ed, psi_t, theta_t, r_d0, q_d0, commands, filters = shaped_references(
        ref, theta, u_r, q, r, f, dt, filters, started, gains, model, mapping)
    u_c, u_c_dot, r_c, r_c_dot, q_c, q_c_dot = commands
    if not started:
        # Bumpless start: the compensating signals take the initial attitude errors,
        # so the compensated errors (and the cross terms) start at 0.
        xi = (0.0, psi_t, 0.0, theta_t, 0.0)
    g1 = math.cos(ref[7]) / math.cos(theta)               # cos(theta_F) / cos(theta)
    u_re, r_e, q_e = u_r - u_c, r - r_c, q - q_c
    z = (u_re - xi[0], psi_t - xi[1], r_e - xi[2], theta_t - xi[3], q_e - xi[4])
    a_u, a_r, a_q = accelerations(z, (u_re, r_e, q_e), commands, d_hat, g1, theta, nu_r, f,
                                  gains, model)
    # Item 4: the demands through the estimated actuator effectiveness, then the actuators.
    b_u, b_r, b_q = b_hat
    X0, N0, M0 = a_u / (b_u * f[1]), a_r / (b_r * f[8]), a_q / (b_q * f[6])
    prop, stern, rudder, X, M, N, sat_X, sat_M, sat_N = map_demand_rate_limited(
        X0, M0, N0, u_r, previous, dt, mapping)
    # The accelerations the achieved forces give by the estimated effectiveness.
    achieved = (b_u * f[1] * X, b_r * f[8] * N, b_q * f[6] * M)
    rates = next_rates(z, xi, achieved, (a_u, a_r, a_q), g1, (r_d0, q_d0), commands, b_hat,
                       gains)
    internals = (u_c, u_c_dot, u_re, theta_ed, theta_t, psi_t, r_d0, q_d0, r_c, r_c_dot,
                 q_c, q_c_dot, r_e, q_e) + xi + z + d_hat + b_hat + (
        X0, M0, N0, float(sat_X), float(sat_M), float(sat_N))
    return ((True, d_hat, xi, b_hat, rates, filters, (prop, stern, rudder)),
            (X, M, N, prop, stern, rudder), internals)


class FilterState(NamedTuple):
    """A command filter's state: x = (x1, x2) (None before the first step) and the rates
    of the next step."""

    x: tuple
    rate: tuple


class AwareBASMC(KernelLaw):
    """The actuator-aware BASMC: `step(reference, eta, nu_r, dt) -> Command`, the maths in
    aware_step.

    gains: AwareGains; vehicle: the NOMINAL VehicleParams (the F-terms of (3), the
    actuator limits); mapping: an ActuatorMapping. State (aware_step's, `state`): d_hat,
    xi, b_hat, the three command filters and the previous command, advanced by explicit
    Euler in the protocol order (the rates of the previous instant first); retune keeps
    it.
    """

    LAW = 'basmc_aware'
    INTERNAL_FIELDS = INTERNAL_FIELDS
    KERNEL = staticmethod(aware_step)
    KERNEL_GAINS = staticmethod(kernel_gains)
    INITIAL_STATE = staticmethod(initial_state)

    def _replace(self, index, value):
        self.state = self.state[:index] + (tuple(float(v) for v in value),) + \
            self.state[index + 1:]

    @property
    def d_hat(self):
        """(d_u_hat, d_r_hat, d_q_hat): the adaptive estimates (settable)."""
        return self.state[1]

    @d_hat.setter
    def d_hat(self, value):
        self._replace(1, value)

    @property
    def xi(self):
        """(xi_u, xi_psi, xi_r, xi_theta, xi_q): the compensating signals."""
        return self.state[2]

    @property
    def b_hat(self):
        """The estimated effectiveness of thrust, rudder and stern plane (settable)."""
        return self.state[3]

    @b_hat.setter
    def b_hat(self, value):
        self._replace(3, value)

    @property
    def filters(self):
        """The three command filters' FilterStates (surge, yaw rate, pitch rate)."""
        started = self.state[0]
        return tuple(FilterState((f[0], f[1]) if started else None, (f[2], f[3]))
                     for f in self.state[5])

    @property
    def previous(self):
        """The last command (prop_speed, stern_plane, rudder)."""
        return self.state[6]


def effectiveness_rate(b_hat, gamma_z_a, leakage, lower):
    """The rate of rho = 1 / b_hat: -gamma z a - leakage (rho - 1) (sigma-modification:
    without evidence the estimate returns to the model's effectiveness), held at 0 where
    it would take b_hat out of [lower, 1] (projection)."""
    rate = -gamma_z_a - leakage * (1.0 / b_hat - 1.0)
    if (b_hat >= 1.0 and rate < 0.0) or (b_hat <= lower and rate > 0.0):
        return 0.0
    return rate


def shaped_pitch_error(theta_ed, theta_ed_dot, theta_F, q_F, pitch_max):
    """(theta_ed^B, its rate) kept within -pitch_max - theta_F <= theta_ed <= pitch_max -
    theta_F (|theta_d| <= pitch_max); where it is held at a bound its rate is the bound's,
    -q_F."""
    lower, upper = -pitch_max - theta_F, pitch_max - theta_F
    if lower <= theta_ed <= upper:
        return theta_ed, theta_ed_dot
    return (upper if theta_ed > upper else lower), -q_F
