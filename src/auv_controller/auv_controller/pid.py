"""The PID baseline autopilot (method 2 of docs/method.md §6): three independent loops
on the same reference as the BASMC.

    surge:  X_tau = -(kp e_u + ki I_u + kd e_u'),       e_u = u_r - u_rd
    pitch:  M_tau = -(kp e_th + ki I_th + kd e_th'),    e_th = theta - theta_d,
            e_th' = q - theta_d_dot                      (theta' = q, as in (6))
    yaw:    N_tau = -(kp e_psi + ki I_psi + kd e_psi'), e_psi = wrap(psi - psi_d),
            e_psi' = r / cos(theta) - psi_d_dot
    I' = e (conditional), |I| <= i_max

The surge derivative uses the filtered differentiator on u_r (no acceleration is
measured) minus u_rd_dot. Anti-windup: conditional integration (an integrator holds while
its actuator saturates and its error would push further into the limit) and the clamp
|I| <= i_max. Gains: see docs/autopilot.md (pole placement on the decoupled model (3)
linearised at u_r = 1 m/s).
"""

import math
from dataclasses import dataclass, fields, replace

from auv_common.angles import wrap_to_pi
from auv_common.schema import build, check_fields, nested, param
from auv_controller.basmc import check_inputs
from auv_controller.command import Command
from auv_controller.differentiator import FilteredDifferentiator

INTERNAL_FIELDS = (
    'e_u', 'e_theta', 'e_psi',            # errors, m/s, rad, rad
    'e_u_dot', 'e_theta_dot', 'e_psi_dot',
    'I_u', 'I_theta', 'I_psi',            # integrators, m, rad s, rad s
    'X_tau_demand', 'M_tau_demand', 'N_tau_demand',
    'sat_X', 'sat_M', 'sat_N',
    'freeze_u', 'freeze_theta', 'freeze_psi',
)


@dataclass(frozen=True)
class PIDAxisGains:
    """One loop: kp (force per error), ki (per integrated error), kd (per error rate),
    i_max (bound of the integrator, error units times s)."""

    kp: float = param('PID: proportional gain (surge N/(m/s), pitch and yaw N m/rad)',
                      low=0.0)
    ki: float = param('PID: integral gain (surge N/m, pitch and yaw N m/(rad s))', low=0.0)
    kd: float = param('PID: derivative gain (surge N/(m/s^2), pitch and yaw N m/(rad/s))',
                      low=0.0)
    i_max: float = param('PID: integrator bound (surge m, pitch and yaw rad s)', low=0.0)
    name: str = 'pid'   # the axis's parameter prefix (pid.surge), for the messages

    def __post_init__(self):
        check_fields(self, f'{self.name}.')


@dataclass(frozen=True)
class PIDGains:
    """The three loops and the surge-rate differentiator: time constant (s) and the
    clip of its output (m/s^2)."""

    surge: PIDAxisGains = nested(PIDAxisGains)
    pitch: PIDAxisGains = nested(PIDAxisGains)
    yaw: PIDAxisGains = nested(PIDAxisGains)
    diff_time_constant: float = param('PID: time constant of the u_r differentiator', 's',
                                      low=0.0, low_open=True)
    diff_limit: float = param('PID: clip of the u_r differentiator output', 'm/s^2',
                              low=0.0, low_open=True)

    def __post_init__(self):
        check_fields(self, 'pid.')

    @classmethod
    def from_parameters(cls, params, source='autopilot'):
        """From the flat parameters pid.* (ConfigError naming a missing or bad key)."""
        gains = build(cls, 'pid.', params, source)
        axes = [f.name for f in fields(cls) if 'nested' in f.metadata]
        return replace(gains, **{axis: replace(getattr(gains, axis), name=f'pid.{axis}')
                                 for axis in axes})


class PIDAutopilot:
    """PID baseline: `step(reference, eta, nu_r, dt) -> Command` (Euler order of the
    protocol: integrators advance by dt with the previous instant's rates first).
    vehicle is only used by the mapping (limits); mapping: ActuatorMapping."""

    INTERNAL_FIELDS = INTERNAL_FIELDS

    def __init__(self, gains, vehicle, mapping):
        self.gains = gains
        self.vehicle = vehicle
        self.mapping = mapping
        self.integrators = (0.0, 0.0, 0.0)   # I_u, I_theta, I_psi
        self._rates = (0.0, 0.0, 0.0)
        self._started = False
        self.differentiator = FilteredDifferentiator(1, gains.diff_time_constant,
                                                     gains.diff_limit)
        self._i_max = (gains.surge.i_max, gains.pitch.i_max, gains.yaw.i_max)

    def retune(self, gains, mapping):
        """New gains and actuator mapping from the next step on; the integrators (clamped
        to the new bounds at the next step) and the differentiator's state are kept."""
        self.gains = gains
        self.mapping = mapping
        self.differentiator.retune(gains.diff_time_constant, gains.diff_limit)
        self._i_max = (gains.surge.i_max, gains.pitch.i_max, gains.yaw.i_max)

    def step(self, reference, eta, nu_r, dt):
        """The command of this instant (see BASMC.step for the arguments)."""
        eta, nu_r = check_inputs(eta, nu_r, dt)
        ref, gs = reference, self.gains
        if self._started:
            self.integrators = tuple(min(max(i + dt * rate, -i_max), i_max) for i, rate, i_max
                                     in zip(self.integrators, self._rates, self._i_max))
        self._started = True
        (u_r_dot,) = self.differentiator.step([nu_r[0]], dt)
        I_u, I_th, I_psi = self.integrators

        u_r, q, r = nu_r[0], nu_r[4], nu_r[5]
        theta, psi = eta[4], eta[5]
        e_u = u_r - ref.u_rd
        e_u_dot = u_r_dot - ref.u_rd_dot
        e_th = theta - ref.theta_d
        e_th_dot = q - ref.theta_d_dot
        e_psi = wrap_to_pi(psi - ref.psi_d)
        e_psi_dot = r / math.cos(theta) - ref.psi_d_dot

        def law(gain, e, integral, e_dot):
            return -(gain.kp * e + gain.ki * integral + gain.kd * e_dot)

        X_dem = law(gs.surge, e_u, I_u, e_u_dot)
        M_dem = law(gs.pitch, e_th, I_th, e_th_dot)
        N_dem = law(gs.yaw, e_psi, I_psi, e_psi_dot)
        act = self.mapping.map(X_dem, M_dem, N_dem, u_r)

        # Each integrator enters its force with a negative sign: integrating an error of
        # sign opposite to the saturation flag pushes further into the limit.
        errors = (e_u, e_th, e_psi)
        freeze = tuple(sat * e < 0.0 for sat, e in zip((act.sat_X, act.sat_M, act.sat_N),
                                                       errors))
        self._rates = tuple(0.0 if f else e for f, e in zip(freeze, errors))

        internals = dict(zip(INTERNAL_FIELDS, map(float, (
            e_u, e_th, e_psi, e_u_dot, e_th_dot, e_psi_dot, I_u, I_th, I_psi,
            X_dem, M_dem, N_dem, act.sat_X, act.sat_M, act.sat_N,
            freeze[0], freeze[1], freeze[2]))))
        return Command(X_tau=act.X, M_tau=act.M, N_tau=act.N, prop_speed=act.prop_speed,
                       stern_plane=act.stern_plane, rudder=act.rudder, internals=internals)
