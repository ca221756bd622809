"""Metrics of a path-following run, computed from its recorded time series alone.

Pure numpy: the input is a `RunData` (auv_bag.bag_reader; anything with ``.name``,
``.series`` {topic: Series with .stamp_ns, .t, .values} and ``.has(topic, field)``), the
output a `RunMetrics`. The definitions are exact and listed in docs/compare.md; in short
(e = error signal, t in s, band and window values in `MetricSettings`):

- convergence time t_c: the first sample time from which |P_e1| = sqrt(x_e^2 + y_e^2 +
  z_e^2) stays <= `converge_band_m` for `converge_hold_s` (or to the end of the run).
  "After convergence" means the samples with t >= t_c.
- RMS / max: sqrt(mean(e^2)) and max |e| over the samples of the period.
- settling time: with the cross-track error e_c = sqrt(y_e^2 + z_e^2), the time from the
  start of an interval (the run's start, or a segment switch) until e_c enters
  `settle_band_m` and stays in it up to the end of the interval (the next switch or the
  end of the run); 0 if it never leaves, NaN if it is outside at the interval's end.
- overshoot after a switch (the segment index of path/errors changes at sample k):
  peak = max |e| over t_k <= t <= min(t_k + `overshoot_window_s`, next switch),
  before = |e| at sample k-1, overshoot = max(0, peak - before), for e = y_e and z_e.
- steady errors: on each line segment (|q_F|, |r_F| <= `line_rate_tol` on every
  interior sample of the segment, from the target topic or the guidance reference),
  mean and max of |y_e|, |z_e| over the last `steady_fraction` of the segment's time,
  samples after t_c only.
- speed error u_r - u_rd (water_velocity vs guidance/reference), target speed error
  u_F - |v| (path/errors vs the speed over ground from odometry), estimate errors
  alpha_hat - alpha, beta_hat - beta (guidance/internals vs truth/state): after t_c,
  samples aligned by equal stamps.
- effort: RMS of the actual fin angles, mean |propeller speed| (actuator_state), the
  integral of |X_tau| dt under zero-order hold (wrench_cmd): whole run.
- chattering: total variation sum |delta_{k+1} - delta_k| divided by the time span,
  rad/s, of the actual (actuator_state) and commanded (actuator_cmd) fin angles.
- saturation, per actuator (propeller, stern plane, rudder): an instant is at a limit
  when the commanded value (actuator_cmd) is within `saturation_tol` of the range of its
  magnitude limit (the plant's; the propeller's lower limit is 0 unless the autopilot
  reverses thrust); the share of instants at a limit (whole run, after t_c), the longest
  burst at one limit (s), the share of periods in which the actual actuator
  (actuator_state) moved at its rate limit, the returns to a limit (a burst at a limit,
  an excursion of at least `limit_cycle_depth` of the range away from it, a burst at a
  limit again within `limit_cycle_window_s`) and the share of the run inside limit
  cycles (chains of at least `limit_cycle_min_returns` returns).
- actuator activity after `activity_after_s` (samples with t >= it): the commanded
  (actuator_cmd) and actual (actuator_state) fin travel, total variation per second as
  above; propeller steps: the number of instants k at which the commanded propeller speed
  changed by at least `prop_step_rpm` from instant k-1 (whole run and after); the share
  of instants at a limit and of periods at the rate limit, as above, after it.
- mean distance to the path: mean of hypot(y_e, z_e) (path/errors) over the samples with
  t >= `tracking_after_s`.
- the truth: a run with truth/odometry (the plant's sensor model was on, docs/sensors.md)
  is judged on the truth (`truth_view`): odometry and water_velocity are the truth/ ones
  and the errors x_e, y_e, z_e, theta_e, psi_e of path/errors are recomputed from the
  true pose and the target message (auv_path.error_model.tracking_errors).
- missed deadlines, steps, real-time factor: the last plant/status sample.
"""
import copy

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

NAN = math.nan


@dataclass(frozen=True)
class MetricSettings:
    """The bands and windows of the metric definitions (docs/compare.md)."""

    converge_band_m: float = 1.0     # |P_e1| band for the convergence time
    converge_hold_s: float = 10.0    # how long |P_e1| must stay in it
    settle_band_m: float = 0.5       # cross-track band of the settling times
    overshoot_window_s: float = 30.0  # window after a switch for the peak error
    steady_fraction: float = 0.5     # last part of a line segment for steady errors
    line_rate_tol: float = 1e-6      # |q_F|, |r_F| (rad/s) below which a segment is a line
    switch_transient_s: float = 15.0  # after a switch: a transient, not steady tracking
    saturation_tol: float = 1e-3     # at a limit: within this fraction of the range of it
    rate_limit_tol: float = 0.01     # rate-limited: moved >= (1 - this) x rate limit x dt
    limit_cycle_depth: float = 0.25  # a return leaves the limit by this fraction of the range
    limit_cycle_window_s: float = 10.0  # ... and reaches a limit again within this time
    limit_cycle_min_returns: int = 3  # returns in a chain that make a limit cycle
    activity_after_s: float = 60.0   # actuator activity "after": samples with t >= this
    prop_step_rpm: float = 500.0     # a propeller step: a command change of at least this
    tracking_after_s: float = 150.0  # mean distance to the path over samples with t >= this

    def __post_init__(self):
        for name in ('saturation_tol', 'rate_limit_tol', 'limit_cycle_depth'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 < value < 1):
                raise ValueError(f'MetricSettings.{name} must be in (0, 1), got {value!r}')
        if isinstance(self.limit_cycle_min_returns, bool) or \
                not isinstance(self.limit_cycle_min_returns, int) or \
                self.limit_cycle_min_returns < 1:
            raise ValueError(f'MetricSettings.limit_cycle_min_returns must be an integer '
                             f'>= 1, got {self.limit_cycle_min_returns!r}')
        for name in ('converge_band_m', 'converge_hold_s', 'settle_band_m',
                     'overshoot_window_s', 'line_rate_tol', 'switch_transient_s',
                     'limit_cycle_window_s', 'prop_step_rpm'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'MetricSettings.{name} must be finite and > 0, got {value!r}')
        for name in ('activity_after_s', 'tracking_after_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'MetricSettings.{name} must be finite and >= 0, '
                                 f'got {value!r}')
        if not 0 < self.steady_fraction <= 1:
            raise ValueError(f'MetricSettings.steady_fraction must be in (0, 1], '
                             f'got {self.steady_fraction!r}')


