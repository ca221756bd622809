"""The actuator mapping of docs/method.md §5: generalized force (X_tau, M_tau, N_tau) to
propeller speed and fin angles, saturated to the vehicle's limits, and back.

    propeller:   X = K_T rho n|n| D_p^4        n in rev/s (published in rad/s;
                                               auv_common.propeller)
    stern plane: M = M_uuds u_r^2 delta_s      (M_uuds = x_fin k_L of the paper)
    rudder:      N = N_uudr u_r^2 delta_r

Behaviour at the edges:
- X_tau < 0: with `reverse_thrust` false (the default) the propeller stops (n = 0, the
  achieved X is 0); with it true the propeller turns backwards, n = -sqrt(|X|/(K_T rho D^4)).
- u_r -> 0: the fin laws use max(|u_r|, min_speed) in place of u_r, so the angles stay
  finite; below min_speed the fins are commanded as if the vehicle moved at min_speed.
- Saturation: |n| <= prop_speed_max, |delta| <= fin_angle_max (VehicleParams).
"""

import math
from typing import NamedTuple

from auv_common import propeller


class ActuatorCommand(NamedTuple):
    """Actuator commands and the force they give by the mapping's model.

    prop_speed rad/s, stern_plane and rudder rad; X, M, N the achieved force (N, N m);
    sat_X, sat_M, sat_N are +1 (the demand is above the upper limit), -1 (below the
    lower), 0 (inside).
    """

    prop_speed: float
    stern_plane: float
    rudder: float
    X: float
    M: float
    N: float
    sat_X: int
    sat_M: int
    sat_N: int


class ActuatorMapping:
    """Generalized force <-> actuator commands for a VehicleParams `vehicle`."""

    def __init__(self, vehicle, reverse_thrust=False, min_speed=0.3):
        if not (isinstance(min_speed, (int, float)) and math.isfinite(min_speed)
                and min_speed > 0.0):
            raise ValueError(f'actuators.min_speed must be > 0 m/s, got {min_speed!r}')
        self.vehicle = vehicle
        self.reverse_thrust = bool(reverse_thrust)
        self.min_speed = float(min_speed)
        # X = thrust_coefficient * n|n|, N/(rev/s)^2
        self.thrust_coefficient = propeller.thrust_gain(vehicle)
        self.n_max = propeller.rad_s_to_rev_s(vehicle.prop_speed_max)   # rev/s
        self.delta_max = vehicle.fin_angle_max         # rad

    # --- limits in force space ---
    def thrust_limits(self):
        """(X_min, X_max), N: the thrust range of the propeller."""
        x_max = self.thrust_coefficient * propeller.signed_square(self.n_max)
        return (-x_max if self.reverse_thrust else 0.0), x_max

    def fin_speed(self, u_r):
        """The speed the fin laws use: max(|u_r|, min_speed), m/s."""
        return max(abs(float(u_r)), self.min_speed)

    def moment_limits(self, u_r):
        """(|M|_max, |N|_max), N m: the fin moments at full deflection at speed u_r."""
        u2 = self.fin_speed(u_r) ** 2
        return (abs(self.vehicle.M_uuds) * u2 * self.delta_max,
                abs(self.vehicle.N_uudr) * u2 * self.delta_max)

    # --- force -> commands ---
    def propeller_speed(self, X_tau):
        """(n rad/s, achieved X N, saturation flag) for a demanded thrust X_tau, N."""
        x_min, x_max = self.thrust_limits()
        sat = 1 if X_tau > x_max else (-1 if X_tau < x_min else 0)
        X = min(max(X_tau, x_min), x_max)
        return propeller.speed_for(self.thrust_coefficient, X), X, sat

    @staticmethod
    def _fin(moment, coefficient, u2, delta_max):
        delta = moment / (coefficient * u2)
        sat = 0
        if delta > delta_max or delta < -delta_max:
            delta = math.copysign(delta_max, delta)
            # The flag is in moment space: +1 when the demand exceeds the largest moment.
            sat = 1 if moment > 0.0 else -1
        return delta, coefficient * u2 * delta, sat

    def map(self, X_tau, M_tau, N_tau, u_r):
        """ActuatorCommand for the demanded X_tau (N), M_tau, N_tau (N m) at relative
        surge speed u_r (m/s). ValueError for non-finite input."""
        for name, value in (('X_tau', X_tau), ('M_tau', M_tau), ('N_tau', N_tau),
                            ('u_r', u_r)):
            if not math.isfinite(value):
                raise ValueError(f'actuator mapping: {name} is not finite ({value!r})')
        prop, X, sat_X = self.propeller_speed(X_tau)
        u2 = self.fin_speed(u_r) ** 2
        stern, M, sat_M = self._fin(M_tau, self.vehicle.M_uuds, u2, self.delta_max)
        rudder, N, sat_N = self._fin(N_tau, self.vehicle.N_uudr, u2, self.delta_max)
        return ActuatorCommand(prop, stern, rudder, X, M, N, sat_X, sat_M, sat_N)

    def map_rate_limited(self, X_tau, M_tau, N_tau, u_r, previous, dt):
        """ActuatorCommand as `map`, with the commands also kept within the rate limits
        (prop_accel_max, fin_rate_max of the vehicle) of the `previous` command
        (prop_speed, stern_plane, rudder; None: no previous command, magnitude limits only)
        over dt s: the command a rate-limited actuator reaches within one period, and the
        force it gives. The flags are +1 / -1 when the demand is above / below what the
        limits let the actuator achieve, 0 when it is achieved."""
        free = self.map(X_tau, M_tau, N_tau, u_r)
        if previous is None:
            return free
        v = self.vehicle
        prop = _within(free.prop_speed, previous[0], v.prop_accel_max * dt)
        stern = _within(free.stern_plane, previous[1], v.fin_rate_max * dt)
        rudder = _within(free.rudder, previous[2], v.fin_rate_max * dt)
        X, M, N = self.forces(prop, stern, rudder, self.fin_speed(u_r))
        return ActuatorCommand(prop, stern, rudder, X, M, N,
                               _flag(X_tau, X, free.sat_X if prop == free.prop_speed else None),
                               _flag(M_tau, M, free.sat_M if stern == free.stern_plane else None),
                               _flag(N_tau, N, free.sat_N if rudder == free.rudder else None))

    # --- commands -> force (the laws the plant uses) ---
    def forces(self, prop_speed, stern_plane, rudder, u_r):
        """(X, M, N) that propeller speed (rad/s) and fin angles (rad) give at u_r (m/s),
        with the true u_r (no floor): the plant's propeller and fin-lift laws."""
        n = propeller.rad_s_to_rev_s(prop_speed)
        u2 = float(u_r) ** 2
        return (self.thrust_coefficient * propeller.signed_square(n),
                self.vehicle.M_uuds * u2 * stern_plane,
                self.vehicle.N_uudr * u2 * rudder)


def _within(value, previous, step):
    """value kept within previous +- step."""
    return min(max(value, previous - step), previous + step)


def _flag(demand, achieved, magnitude_flag):
    """The saturation flag of a rate-limited command: the magnitude flag when the rate limit
    did not act (magnitude_flag not None), else the sign of demand - achieved."""
    if magnitude_flag is not None:
        return magnitude_flag
    return 1 if demand > achieved else (-1 if demand < achieved else 0)
