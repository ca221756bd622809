"""Saturation of the actuators: their limits in a run (ActuatorRanges, actuator_ranges),
the instants at a limit, the bursts there, the returns to a limit and the limit cycles
they chain into, and the share of periods moving at the rate limit. Their definitions
are auv_eval.metrics' (docs/compare.md)."""

import math
from typing import NamedTuple

import numpy as np

from auv_common.propeller import rpm_to_rad_s
from auv_eval.signal_stats import time_and_signal

NAN = math.nan
ACTUATOR_JOINTS = ('propeller', 'stern_plane', 'rudder')


class ActuatorRanges(NamedTuple):
    """The actuators' limits a run had: propeller speed range [prop_min, prop_max]
    (rad/s; prop_min = 0 when the autopilot does not reverse thrust, else -prop_max),
    fin angle limit fin_max (rad, both fins), rate limits prop_rate (rad/s^2) and
    fin_rate (rad/s)."""

    prop_min: float
    prop_max: float
    fin_max: float
    prop_rate: float
    fin_rate: float

    @classmethod
    def of_vehicle(cls, vehicle, reverse_thrust):
        """From a VehicleParams (the plant's) and the autopilot's actuators.reverse_thrust."""
        return cls(-vehicle.prop_speed_max if reverse_thrust else 0.0,
                   vehicle.prop_speed_max, vehicle.fin_angle_max, vehicle.prop_accel_max,
                   vehicle.fin_rate_max)

    def of_joint(self, joint):
        """(lower limit, upper limit, rate limit) of a joint of ACTUATOR_JOINTS."""
        if joint == 'propeller':
            return self.prop_min, self.prop_max, self.prop_rate
        return -self.fin_max, self.fin_max, self.fin_rate


def actuator_ranges(run):
    """ActuatorRanges from the scenario a run recorded (the plant's vehicle.* limits, the
    autopilot's actuators.reverse_thrust); None when the scenario lacks one of them."""
    keys = ('prop_rpm_max', 'fin_angle_max_deg', 'prop_rpm_rate_max', 'fin_rate_max_deg_s')
    values = [run.parameter('plant', f'vehicle.{k}') for k in keys]
    reverse = run.parameter('autopilot', 'actuators.reverse_thrust')
    if any(not isinstance(v, (int, float)) or isinstance(v, bool) for v in values) \
            or not isinstance(reverse, bool):
        return None
    rpm_max, fin_deg, rpm_rate, fin_rate_deg = (float(v) for v in values)
    prop_max = rpm_to_rad_s(rpm_max)
    return ActuatorRanges(-prop_max if reverse else 0.0, prop_max, math.radians(fin_deg),
                          rpm_to_rad_s(rpm_rate), math.radians(fin_rate_deg))


def limit_flags(x, lower, upper, tol):
    """Per sample +1 (within tol x (upper - lower) of the upper limit or above), -1 (of
    the lower limit or below), 0 inside."""
    x = np.asarray(x, dtype=float)
    band = tol * (upper - lower)
    return np.where(x >= upper - band, 1, np.where(x <= lower + band, -1, 0))


def limit_bursts(flags):
    """[(first, last, sign)]: the maximal runs of equal non-zero flags (sample indices)."""
    flags = np.asarray(flags)
    bursts, start = [], None
    for k, f in enumerate(flags):
        if start is not None and f != flags[start]:
            bursts.append((start, k - 1, int(flags[start])))
            start = None
        if start is None and f != 0:
            start = k
    if start is not None:
        bursts.append((start, len(flags) - 1, int(flags[start])))
    return bursts


def _held_until(t, k):
    """The time up to which sample k holds (the next sample's; one period more at the end)."""
    if k + 1 < t.size:
        return float(t[k + 1])
    return float(t[k] + (np.median(np.diff(t)) if t.size > 1 else 0.0))


def burst_durations(t, bursts):
    """Durations (s) of bursts from limit_bursts: a command holds until the next sample."""
    t = np.asarray(t, dtype=float)
    return [_held_until(t, last) - float(t[first]) for first, last, _sign in bursts]


def limit_returns(t, x, bursts, lower, upper, depth, window):
    """Indices i (into bursts) of the bursts that are returns: burst i-1 ended (its last
    sample's hold) at most `window` s before burst i starts, and between them x left the
    limit of burst i-1 by at least depth x (upper - lower) (always so when burst i is at
    the other limit)."""
    t, x = time_and_signal(t, x)
    reach = depth * (upper - lower)
    returns = []
    for i in range(1, len(bursts)):
        (_f0, l0, s0), (f1, _l1, _s1) = bursts[i - 1], bursts[i]
        if float(t[f1]) - _held_until(t, l0) > window:
            continue
        between = x[l0 + 1:f1 + 1]
        away = (upper - between.min()) if s0 > 0 else (between.max() - lower)
        if away >= reach:
            returns.append(i)
    return returns


def limit_cycle_time(t, bursts, returns, min_returns):
    """Time (s) covered by chains of at least `min_returns` consecutive returns (a chain:
    bursts i, i+1, ... each a return of the one before), from the start of the chain's
    first burst to the hold of its last."""
    t = np.asarray(t, dtype=float)
    total, chain = 0.0, []
    for i in list(returns) + [None]:
        if chain and (i is None or i != chain[-1] + 1):
            if len(chain) >= min_returns:
                first = bursts[chain[0] - 1][0]
                total += _held_until(t, bursts[chain[-1]][1]) - float(t[first])
            chain = []
        if i is not None:
            chain.append(i)
    return total


def limit_cycle_share(t, bursts, returns, min_returns):
    """limit_cycle_time over the time the command covers (its first sample to the hold of
    its last); NaN for a command that covers no time."""
    t = np.asarray(t, dtype=float)
    span = _held_until(t, t.size - 1) - float(t[0])
    return limit_cycle_time(t, bursts, returns, min_returns) / span if span > 0 else NAN


def rate_limited_share(t, x, rate, tol):
    """Share of the sample periods in which x moved at its rate limit:
    |x_{k+1} - x_k| >= (1 - tol) rate (t_{k+1} - t_k); NaN below 2 samples."""
    t, x = time_and_signal(t, x)
    if t.size < 2:
        return NAN
    return float(np.mean(np.abs(np.diff(x)) >= (1.0 - tol) * rate * np.diff(t)))