# --- Elementary statistics (t in s, arrays of equal length) ---
def _as_pair(t, x):
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError(f'time and signal must be 1-D of equal length, got {t.shape} and '
                         f'{x.shape}')
    return t, x


def rms(x):
    """Root mean square of the samples; NaN for no samples."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else NAN


def max_abs(x):
    """max |x|; NaN for no samples."""
    x = np.asarray(x, dtype=float)
    return float(np.max(np.abs(x))) if x.size else NAN


def mean(x):
    x = np.asarray(x, dtype=float)
    return float(np.mean(x)) if x.size else NAN


def convergence_time(t, error_norm, band, hold):
    """First t_i with error_norm <= band on every sample of [t_i, t_i + hold] (cut at the
    end of the run); NaN if there is none."""
    t, e = _as_pair(t, error_norm)
    inside = e <= band
    n = len(t)
    # For each i, the index of the next sample outside the band (n if none).
    next_out = np.full(n + 1, n)
    for i in range(n - 1, -1, -1):
        next_out[i] = next_out[i + 1] if inside[i] else i
    for i in range(n):
        if not inside[i]:
            continue
        j = next_out[i]
        if j == n or t[j] > t[i] + hold:
            return float(t[i])
    return NAN


def settling_time(t, error, band, t_start, t_end):
    """Time from t_start until |error| enters the band and stays in it up to t_end
    (samples with t_start <= t < t_end, or <= t_end when t_end is the last sample):
    0 if it never leaves it, NaN if it is outside at the last sample or has no samples."""
    t, e = _as_pair(t, error)
    if t.size == 0:
        return NAN
    before_end = (t <= t_end) if t_end >= t[-1] else (t < t_end)
    window = (t >= t_start) & before_end
    tw, ew = t[window], np.abs(e[window])
    if tw.size == 0:
        return NAN
    outside = np.nonzero(ew > band)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == tw.size - 1:
        return NAN
    return float(tw[last + 1] - t_start)


def total_variation_rate(t, x):
    """sum |x_{k+1} - x_k| / (t_last - t_first): units of x per s; NaN below 2 samples."""
    t, x = _as_pair(t, x)
    if t.size < 2 or t[-1] <= t[0]:
        return NAN
    return float(np.sum(np.abs(np.diff(x))) / (t[-1] - t[0]))


def total_variation_rate_on(t, x, keep):
    """Total variation per second over the stretches where `keep` holds: the sum of
    |x_{k+1} - x_k| for k, k+1 both kept, over the kept time; NaN if nothing is kept."""
    t, x = _as_pair(t, x)
    keep = np.asarray(keep, dtype=bool)
    both = keep[:-1] & keep[1:]
    duration = float(np.sum(np.diff(t)[both]))
    if duration <= 0.0:
        return NAN
    return float(np.sum(np.abs(np.diff(x))[both]) / duration)


def step_count(x, threshold):
    """The number of k with |x_k - x_{k-1}| >= threshold."""
    x = np.asarray(x, dtype=float)
    return int(np.sum(np.abs(np.diff(x)) >= threshold)) if x.size > 1 else 0


def steady_tracking_mask(t, t_converge, switch_times, transient_s):
    """True where the run is in steady tracking: after convergence and not within
    [t_switch - 1 s, t_switch + transient_s) of a segment switch."""
    t = np.asarray(t, dtype=float)
    keep = t >= t_converge if math.isfinite(t_converge) else np.zeros(t.shape, bool)
    for ts in switch_times:
        keep &= ~((t >= ts - 1.0) & (t < ts + transient_s))
    return keep


def zoh_integral(t, x):
    """Integral of x dt with x held from each sample to the next (the plant holds a
    command for one period): sum x_k (t_{k+1} - t_k)."""
    t, x = _as_pair(t, x)
    if t.size < 2:
        return 0.0
    return float(np.sum(x[:-1] * np.diff(t)))


def switch_indices(segment):
    """Sample indices k where the segment index differs from sample k-1."""
    seg = np.rint(np.asarray(segment, dtype=float))
    return (np.nonzero(np.diff(seg) != 0)[0] + 1).tolist()


def overshoot_after_switch(t, error, k, window, t_next=math.inf):
    """(peak, before, overshoot) of |error| after the switch at sample k: peak over
    t_k <= t <= min(t_k + window, t_next), before = |error[k-1]|,
    overshoot = max(0, peak - before)."""
    t, e = _as_pair(t, error)
    if not 1 <= k < t.size:
        raise ValueError(f'switch index {k} outside 1..{t.size - 1}')
    t_stop = min(t[k] + window, t_next)
    sel = (t >= t[k]) & (t <= t_stop)
    peak = float(np.max(np.abs(e[sel])))
    before = float(abs(e[k - 1]))
    return peak, before, max(0.0, peak - before)


def align(a, b):
    """Indices (ia, ib) of the samples of Series a and b with equal stamps."""
    _common, ia, ib = np.intersect1d(a.stamp_ns, b.stamp_ns, assume_unique=True,
                                     return_indices=True)
    return ia, ib


# --- Saturation of the actuators ---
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
    prop_max = rpm_max * 2.0 * math.pi / 60.0
    return ActuatorRanges(-prop_max if reverse else 0.0, prop_max, math.radians(fin_deg),
                          rpm_rate * 2.0 * math.pi / 60.0, math.radians(fin_rate_deg))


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
    t, x = _as_pair(t, x)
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


def rate_limited_share(t, x, rate, tol):
    """Share of the sample periods in which x moved at its rate limit:
    |x_{k+1} - x_k| >= (1 - tol) rate (t_{k+1} - t_k); NaN below 2 samples."""
    t, x = _as_pair(t, x)
    if t.size < 2:
        return NAN
    return float(np.mean(np.abs(np.diff(x)) >= (1.0 - tol) * rate * np.diff(t)))


# --- The metrics of a run ---
@dataclass
class RunMetrics:
    """Metrics of one run; SI units as named; NaN where the bag lacks the data."""

    name: str
    duration_s: float = NAN
    samples: int = 0
    path_fraction: float = NAN          # s at the end / path length
    t_converge_s: float = NAN
    rms_x_e_m: float = NAN
    rms_y_e_m: float = NAN
    rms_z_e_m: float = NAN
    max_x_e_m: float = NAN
    max_y_e_m: float = NAN
    max_z_e_m: float = NAN
    rms_x_e_conv_m: float = NAN
    rms_y_e_conv_m: float = NAN
    rms_z_e_conv_m: float = NAN
    max_x_e_conv_m: float = NAN
    max_y_e_conv_m: float = NAN
    max_z_e_conv_m: float = NAN
    settling_start_s: float = NAN
    switches_count: int = 0
    max_overshoot_y_m: float = NAN
    max_overshoot_z_m: float = NAN
    max_settling_switch_s: float = NAN
    unsettled_switches: int = 0
    steady_y_mean_m: float = NAN
    steady_y_max_m: float = NAN
    steady_z_mean_m: float = NAN
    steady_z_max_m: float = NAN
    speed_error_mean_mps: float = NAN
    speed_error_rms_mps: float = NAN
    target_speed_error_mean_mps: float = NAN
    target_speed_error_rms_mps: float = NAN
    alpha_hat_error_rms_rad: float = NAN
    beta_hat_error_rms_rad: float = NAN
    stern_plane_rms_rad: float = NAN
    rudder_rms_rad: float = NAN
    propeller_mean_radps: float = NAN
    x_tau_abs_integral_ns: float = NAN
    stern_plane_tv_radps: float = NAN
    rudder_tv_radps: float = NAN
    stern_plane_cmd_tv_radps: float = NAN
    rudder_cmd_tv_radps: float = NAN
    stern_plane_tv_steady_radps: float = NAN   # chattering in steady tracking
    rudder_tv_steady_radps: float = NAN
    propeller_sat_share: float = NAN          # share of instants at a limit, whole run
    propeller_sat_share_conv: float = NAN     # the same after convergence
    propeller_sat_burst_max_s: float = NAN    # longest burst at one limit, s
    propeller_rate_limited_share: float = NAN  # share of periods moving at the rate limit
    propeller_limit_returns: float = NAN      # returns to a limit (see limit_returns)
    propeller_limit_cycle_share: float = NAN  # share of the run inside limit cycles
    stern_plane_sat_share: float = NAN          # share of instants at a limit, whole run
    stern_plane_sat_share_conv: float = NAN     # the same after convergence
    stern_plane_sat_burst_max_s: float = NAN    # longest burst at one limit, s
    stern_plane_rate_limited_share: float = NAN  # share of periods moving at the rate limit
    stern_plane_limit_returns: float = NAN      # returns to a limit (see limit_returns)
    stern_plane_limit_cycle_share: float = NAN  # share of the run inside limit cycles
    rudder_sat_share: float = NAN          # share of instants at a limit, whole run
    rudder_sat_share_conv: float = NAN     # the same after convergence
    rudder_sat_burst_max_s: float = NAN    # longest burst at one limit, s
    rudder_rate_limited_share: float = NAN  # share of periods moving at the rate limit
    rudder_limit_returns: float = NAN      # returns to a limit (see limit_returns)
    rudder_limit_cycle_share: float = NAN  # share of the run inside limit cycles
    path_distance_mean_after_m: float = NAN      # mean hypot(y_e, z_e), t >= tracking_after_s
    stern_plane_cmd_tv_after_radps: float = NAN   # actuator activity after activity_after_s
    rudder_cmd_tv_after_radps: float = NAN
    stern_plane_tv_after_radps: float = NAN
    rudder_tv_after_radps: float = NAN
    propeller_steps: float = NAN                 # command changes >= prop_step_rpm
    propeller_steps_after: float = NAN
    propeller_sat_share_after: float = NAN
    stern_plane_sat_share_after: float = NAN
    rudder_sat_share_after: float = NAN
    propeller_rate_limited_share_after: float = NAN
    stern_plane_rate_limited_share_after: float = NAN
    rudder_rate_limited_share_after: float = NAN
    judged_on_truth: float = NAN                 # 1: the truth/ topics (sensor model on)
    missed_deadlines: float = NAN
    steps: float = NAN
    real_time_factor: float = NAN
    switches: list = field(default_factory=list)       # per switch: dicts
    line_segments: list = field(default_factory=list)  # per line segment: dicts
    notes: list = field(default_factory=list)          # what could not be computed
    bag_problems: list = field(default_factory=list)   # what the reader could not read

    def scalars(self):
        """{name: value} of the scalar metrics (everything but name and the lists)."""
        return {k: v for k, v in self.__dict__.items()
                if k not in ('name', 'switches', 'line_segments', 'notes', 'bag_problems')}


# (key, label, unit shown, factor SI -> shown, better): better is 'lower' (smaller
# value), 'abs' (smaller magnitude), 'higher' or None (not ranked).
DEG = 180.0 / math.pi
RPM = 60.0 / (2.0 * math.pi)
METRIC_TABLE = (
    ('duration_s', 'simulated time', 's', 1.0, None),
    ('path_fraction', 'path completed', '%', 100.0, 'higher'),
    ('t_converge_s', 'convergence time (|P_e1| <= band)', 's', 1.0, 'lower'),
    ('rms_x_e_m', 'RMS x_e, whole run', 'm', 1.0, 'lower'),
    ('rms_y_e_m', 'RMS y_e, whole run', 'm', 1.0, 'lower'),
    ('rms_z_e_m', 'RMS z_e, whole run', 'm', 1.0, 'lower'),
    ('max_x_e_m', 'max |x_e|, whole run', 'm', 1.0, 'lower'),
    ('max_y_e_m', 'max |y_e|, whole run', 'm', 1.0, 'lower'),
    ('max_z_e_m', 'max |z_e|, whole run', 'm', 1.0, 'lower'),
    ('rms_x_e_conv_m', 'RMS x_e after convergence', 'm', 1.0, 'lower'),
    ('rms_y_e_conv_m', 'RMS y_e after convergence', 'm', 1.0, 'lower'),
    ('rms_z_e_conv_m', 'RMS z_e after convergence', 'm', 1.0, 'lower'),
    ('max_x_e_conv_m', 'max |x_e| after convergence', 'm', 1.0, 'lower'),
    ('max_y_e_conv_m', 'max |y_e| after convergence', 'm', 1.0, 'lower'),
    ('max_z_e_conv_m', 'max |z_e| after convergence', 'm', 1.0, 'lower'),
    ('settling_start_s', 'settling time from the start', 's', 1.0, 'lower'),
    ('switches_count', 'segment switches', '', 1.0, None),
    ('max_overshoot_y_m', 'max overshoot of |y_e| after a switch', 'm', 1.0, 'lower'),
    ('max_overshoot_z_m', 'max overshoot of |z_e| after a switch', 'm', 1.0, 'lower'),
    ('max_settling_switch_s', 'max settling time after a switch', 's', 1.0, 'lower'),
    ('unsettled_switches', 'switches not settled by the next', '', 1.0, 'lower'),
    ('steady_y_mean_m', 'steady |y_e| on lines, mean', 'm', 1.0, 'lower'),
    ('steady_y_max_m', 'steady |y_e| on lines, max', 'm', 1.0, 'lower'),
    ('steady_z_mean_m', 'steady |z_e| on lines, mean', 'm', 1.0, 'lower'),
    ('steady_z_max_m', 'steady |z_e| on lines, max', 'm', 1.0, 'lower'),
    ('speed_error_mean_mps', 'u_r - u_rd, mean', 'm/s', 1.0, 'abs'),
    ('speed_error_rms_mps', 'u_r - u_rd, RMS', 'm/s', 1.0, 'lower'),
    ('target_speed_error_mean_mps', 'u_F - speed over ground, mean', 'm/s', 1.0, 'abs'),
    ('target_speed_error_rms_mps', 'u_F - speed over ground, RMS', 'm/s', 1.0, 'lower'),
    ('alpha_hat_error_rms_rad', 'RMS alpha_hat - alpha', 'deg', DEG, 'lower'),
    ('beta_hat_error_rms_rad', 'RMS beta_hat - beta', 'deg', DEG, 'lower'),
    ('stern_plane_rms_rad', 'RMS stern plane', 'deg', DEG, 'lower'),
    ('rudder_rms_rad', 'RMS rudder', 'deg', DEG, 'lower'),
    ('propeller_mean_radps', 'mean propeller speed', 'rpm', RPM, 'lower'),
    ('x_tau_abs_integral_ns', 'integral of |X_tau| dt', 'N s', 1.0, 'lower'),
    ('stern_plane_tv_radps', 'stern plane total variation / s (actual)', 'deg/s', DEG,
     'lower'),
    ('rudder_tv_radps', 'rudder total variation / s (actual)', 'deg/s', DEG, 'lower'),
    ('stern_plane_cmd_tv_radps', 'stern plane total variation / s (commanded)', 'deg/s',
     DEG, 'lower'),
    ('stern_plane_tv_steady_radps', 'stern plane total variation / s, steady tracking',
     'deg/s', DEG, 'lower'),
    ('rudder_tv_steady_radps', 'rudder total variation / s, steady tracking', 'deg/s', DEG,
     'lower'),
    ('rudder_cmd_tv_radps', 'rudder total variation / s (commanded)', 'deg/s', DEG,
     'lower'),
    ('propeller_sat_share', 'propeller at a limit, whole run', '%', 100.0, 'lower'),
    ('propeller_sat_share_conv', 'propeller at a limit after convergence', '%', 100.0, 'lower'),
    ('propeller_sat_burst_max_s', 'propeller: longest burst at a limit', 's', 1.0, 'lower'),
    ('propeller_rate_limited_share', 'propeller at its rate limit', '%', 100.0, 'lower'),
    ('propeller_limit_returns', 'propeller: returns to a limit', '', 1.0, 'lower'),
    ('propeller_limit_cycle_share', 'propeller in a limit cycle', '%', 100.0, 'lower'),
    ('stern_plane_sat_share', 'stern plane at a limit, whole run', '%', 100.0, 'lower'),
    ('stern_plane_sat_share_conv', 'stern plane at a limit after convergence', '%', 100.0, 'lower'),
    ('stern_plane_sat_burst_max_s', 'stern plane: longest burst at a limit', 's', 1.0, 'lower'),
    ('stern_plane_rate_limited_share', 'stern plane at its rate limit', '%', 100.0, 'lower'),
    ('stern_plane_limit_returns', 'stern plane: returns to a limit', '', 1.0, 'lower'),
    ('stern_plane_limit_cycle_share', 'stern plane in a limit cycle', '%', 100.0, 'lower'),
    ('rudder_sat_share', 'rudder at a limit, whole run', '%', 100.0, 'lower'),
    ('rudder_sat_share_conv', 'rudder at a limit after convergence', '%', 100.0, 'lower'),
    ('rudder_sat_burst_max_s', 'rudder: longest burst at a limit', 's', 1.0, 'lower'),
    ('rudder_rate_limited_share', 'rudder at its rate limit', '%', 100.0, 'lower'),
    ('rudder_limit_returns', 'rudder: returns to a limit', '', 1.0, 'lower'),
    ('rudder_limit_cycle_share', 'rudder in a limit cycle', '%', 100.0, 'lower'),
    ('path_distance_mean_after_m', 'mean distance to the path after tracking_after_s', 'm',
     1.0, 'lower'),
    ('stern_plane_cmd_tv_after_radps', 'stern plane travel after the settle time (commanded)',
     'deg/s', DEG, 'lower'),
    ('rudder_cmd_tv_after_radps', 'rudder travel after the settle time (commanded)', 'deg/s',
     DEG, 'lower'),
    ('stern_plane_tv_after_radps', 'stern plane travel after the settle time (actual)',
     'deg/s', DEG, 'lower'),
    ('rudder_tv_after_radps', 'rudder travel after the settle time (actual)', 'deg/s', DEG,
     'lower'),
    ('propeller_steps', 'propeller steps (command change >= step), whole run', '', 1.0,
     'lower'),
    ('propeller_steps_after', 'propeller steps after the settle time', '', 1.0, 'lower'),
    ('propeller_sat_share_after', 'propeller at a limit after the settle time', '%', 100.0,
     'lower'),
    ('stern_plane_sat_share_after', 'stern plane at a limit after the settle time', '%',
     100.0, 'lower'),
    ('rudder_sat_share_after', 'rudder at a limit after the settle time', '%', 100.0,
     'lower'),
    ('propeller_rate_limited_share_after', 'propeller at its rate limit after the settle '
     'time', '%', 100.0, 'lower'),
    ('stern_plane_rate_limited_share_after', 'stern plane at its rate limit after the '
     'settle time', '%', 100.0, 'lower'),
    ('rudder_rate_limited_share_after', 'rudder at its rate limit after the settle time',
     '%', 100.0, 'lower'),
    ('judged_on_truth', 'metrics of the truth (sensor model on)', '', 1.0, None),
    ('missed_deadlines', 'missed deadlines', '', 1.0, 'lower'),
    ('steps', 'plant steps', '', 1.0, None),
    ('real_time_factor', 'real-time factor', '', 1.0, None),
)


def _line_segment_flags(run, errors, settings):
    """{segment index: is a line} from the target's (else the reference's) q_F, r_F."""
    source = None
    for topic in ('target', 'guidance/reference'):
        if run.has(topic, 'q_F') and run.has(topic, 'r_F'):
            source = run.series[topic]
            break
    if source is None:
        return None
    ie, isrc = align(errors, source)
    seg = np.rint(errors['segment'][ie]).astype(int)
    rate = np.maximum(np.abs(source['q_F'][isrc]), np.abs(source['r_F'][isrc]))
    flags = {}
    for s in np.unique(seg):
        idx = np.nonzero(seg == s)[0]
        interior = idx[1:-1] if idx.size > 2 else idx
        flags[int(s)] = bool(np.all(rate[interior] <= settings.line_rate_tol))
    return flags


def _path_error_metrics(run, m, settings):
    errors = run.get('path/errors')
    t = errors.t
    x_e, y_e, z_e = errors['x_e'], errors['y_e'], errors['z_e']
    m.samples = len(errors)
    m.duration_s = float(t[-1] - t[0]) if t.size else NAN
    if 's' in errors and 'path_length' in errors and errors['path_length'][-1] > 0:
        m.path_fraction = float(errors['s'][-1] / errors['path_length'][-1])
    m.rms_x_e_m, m.rms_y_e_m, m.rms_z_e_m = rms(x_e), rms(y_e), rms(z_e)
    m.max_x_e_m, m.max_y_e_m, m.max_z_e_m = max_abs(x_e), max_abs(y_e), max_abs(z_e)
    norm = np.sqrt(x_e ** 2 + y_e ** 2 + z_e ** 2)
    m.t_converge_s = convergence_time(t, norm, settings.converge_band_m,
                                      settings.converge_hold_s)
    if math.isnan(m.t_converge_s):
        m.notes.append(f'|P_e1| never stayed within {settings.converge_band_m} m for '
                       f'{settings.converge_hold_s} s: no after-convergence metrics')
        conv = np.zeros_like(t, dtype=bool)
    else:
        conv = t >= m.t_converge_s
    m.rms_x_e_conv_m, m.rms_y_e_conv_m, m.rms_z_e_conv_m = (
        rms(x_e[conv]), rms(y_e[conv]), rms(z_e[conv]))
    m.max_x_e_conv_m, m.max_y_e_conv_m, m.max_z_e_conv_m = (
        max_abs(x_e[conv]), max_abs(y_e[conv]), max_abs(z_e[conv]))

    cross = np.sqrt(y_e ** 2 + z_e ** 2)
    m.path_distance_mean_after_m = mean(cross[t >= settings.tracking_after_s])
    switches = switch_indices(errors['segment']) if 'segment' in errors else []
    if 'segment' not in errors:
        m.notes.append('path/errors has no segment field: no switch metrics')
    bounds = [t[k] for k in switches] + [t[-1]]
    m.settling_start_s = settling_time(t, cross, settings.settle_band_m, t[0], bounds[0])
    m.switches_count = len(switches)
    settle_times = []
    for n, k in enumerate(switches):
        t_next = bounds[n + 1]
        py, by, oy = overshoot_after_switch(t, y_e, k, settings.overshoot_window_s, t_next)
        pz, bz, oz = overshoot_after_switch(t, z_e, k, settings.overshoot_window_s, t_next)
        ts = settling_time(t, cross, settings.settle_band_m, t[k], t_next)
        settle_times.append(ts)
        m.switches.append({
            't_s': float(t[k]), 'from_segment': int(round(errors['segment'][k - 1])),
            'to_segment': int(round(errors['segment'][k])),
            'y_before_m': by, 'y_peak_m': py, 'overshoot_y_m': oy,
            'z_before_m': bz, 'z_peak_m': pz, 'overshoot_z_m': oz, 'settling_s': ts})
    if m.switches:
        m.max_overshoot_y_m = max(s['overshoot_y_m'] for s in m.switches)
        m.max_overshoot_z_m = max(s['overshoot_z_m'] for s in m.switches)
        settled = [s for s in settle_times if not math.isnan(s)]
        m.unsettled_switches = len(settle_times) - len(settled)
        m.max_settling_switch_s = max(settled) if settled else NAN

    flags = _line_segment_flags(run, errors, settings) if 'segment' in errors else None
    if flags is None:
        m.notes.append('no q_F/r_F (target or guidance/reference): no steady line errors')
        return
    seg = np.rint(errors['segment']).astype(int)
    for s, is_line in sorted(flags.items()):
        if not is_line:
            continue
        idx = np.nonzero(seg == s)[0]
        t0, t1 = t[idx[0]], t[idx[-1]]
        start = t1 - settings.steady_fraction * (t1 - t0)
        sel = idx[(t[idx] >= start) & conv[idx]]
        if sel.size == 0:
            continue
        m.line_segments.append({
            'segment': s, 't_from_s': float(t[sel[0]]), 't_to_s': float(t[sel[-1]]),
            'y_mean_m': float(np.mean(np.abs(y_e[sel]))), 'y_max_m': max_abs(y_e[sel]),
            'z_mean_m': float(np.mean(np.abs(z_e[sel]))), 'z_max_m': max_abs(z_e[sel])})
    if m.line_segments:
        m.steady_y_mean_m = mean([d['y_mean_m'] for d in m.line_segments])
        m.steady_y_max_m = max(d['y_max_m'] for d in m.line_segments)
        m.steady_z_mean_m = mean([d['z_mean_m'] for d in m.line_segments])
        m.steady_z_max_m = max(d['z_max_m'] for d in m.line_segments)
    else:
        m.notes.append('no line segment with samples after convergence: no steady errors')


def _difference_stats(run, m, a_topic, a_field, b_topic, b_field, what):
    """(mean, rms) of a - b after convergence, aligned by stamp; NaN with a note."""
    if not (run.has(a_topic, a_field) and run.has(b_topic, b_field)):
        missing = [f'{tp}:{f}' for tp, f in ((a_topic, a_field), (b_topic, b_field))
                   if not run.has(tp, f)]
        m.notes.append(f'{what}: missing {", ".join(missing)}')
        return NAN, NAN
    a, b = run.series[a_topic], run.series[b_topic]
    ia, ib = align(a, b)
    keep = a.t[ia] >= m.t_converge_s if not math.isnan(m.t_converge_s) else ia < 0
    diff = a[a_field][ia[keep]] - b[b_field][ib[keep]]
    return mean(diff), rms(diff)


def _saturation_metrics(run, m, settings, ranges):
    """The saturation metrics of each actuator (see the module's docstring)."""
    if ranges is None:
        ranges = actuator_ranges(run)
    if ranges is None:
        m.notes.append('the scenario lacks the actuator limits (plant vehicle.*, autopilot '
                       'actuators.reverse_thrust): no saturation metrics')
        return
    if not run.has('actuator_cmd'):
        m.notes.append('no actuator_cmd: no saturation metrics')
    act = run.series['actuator_state'] if run.has('actuator_state') else None
    for joint in ACTUATOR_JOINTS:
        lower, upper, rate = ranges.of_joint(joint)
        after = settings.activity_after_s
        if act is not None and joint in act:
            setattr(m, f'{joint}_rate_limited_share', rate_limited_share(
                act.t, act[joint], rate, settings.rate_limit_tol))
            late = act.t >= after
            setattr(m, f'{joint}_rate_limited_share_after', rate_limited_share(
                act.t[late], act[joint][late], rate, settings.rate_limit_tol))
        if not run.has('actuator_cmd', joint):
            continue
        cmd = run.series['actuator_cmd']
        t, x = cmd.t, cmd[joint]
        flags = limit_flags(x, lower, upper, settings.saturation_tol)
        at_limit = flags != 0
        conv = t >= m.t_converge_s if math.isfinite(m.t_converge_s) else np.zeros(t.shape, bool)
        bursts = limit_bursts(flags)
        returns = limit_returns(t, x, bursts, lower, upper, settings.limit_cycle_depth,
                                settings.limit_cycle_window_s)
        span = _held_until(t, t.size - 1) - float(t[0])
        setattr(m, f'{joint}_sat_share', float(np.mean(at_limit)))
        setattr(m, f'{joint}_sat_share_conv',
                float(np.mean(at_limit[conv])) if conv.any() else NAN)
        late = t >= after
        setattr(m, f'{joint}_sat_share_after',
                float(np.mean(at_limit[late])) if late.any() else NAN)
        setattr(m, f'{joint}_sat_burst_max_s', max(burst_durations(t, bursts), default=0.0))
        setattr(m, f'{joint}_limit_returns', float(len(returns)))
        setattr(m, f'{joint}_limit_cycle_share', limit_cycle_time(
            t, bursts, returns, settings.limit_cycle_min_returns) / span if span > 0 else NAN)


def _activity_metrics(run, m, settings):
    """Fin travel after activity_after_s and the propeller steps (the module's docstring)."""
    after = settings.activity_after_s
    for topic, suffix in (('actuator_cmd', 'cmd_tv_after_radps'),
                          ('actuator_state', 'tv_after_radps')):
        for joint in ('stern_plane', 'rudder'):
            if run.has(topic, joint):
                series = run.series[topic]
                late = series.t >= after
                setattr(m, f'{joint}_{suffix}',
                        total_variation_rate(series.t[late], series[joint][late]))
    if run.has('actuator_cmd', 'propeller'):
        cmd = run.series['actuator_cmd']
        step = settings.prop_step_rpm * 2.0 * math.pi / 60.0
        m.propeller_steps = float(step_count(cmd['propeller'], step))
        late = cmd.t >= after
        m.propeller_steps_after = float(step_count(cmd['propeller'][late], step))


def truth_view(run, notes=None):
    """The run the metrics judge: `run` itself, or, when it has truth/odometry (the
    plant's sensor model was on), a shallow copy whose odometry and water_velocity are
    truth/odometry and truth/water_velocity and whose path/errors x_e, y_e, z_e, theta_e,
    psi_e are those of the true pose relative to the target message (tracking_errors, the
    path node's definition), on the instants all three have. `notes` gets a line when the
    target lacks its pose (the measured errors are kept then)."""
    from auv_path.error_model import tracking_errors
    if not run.has('truth/odometry'):
        return run
    view = copy.copy(run)
    view.series = dict(run.series)
    view.series['odometry'] = run.series['truth/odometry']
    if run.has('truth/water_velocity'):
        view.series['water_velocity'] = run.series['truth/water_velocity']
    pose = ('x', 'y', 'z', 'theta_F', 'psi_F')
    if not run.has('path/errors'):
        return view
    if not all(run.has('target', f) for f in pose):
        if notes is not None:
            notes.append('target lacks its pose: the errors are the measured ones')
        return view
    errors, target, truth = (run.series[k] for k in ('path/errors', 'target',
                                                     'truth/odometry'))
    common = np.intersect1d(np.intersect1d(errors.stamp_ns, target.stamp_ns),
                            truth.stamp_ns)
    ie = np.searchsorted(errors.stamp_ns, common)
    it = np.searchsorted(target.stamp_ns, common)
    io = np.searchsorted(truth.stamp_ns, common)
    values = {k: np.asarray(v)[ie] for k, v in errors.values.items()}
    names = ('x_e', 'y_e', 'z_e', 'theta_e', 'psi_e')
    true_errors = np.array([tracking_errors(
        [truth[f][j] for f in ('x', 'y', 'z', 'phi', 'theta', 'psi')],
        (target['x'][i], target['y'][i], target['z'][i]), target['theta_F'][i],
        target['psi_F'][i]) for i, j in zip(it, io)], dtype=float).reshape(-1, 5)
    for n, name in enumerate(names):
        values[name] = true_errors[:, n]
    rates = {k: np.asarray(v)[ie] for k, v in errors.rates.items()}
    view.series['path/errors'] = type(errors)(common.astype(np.int64), values, rates)
    return view


def compute_metrics(run, settings=MetricSettings(), ranges=None):
    """RunMetrics of `run` (RunData); everything a bag lacks is NaN with a note.
    `ranges`: the ActuatorRanges of the run (None: from the scenario the run recorded)."""
    m = RunMetrics(name=run.name, bag_problems=list(getattr(run, 'problems', [])))
    run = truth_view(run, m.notes)
    m.judged_on_truth = float(run.has('truth/odometry'))
    if run.has('path/errors', 'y_e'):
        _path_error_metrics(run, m, settings)
    else:
        m.notes.append('no path/errors: no error metrics')

    m.speed_error_mean_mps, m.speed_error_rms_mps = _difference_stats(
        run, m, 'water_velocity', 'u_r', 'guidance/reference', 'u_rd', 'speed error')
    if run.has('path/errors', 'u_F') and run.has('odometry', 'u'):
        errors, odom = run.series['path/errors'], run.series['odometry']
        ie, io = align(errors, odom)
        keep = (errors.t[ie] >= m.t_converge_s) if not math.isnan(m.t_converge_s) \
            else ie < 0
        sog = np.sqrt(odom['u'] ** 2 + odom['v'] ** 2 + odom['w'] ** 2)
        diff = errors['u_F'][ie[keep]] - sog[io[keep]]
        m.target_speed_error_mean_mps, m.target_speed_error_rms_mps = mean(diff), rms(diff)
    else:
        m.notes.append('target speed error: missing path/errors:u_F or odometry')
    _mean, m.alpha_hat_error_rms_rad = _difference_stats(
        run, m, 'guidance/internals', 'alpha_hat', 'truth/state', 'alpha', 'alpha estimate')
    _mean, m.beta_hat_error_rms_rad = _difference_stats(
        run, m, 'guidance/internals', 'beta_hat', 'truth/state', 'beta', 'beta estimate')

    if run.has('actuator_state', 'stern_plane'):
        act = run.series['actuator_state']
        m.stern_plane_rms_rad = rms(act['stern_plane'])
        m.stern_plane_tv_radps = total_variation_rate(act.t, act['stern_plane'])
    if run.has('actuator_state', 'rudder'):
        act = run.series['actuator_state']
        m.rudder_rms_rad = rms(act['rudder'])
        m.rudder_tv_radps = total_variation_rate(act.t, act['rudder'])
    if run.has('actuator_state', 'propeller'):
        m.propeller_mean_radps = mean(np.abs(run.series['actuator_state']['propeller']))
    if not run.has('actuator_state'):
        m.notes.append('no actuator_state: no actual fin/propeller metrics')
    if run.has('actuator_cmd', 'stern_plane'):
        cmd = run.series['actuator_cmd']
        m.stern_plane_cmd_tv_radps = total_variation_rate(cmd.t, cmd['stern_plane'])
    if run.has('actuator_cmd', 'rudder'):
        cmd = run.series['actuator_cmd']
        m.rudder_cmd_tv_radps = total_variation_rate(cmd.t, cmd['rudder'])
    if run.has('actuator_state') and m.switches is not None:
        act = run.series['actuator_state']
        keep = steady_tracking_mask(act.t, m.t_converge_s, [sw['t_s'] for sw in m.switches],
                                    settings.switch_transient_s)
        for joint in ('stern_plane', 'rudder'):
            if joint in act:
                setattr(m, f'{joint}_tv_steady_radps',
                        total_variation_rate_on(act.t, act[joint], keep))
    _saturation_metrics(run, m, settings, ranges)
    _activity_metrics(run, m, settings)
    if run.has('wrench_cmd', 'X_tau'):
        w = run.series['wrench_cmd']
        m.x_tau_abs_integral_ns = zoh_integral(w.t, np.abs(w['X_tau']))
    else:
        m.notes.append('no wrench_cmd: no thrust integral')
    if run.has('plant/status'):
        status = run.series['plant/status']
        for key, attr in (('missed_deadlines', 'missed_deadlines'), ('steps', 'steps'),
                          ('real_time_factor', 'real_time_factor')):
            if key in status:
                setattr(m, attr, float(status[key][-1]))
    else:
        m.notes.append('no plant/status: missed deadlines unknown')
    return m


def format_value(value, scale=1.0):
    """A metric value as shown in the report (n/a for NaN, 3-4 significant digits)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return 'n/a'
    v = value * scale
    if float(v).is_integer() and abs(v) < 1e9:
        return f'{int(v)}'
    a = abs(v)
    if a >= 100:
        return f'{v:.1f}'
    if a >= 1:
        return f'{v:.3f}'
    return f'{v:.4f}'
