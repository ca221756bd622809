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
    """Generalized force <-> actuator commands for a VehicleParams `vehicle`.

    The maths is in the functions below the class (floats and plain tuples: a compiled
    loop can run them); `constants()` is their `mapping` argument."""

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

    def constants(self):
        """The mapping as a plain tuple, the `mapping` argument of the functions below:
        (thrust_coefficient N/(rev/s)^2, n_max rev/s, delta_max rad, M_uuds, N_uudr,
        min_speed m/s, reverse_thrust, prop_accel_max rad/s^2, fin_rate_max rad/s). Read
        at each step: the adaptive thrust map changes thrust_coefficient."""
        v = self.vehicle
        return (self.thrust_coefficient, self.n_max, self.delta_max, v.M_uuds, v.N_uudr,
                self.min_speed, self.reverse_thrust, v.prop_accel_max, v.fin_rate_max)

    # --- force -> commands ---
    def map(self, X_tau, M_tau, N_tau, u_r):
        """ActuatorCommand for the demanded X_tau (N), M_tau, N_tau (N m) at relative
        surge speed u_r (m/s). ValueError for non-finite input."""
        check_demands(X_tau, M_tau, N_tau, u_r)
        return ActuatorCommand(*map_demand(X_tau, M_tau, N_tau, u_r, self.constants()))

    # --- commands -> force (the laws the plant uses) ---
    def forces(self, prop_speed, stern_plane, rudder, u_r):
        """(X, M, N) that propeller speed (rad/s) and fin angles (rad) give at u_r (m/s),
        with the true u_r (no floor): the plant's propeller and fin-lift laws."""
        return forces_of(prop_speed, stern_plane, rudder, float(u_r), self.constants())


def check_demands(X_tau, M_tau, N_tau, u_r):
    """ValueError naming the first of the demands and u_r that is not finite."""
    for name, value in (('X_tau', X_tau), ('M_tau', M_tau), ('N_tau', N_tau),
                        ('u_r', u_r)):
        if not math.isfinite(value):
            raise ValueError(f'actuator mapping: {name} is not finite ({value!r})')


# --- The mapping's maths: floats and the plain tuple `mapping` (ActuatorMapping.constants)
def thrust_range(mapping):
    """(X_min, X_max), N: the thrust range of the propeller."""
    x_max = mapping[0] * propeller.signed_square(mapping[1])
    return (-x_max if mapping[6] else 0.0), x_max


def fin_speed_of(u_r, mapping):
    """The speed the fin laws use: max(|u_r|, min_speed), m/s."""
    return max(abs(u_r), mapping[5])


def moment_range(u_r, mapping):
    """(|M|_max, |N|_max), N m: the fin moments at full deflection at speed u_r."""
    u2 = fin_speed_of(u_r, mapping) ** 2
    return abs(mapping[3]) * u2 * mapping[2], abs(mapping[4]) * u2 * mapping[2]


def propeller_command(X_tau, mapping):
    """(n rad/s, achieved X N, saturation flag) for a demanded thrust X_tau, N."""
    x_min, x_max = thrust_range(mapping)
    sat = 1 if X_tau > x_max else (-1 if X_tau < x_min else 0)
    X = min(max(X_tau, x_min), x_max)
    return propeller.speed_for(mapping[0], X), X, sat


def fin_command(moment, coefficient, u2, delta_max):
    """(delta rad, achieved moment N m, saturation flag) of a fin of lift coefficient
    `coefficient` (M = coefficient u2 delta) for the demanded moment."""
    delta = moment / (coefficient * u2)
    sat = 0
    if delta > delta_max or delta < -delta_max:
        delta = math.copysign(delta_max, delta)
        # The flag is in moment space: +1 when the demand exceeds the largest moment.
        sat = 1 if moment > 0.0 else -1
    return delta, coefficient * u2 * delta, sat


def map_demand(X_tau, M_tau, N_tau, u_r, mapping):
    """(prop_speed, stern_plane, rudder, X, M, N, sat_X, sat_M, sat_N), the fields of
    ActuatorCommand, for the demanded force at relative surge speed u_r (ActuatorMapping.map
    without the check of the inputs)."""
    prop, X, sat_X = propeller_command(X_tau, mapping)
    u2 = fin_speed_of(u_r, mapping) ** 2
    stern, M, sat_M = fin_command(M_tau, mapping[3], u2, mapping[2])
    rudder, N, sat_N = fin_command(N_tau, mapping[4], u2, mapping[2])
    return prop, stern, rudder, X, M, N, sat_X, sat_M, sat_N


def map_demand_rate_limited(X_tau, M_tau, N_tau, u_r, previous, dt, mapping):
    """map_demand with the commands also kept within the rate limits (prop_accel_max,
    fin_rate_max of the vehicle) of the `previous` command (prop_speed, stern_plane,
    rudder) over dt s: the command a rate-limited actuator reaches within one period, and
    the force it gives. The flags are +1 / -1 when the demand is above / below what the
    limits let the actuator achieve, 0 when it is achieved."""
    prop0, stern0, rudder0, _X, _M, _N, sat_X0, sat_M0, sat_N0 = map_demand(
        X_tau, M_tau, N_tau, u_r, mapping)
    prop = _within(prop0, previous[0], mapping[7] * dt)
    stern = _within(stern0, previous[1], mapping[8] * dt)
    rudder = _within(rudder0, previous[2], mapping[8] * dt)
    X, M, N = forces_of(prop, stern, rudder, fin_speed_of(u_r, mapping), mapping)
    return (prop, stern, rudder, X, M, N, _flag(X_tau, X, sat_X0, prop == prop0),
            _flag(M_tau, M, sat_M0, stern == stern0),
            _flag(N_tau, N, sat_N0, rudder == rudder0))


def forces_of(prop_speed, stern_plane, rudder, u_r, mapping):
    """(X, M, N) that propeller speed (rad/s) and fin angles (rad) give at u_r (m/s)."""
    n = propeller.rad_s_to_rev_s(prop_speed)
    u2 = u_r ** 2
    return (mapping[0] * propeller.signed_square(n), mapping[3] * u2 * stern_plane,
            mapping[4] * u2 * rudder)


def _within(value, previous, step):
    """value kept within previous +- step."""
    return min(max(value, previous - step), previous + step)


def _flag(demand, achieved, magnitude_flag, unlimited):
    """The saturation flag of a rate-limited command: the magnitude flag when the rate limit
    did not act (unlimited), else the sign of demand - achieved."""
    if unlimited:
        return magnitude_flag
    return 1 if demand > achieved else (-1 if demand < achieved else 0)
