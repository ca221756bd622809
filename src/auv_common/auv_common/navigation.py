"""Measurement conditioning of the navigation data (pure Python, no ROS; docs/field.md).

Every node that reads the vehicle's state (path, guidance, autopilot, and the batch
runner in their place) passes its odometry and water velocity through the same
`NavigationFilter` before its law sees them. The filter is deterministic in its inputs,
so in lockstep every node holds the same estimate: one estimate, computed where it is
used, no extra hop in the control loop.

With `navigation.filter: off` (the default, the paper) nothing is filtered. With
`complementary`, per instant t_k (dt = t_k - t_{k-1}, a = exp(-dt / T)):

- attitude (phi, theta, psi): predicted by the Euler-angle kinematics
  Theta' = T(phi, theta) omega from the previous instant's gyro rates (protocol order),
  then corrected towards the AHRS angles, x = x_pred + (1 - a_att) (z - x_pred), the
  heading difference wrapped: the rates carry the fast motion, the angles the slow part.
- position (x, y, z): predicted by p' = R(Theta) v with the previous instant's velocity
  over ground (DVL bottom track, rotated by the estimated attitude), corrected towards the
  position fix as above with `position_time_constant` (north, east) and
  `depth_time_constant` (depth): dead reckoning aided by the fixes.
- velocities and body rates (both topics): two first-order stages in series (a critically
  damped low-pass), `velocity_time_constant` for u, v, w, `rate_time_constant` for p, q, r.
- `latency`: the measurements' age, s; the estimate is predicted over it with the
  filtered rates and velocities (0: no prediction).

Exact exponentials (no Euler limit on dt); dt = 0 (the first instant) starts every state
at its measurement. Parameters `navigation.*` (config/run.yaml, in /** only: the nodes
must agree; read-only at run time).
"""

import math
from dataclasses import dataclass

from auv_common.angles import wrap_to_pi
from auv_common.frames import body_to_ned
from auv_common.schema import POSITIVE, STR, Schema, build, param

FILTERS = ('off', 'complementary')

_RESTART = "the navigation filter's state means nothing at other settings; restart the nodes"


def _spec(description, unit='', **bounds):
    """A navigation parameter: read-only (the filter's state belongs to its settings)."""
    return param(description, unit, read_only=_RESTART, **bounds)




@dataclass(frozen=True)
class NavigationSettings:
    """The navigation.* parameters (docs/field.md; their defaults: config/run.yaml)."""

    filter: str = _spec("measurement conditioning of odometry and water velocity in every "
                        "node: 'off' (the measurements as they come, the paper) or "
                        "'complementary' (docs/field.md)", kind=STR, choices=FILTERS)
    position_time_constant: float = _spec('how slowly the north/east estimate follows the '
                                          'position fixes (dead reckoning between)', 's',
                                          **POSITIVE)
    depth_time_constant: float = _spec('the same for the depth (pressure sensor)', 's',
                                       **POSITIVE)
    attitude_time_constant: float = _spec('how slowly roll, pitch, heading follow the AHRS '
                                          'angles (the gyros between)', 's', **POSITIVE)
    velocity_time_constant: float = _spec('each of the two low-pass stages of u, v, w', 's',
                                          **POSITIVE)
    rate_time_constant: float = _spec('each of the two low-pass stages of p, q, r', 's',
                                      **POSITIVE)
    latency: float = _spec('the age of the measurements the estimate is predicted over', 's',
                           low=0.0)

    @classmethod
    def from_parameters(cls, values, source='navigation parameters'):
        """From the flat parameters navigation.*; ConfigError naming a bad one."""
        return build(cls, 'navigation.', values, source)


PARAMETERS = Schema.of(NavigationSettings, 'navigation.')
READ_ONLY = PARAMETERS.read_only()


def make_navigation(values, source='navigation parameters'):
    """The NavigationFilter of the parameters, or None for `filter: off`."""
    settings = NavigationSettings.from_parameters(values, source)
    return None if settings.filter == 'off' else NavigationFilter(settings)


def condition(nav, inputs, dt):
    """(eta, nu, nu_r) of a node's matched inputs ('odometry': (eta, nu), 'water_velocity':
    nu_r) through its NavigationFilter `nav`, or as they came when `nav` is None."""
    eta, nu = inputs['odometry']
    nu_r = inputs['water_velocity']
    if nav is None:
        return eta, nu, nu_r
    return nav.step(eta, nu, nu_r, dt)


