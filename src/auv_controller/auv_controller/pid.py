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
linearised at u_r = 1 m/s). One instant's maths is `pid_step`, floats and plain tuples in
and out (a pure kernel: auv_controller.kernel_law), which the class PIDAutopilot calls.
"""

import math
from dataclasses import dataclass, fields, replace

from auv_common.angles import wrap_to_pi
from auv_common.schema import build, check_fields, nested, param
from auv_controller.actuators import map_demand
from auv_controller.differentiator import check_time_step, dirty_derivative
from auv_controller.kernel_law import KernelLaw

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


def kernel_gains(gains):
    """The PIDGains as the plain tuple pid_step takes: (kp, ki, kd, i_max) of surge, pitch
    and yaw, then the differentiator's time constant and clip."""
    return tuple(value for axis in (gains.surge, gains.pitch, gains.yaw)
                 for value in (axis.kp, axis.ki, axis.kd, axis.i_max)) + (
        gains.diff_time_constant, gains.diff_limit)


def initial_state():
    """The state of pid_step before the first instant: (started, (I_u, I_theta, I_psi),
    their rates, (x_f, rate) of the u_r differentiator)."""
    return False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0)


def pid_force(kp, ki, kd, error, integral, error_dot):
    """-(kp e + ki I + kd e'): one loop's force (N) or moment (N m)."""
    return -(kp * error + ki * integral + kd * error_dot)


def integrate(integral, dt, rate, i_max):
    """The integrator advanced by explicit Euler, clamped to |I| <= i_max."""
    return min(max(integral + dt * rate, -i_max), i_max)


def conditional_rate(sat, error):
    """(rate, frozen 1.0 / 0.0): an integrator entering its force with a negative sign
    holds (rate 0) where its error has the sign opposite to the saturation flag."""
    if sat * error < 0.0:
        return 0.0, 1.0
    return error, 0.0


def pid_step(state, ref, eta, nu_r, dt, gains, model, mapping):
    """One instant of the PID baseline, dt s after the previous one (0 on the first): the
    integrators advanced with the previous instant's rates (protocol order), then the
    three loops, the actuators and the new rates. Floats and plain tuples in and out (a
    compiled loop can run this source); the arguments and the result as for
    auv_controller.basmc.basmc_step (model is not used: the same signature for every
    law), gains kernel_gains."""
    (kp_u, ki_u, kd_u, i_max_u, kp_th, ki_th, kd_th, i_max_th, kp_psi, ki_psi, kd_psi,
     i_max_psi, diff_T, diff_limit) = gains
    (u_rd, _theta_ed, _psi_ed, theta_d, psi_d, _theta_e, _psi_e, _theta_F, _psi_F, _q_F,
     _r_F, u_rd_dot, _theta_ed_dot, _psi_ed_dot, theta_d_dot, psi_d_dot) = ref
    started, (I_u, I_th, I_psi), rates, (x_f, diff_rate) = state
    if started:
        I_u = integrate(I_u, dt, rates[0], i_max_u)
        I_th = integrate(I_th, dt, rates[1], i_max_th)
        I_psi = integrate(I_psi, dt, rates[2], i_max_psi)
    u_r, q, r, theta, psi = nu_r[0], nu_r[4], nu_r[5], eta[4], eta[5]
    x_f, diff_rate, u_r_dot = dirty_derivative(x_f, diff_rate, u_r, dt, diff_T, diff_limit,
                                               started)

    e_u = u_r - u_rd
    e_u_dot = u_r_dot - u_rd_dot
    e_th = theta - theta_d
    e_th_dot = q - theta_d_dot
    e_psi = wrap_to_pi(psi - psi_d)
    e_psi_dot = r / math.cos(theta) - psi_d_dot
    X_dem = pid_force(kp_u, ki_u, kd_u, e_u, I_u, e_u_dot)
    M_dem = pid_force(kp_th, ki_th, kd_th, e_th, I_th, e_th_dot)
    N_dem = pid_force(kp_psi, ki_psi, kd_psi, e_psi, I_psi, e_psi_dot)
    prop, stern, rudder, X, M, N, sat_X, sat_M, sat_N = map_demand(X_dem, M_dem, N_dem, u_r,
                                                                   mapping)

    # Each integrator enters its force with a negative sign: integrating an error of
    # sign opposite to the saturation flag pushes further into the limit.
    rate_u, freeze_u = conditional_rate(sat_X, e_u)
    rate_th, freeze_th = conditional_rate(sat_M, e_th)
    rate_psi, freeze_psi = conditional_rate(sat_N, e_psi)
    internals = (e_u, e_th, e_psi, e_u_dot, e_th_dot, e_psi_dot, I_u, I_th, I_psi,
                 X_dem, M_dem, N_dem, float(sat_X), float(sat_M), float(sat_N),
                 freeze_u, freeze_th, freeze_psi)
    return ((True, (I_u, I_th, I_psi), (rate_u, rate_th, rate_psi), (x_f, diff_rate)),
            (X, M, N, prop, stern, rudder), internals)


class PIDAutopilot(KernelLaw):
    """PID baseline: `step(reference, eta, nu_r, dt) -> Command`, the maths in pid_step
    (Euler order of the protocol: integrators advance by dt with the previous instant's
    rates first). vehicle is only used by the mapping (limits); mapping: ActuatorMapping.
    retune keeps the integrators (clamped to the new bounds at the next step) and the
    differentiator's state."""

    LAW = 'pid'
    INTERNAL_FIELDS = INTERNAL_FIELDS
    KERNEL = staticmethod(pid_step)
    KERNEL_GAINS = staticmethod(kernel_gains)
    INITIAL_STATE = staticmethod(initial_state)

    @property
    def integrators(self):
        """(I_u, I_theta, I_psi)."""
        return self.state[1]

    def check(self, dt):
        """The u_r differentiator's limit on dt."""
        check_time_step(dt, self.gains.diff_time_constant)
