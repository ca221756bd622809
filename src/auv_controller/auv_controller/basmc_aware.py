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
2. Rate- and magnitude-limited commands (ActuatorMapping.map_rate_limited): the plant's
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
"""

import math
from dataclasses import dataclass

from auv_common.decoupled_model import decoupled_terms, restoring_pitch_moment
from auv_common.schema import POSITIVE, build, check_fields, param
from auv_controller.basmc import check_inputs, pitch_virtual_control, yaw_virtual_control
from auv_controller.command import Command
from auv_controller.command_filter import CommandFilter, clip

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


class AwareBASMC:
    """The actuator-aware BASMC: `step(reference, eta, nu_r, dt) -> Command`.

    gains: AwareGains; vehicle: the NOMINAL VehicleParams (the F-terms of (3), the
    actuator limits); mapping: an ActuatorMapping. State: d_hat, xi, b_hat, the three
    command filters and the previous command, advanced by explicit Euler in the protocol
    order (the rates of the previous instant first).
    """

    INTERNAL_FIELDS = INTERNAL_FIELDS

    def __init__(self, gains, vehicle, mapping):
        self.gains = gains
        self.vehicle = vehicle
        self.mapping = mapping
        self.d_hat = (0.0, 0.0, 0.0)              # d_u_hat, d_r_hat, d_q_hat
        self.xi = (0.0, 0.0, 0.0, 0.0, 0.0)       # xi_u, xi_psi, xi_r, xi_theta, xi_q
        self.b_hat = (1.0, 1.0, 1.0)              # thrust, rudder, stern-plane effectiveness
        self._rates = None                        # (d_hat, xi, rho rates) of the last step
        self.filters = tuple(CommandFilter(gains.filter_frequency) for _ in range(3))
        # The last command (prop, stern, rudder); at the first instant the actuators are
        # taken to be at rest and neutral (the plant's default start, plant.initial).
        self.previous = (0.0, 0.0, 0.0)

    def retune(self, gains, mapping):
        """New gains and actuator mapping from the next step on; estimates, compensating
        signals, filters and the last command are kept."""
        self.gains = gains
        self.mapping = mapping
        for f in self.filters:
            f.retune(gains.filter_frequency)

    def shaped_limits(self, f, u_r):
        """((lower, upper), (rate_lower, rate_upper)) of the surge, yaw-rate and
        pitch-rate command filters at relative surge speed u_r, from the nominal model."""
        g, m = self.gains, self.mapping
        x_min, x_max = m.thrust_limits()
        drag = f.F_u * u_r                                   # m/s^2, <= 0 going forward
        u_max = math.sqrt(x_max / abs(self.vehicle.X_uu))    # speed at full thrust, m/s
        surge_rate = (min(g.authority * (drag + f.F_X * x_min), 0.0),
                      max(g.authority * (drag + f.F_X * x_max), 0.0))
        M_max, N_max = m.moment_limits(u_r)
        rate_max = m.fin_speed(u_r) / g.turn_radius
        return (((0.0, u_max), surge_rate),
                ((-rate_max, rate_max), (-g.authority * f.F_N * N_max,
                                         g.authority * f.F_N * N_max)),
                ((-rate_max, rate_max), (-g.authority * f.F_M * M_max,
                                         g.authority * f.F_M * M_max)))

    def step(self, reference, eta, nu_r, dt):
        """The command of this instant, dt s after the previous one (0 on the first);
        the arguments as for BASMC.step."""
        g = self.gains
        eta, nu_r = check_inputs(eta, nu_r, dt)
        # 1. Advance the states with the rates of the previous instant.
        if self._rates is not None:
            d_rate, xi_rate, rho_rate = self._rates
            self.d_hat = tuple(d + dt * r for d, r in zip(self.d_hat, d_rate))
            self.xi = tuple(x + dt * r for x, r in zip(self.xi, xi_rate))
            self.b_hat = tuple(1.0 / clip(1.0 / b + dt * r, 1.0, 1.0 / g.input_gain_min)
                               for b, r in zip(self.b_hat, rho_rate))
        d_u_hat, d_r_hat, d_q_hat = self.d_hat
        xi_u, xi_psi, xi_r, xi_theta, xi_q = self.xi

        # 2. Shaped references.
        u_r, q, r = nu_r[0], nu_r[4], nu_r[5]
        theta = eta[4]
        f = decoupled_terms(self.vehicle, nu_r)
        ref = shaped_pitch_reference(reference, g.pitch_max)
        r_d0, _unused, psi_t = yaw_virtual_control(g, theta, q, r, ref, 0.0, 0.0, 0.0)
        q_d0, _unused, theta_t = pitch_virtual_control(g, q, ref, 0.0, 0.0)
        (u_lim, u_rate), (r_lim, r_rate), (q_lim, q_rate) = self.shaped_limits(f, u_r)
        u_c, u_c_dot = self.filters[0].step(ref.u_rd, dt, u_lim, u_rate, start=u_r)
        r_c, r_c_dot = self.filters[1].step(r_d0, dt, r_lim, r_rate, start=r)
        q_c, q_c_dot = self.filters[2].step(q_d0, dt, q_lim, q_rate, start=q)

        if self._rates is None:
            # Bumpless start: the compensating signals take the initial attitude errors,
            # so the compensated errors (and the cross terms) start at 0.
            self.xi = xi_u, xi_psi, xi_r, xi_theta, xi_q = (0.0, psi_t, 0.0, theta_t, 0.0)
        # 3. Compensated errors and the accelerations the laws ask for.
        g1 = math.cos(ref.theta_F) / math.cos(theta)
        u_re, r_e, q_e = u_r - u_c, r - r_c, q - q_c
        z_u, z_psi, z_r = u_re - xi_u, psi_t - xi_psi, r_e - xi_r
        z_theta, z_q = theta_t - xi_theta, q_e - xi_q
        phi_u, phi_r, phi_q = g.boundary_layers()
        # The damping of (3) is fed forward at the shaped reference, not cancelled at the
        # measured state: the vehicle's own damping, monotone in u_r, q, r (at the measured
        # u_r for q and r), acts on the errors.
        F_u_c = decoupled_terms(self.vehicle, (u_c, 0.0, 0.0, 0.0, 0.0, 0.0)).F_u
        fc = decoupled_terms(self.vehicle, (u_r, nu_r[1], nu_r[2], nu_r[3], q_c, r_c))
        a_u = (u_c_dot - F_u_c * u_c - d_u_hat - g.k6 * u_re - sliding(g.eps1, z_u, phi_u))
        a_r = (r_c_dot - fc.F_r * r_c - g.yaw_coupling * g1 * z_psi - d_r_hat - g.k10 * r_e
               - sliding(g.eps2, z_r, phi_r))
        a_q = (q_c_dot - fc.F_q * q_c - f.F_M * restoring_pitch_moment(self.vehicle, theta)
               - g.pitch_coupling * z_theta - d_q_hat - g.k13 * q_e
               - sliding(g.eps3, z_q, phi_q))
        # 4. Demands through the estimated actuator effectiveness, then the actuators.
        b_u, b_r, b_q = self.b_hat
        X0, N0, M0 = a_u / (b_u * f.F_X), a_r / (b_r * f.F_N), a_q / (b_q * f.F_M)
        act = self.mapping.map_rate_limited(X0, M0, N0, u_r, self.previous, dt)
        self.previous = (act.prop_speed, act.stern_plane, act.rudder)
        # The accelerations the achieved forces give by the estimated effectiveness.
        g_u, g_r, g_q = b_u * f.F_X * act.X, b_r * f.F_N * act.N, b_q * f.F_M * act.M

        # 5. Rates for the next instant.
        d_rate = (g.k5 * z_u, g.k9 * z_r, g.k12 * z_q)
        xi_rate = (-g.k6 * xi_u + (g_u - a_u),
                   -g.k8 * xi_psi + g1 * (r_c - r_d0) + g1 * xi_r,
                   -g.k10 * xi_r + (g_r - a_r),
                   -g.k11 * xi_theta + (q_c - q_d0) + xi_q,
                   -g.k13 * xi_q + (g_q - a_q))
        # rho = 1 / b_hat: rho' = -gamma z a (the achieved acceleration as regressor),
        # projected onto [1, 1 / input_gain_min].
        rho_rate = tuple(
            effectiveness_rate(b, g.input_gain_adaptation * z * a, g.input_gain_leakage,
                               g.input_gain_min)
            for b, z, a in ((b_u, z_u, g_u), (b_r, z_r, g_r), (b_q, z_q, g_q)))
        self._rates = (d_rate, xi_rate, rho_rate)

        internals = dict(zip(INTERNAL_FIELDS, map(float, (
            u_c, u_c_dot, u_re, ref.theta_ed, theta_t, psi_t, r_d0, q_d0, r_c, r_c_dot,
            q_c, q_c_dot, r_e, q_e, xi_u, xi_psi, xi_r, xi_theta, xi_q,
            z_u, z_psi, z_r, z_theta, z_q, d_u_hat, d_r_hat, d_q_hat, b_u, b_r, b_q,
            X0, M0, N0,
            act.sat_X, act.sat_M, act.sat_N))))
        return Command(X_tau=act.X, M_tau=act.M, N_tau=act.N, prop_speed=act.prop_speed,
                       stern_plane=act.stern_plane, rudder=act.rudder, internals=internals)


def effectiveness_rate(b_hat, gamma_z_a, leakage, lower):
    """The rate of rho = 1 / b_hat: -gamma z a - leakage (rho - 1) (sigma-modification:
    without evidence the estimate returns to the model's effectiveness), held at 0 where
    it would take b_hat out of [lower, 1] (projection)."""
    rate = -gamma_z_a - leakage * (1.0 / b_hat - 1.0)
    if (b_hat >= 1.0 and rate < 0.0) or (b_hat <= lower and rate > 0.0):
        return 0.0
    return rate


def shaped_pitch_reference(ref, pitch_max):
    """The reference with theta_ed^B kept within -pitch_max - theta_F <= theta_ed <=
    pitch_max - theta_F (|theta_d| <= pitch_max); where it is held at a bound its rate is
    the bound's, -q_F."""
    lower, upper = -pitch_max - ref.theta_F, pitch_max - ref.theta_F
    if lower <= ref.theta_ed <= upper:
        return ref
    bound = upper if ref.theta_ed > upper else lower
    return ref._replace(theta_ed=bound, theta_ed_dot=-ref.q_F)