def euler_rates(phi, theta, p, q, r):
    """(phi', theta', psi') = T(phi, theta) (p, q, r), ZYX Euler angles (Fossen)."""
    sf, cf, ct, tt = math.sin(phi), math.cos(phi), math.cos(theta), math.tan(theta)
    return (p + sf * tt * q + cf * tt * r, cf * q - sf * r, (sf * q + cf * r) / ct)


class _LowPass2:
    """Two first-order stages in series, exact in dt, per component."""

    def __init__(self, size, time_constant):
        self.size, self.time_constant = size, time_constant
        self.stage1 = self.stage2 = None

    def step(self, x, dt):
        if self.stage1 is None or dt <= 0.0:
            if self.stage1 is None:
                self.stage1 = self.stage2 = tuple(x)
            return self.stage2
        a = math.exp(-dt / self.time_constant)
        self.stage1 = tuple(a * s + (1.0 - a) * v for s, v in zip(self.stage1, x))
        self.stage2 = tuple(a * s + (1.0 - a) * v for s, v in zip(self.stage2, self.stage1))
        return self.stage2


class NavigationFilter:
    """`step(eta, nu, nu_r, dt) -> (eta, nu, nu_r)` estimated (module docstring).

    eta = [x y z phi theta psi] (NED, rad) and nu [u v w p q r] over ground from
    odometry, nu_r relative to the water from water_velocity, dt s after the previous
    instant (0 on the first). Returns tuples of floats."""

    def __init__(self, settings):
        self.settings = settings
        self._filters = {name: (_LowPass2(3, settings.velocity_time_constant),
                                _LowPass2(3, settings.rate_time_constant))
                         for name in ('nu', 'nu_r')}
        self.position = self.attitude = None
        self._previous = None            # the raw nu of the last instant (the prediction's)

    def step(self, eta, nu, nu_r, dt):
        s = self.settings
        eta = tuple(float(v) for v in eta)
        nu = tuple(float(v) for v in nu)
        nu_r = tuple(float(v) for v in nu_r)
        nu_f = self._filter_twist('nu', nu, dt)
        nu_r_f = self._filter_twist('nu_r', nu_r, dt)
        if self.position is None or dt <= 0.0:
            if self.position is None:
                self.position, self.attitude = eta[:3], eta[3:]
        else:
            phi, theta, psi = self.attitude
            u, v, w, p, q, r = self._previous
            rates = euler_rates(phi, theta, p, q, r)
            att = tuple(x + dt * d for x, d in zip(self.attitude, rates))
            velocity = body_to_ned(phi, theta, psi, u, v, w)
            pos = tuple(x + dt * d for x, d in zip(self.position, velocity))
            k_att = 1.0 - math.exp(-dt / s.attitude_time_constant)
            k_pos = 1.0 - math.exp(-dt / s.position_time_constant)
            k_z = 1.0 - math.exp(-dt / s.depth_time_constant)
            self.attitude = (att[0] + k_att * wrap_to_pi(eta[3] - att[0]),
                             att[1] + k_att * (eta[4] - att[1]),
                             wrap_to_pi(att[2] + k_att * wrap_to_pi(eta[5] - att[2])))
            self.position = (pos[0] + k_pos * (eta[0] - pos[0]),
                             pos[1] + k_pos * (eta[1] - pos[1]),
                             pos[2] + k_z * (eta[2] - pos[2]))
        self._previous = nu
        position, attitude = self.position, self.attitude
        if s.latency > 0.0:
            phi, theta, psi = attitude
            rates = euler_rates(phi, theta, *nu_f[3:])
            velocity = body_to_ned(phi, theta, psi, *nu_f[:3])
            position = tuple(x + s.latency * d for x, d in zip(position, velocity))
            attitude = tuple(x + s.latency * d for x, d in zip(attitude, rates))
            attitude = attitude[:2] + (wrap_to_pi(attitude[2]),)
        return position + attitude, nu_f, nu_r_f

    def _filter_twist(self, name, twist, dt):
        """The velocities and the rates of one topic, each through its low-pass."""
        filters = self._filters[name]
        return filters[0].step(twist[:3], dt) + filters[1].step(twist[3:], dt)
