"""The metrics of a path-following run: what each one is (RunMetrics, one field per
metric with its label, unit and which way it is better; METRIC_TABLE is made from them),
the bands and windows of their definitions (MetricSettings) and how a value is shown
(format_value). auv_eval.compute computes them from a run's recorded time series,
auv_eval.signal_stats and auv_eval.saturation hold the statistics it uses.

The definitions are exact and listed in docs/compare.md; in short (e = error signal, t in
s, band and window values in `MetricSettings`):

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

import math
from dataclasses import dataclass, field, fields

from auv_common.propeller import rad_s_to_rpm

NAN = math.nan
DEG = 180.0 / math.pi            # rad -> deg, rad/s -> deg/s
RPM = rad_s_to_rpm(1.0)          # rad/s -> rpm
BETTER = ('lower', 'abs', 'higher', None)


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


# The defaults, one instance (frozen) for the functions that take settings.
DEFAULT_SETTINGS = MetricSettings()


def metric(label, unit, scale=1.0, better='lower', default=NAN):
    """A field of RunMetrics that is a row of METRIC_TABLE: its `label`, the `unit` it is
    shown in, the factor SI -> shown `scale`, and which way it is `better`: 'lower'
    (smaller value), 'abs' (smaller magnitude), 'higher' or None (not ranked)."""
    if better not in BETTER:
        raise ValueError(f'metric {label!r}: better must be one of {BETTER}, got {better!r}')
    return field(default=default, metadata={'table': (label, unit, scale, better)})


@dataclass
class RunMetrics:
    """Metrics of one run; SI units as named; NaN where the bag lacks the data. Every
    field made by metric() is a row of METRIC_TABLE, in this order."""

    name: str
    duration_s: float = metric('simulated time', 's', better=None)
    samples: int = 0                    # samples of path/errors
    path_fraction: float = metric('path completed', '%', 100.0, better='higher')
    t_converge_s: float = metric('convergence time (|P_e1| <= band)', 's')
    rms_x_e_m: float = metric('RMS x_e, whole run', 'm')
    rms_y_e_m: float = metric('RMS y_e, whole run', 'm')
    rms_z_e_m: float = metric('RMS z_e, whole run', 'm')
    max_x_e_m: float = metric('max |x_e|, whole run', 'm')
    max_y_e_m: float = metric('max |y_e|, whole run', 'm')
    max_z_e_m: float = metric('max |z_e|, whole run', 'm')
    rms_x_e_conv_m: float = metric('RMS x_e after convergence', 'm')
    rms_y_e_conv_m: float = metric('RMS y_e after convergence', 'm')
    rms_z_e_conv_m: float = metric('RMS z_e after convergence', 'm')
    max_x_e_conv_m: float = metric('max |x_e| after convergence', 'm')
    max_y_e_conv_m: float = metric('max |y_e| after convergence', 'm')
    max_z_e_conv_m: float = metric('max |z_e| after convergence', 'm')
    settling_start_s: float = metric('settling time from the start', 's')
    switches_count: int = metric('segment switches', '', better=None, default=0)
    max_overshoot_y_m: float = metric('max overshoot of |y_e| after a switch', 'm')
    max_overshoot_z_m: float = metric('max overshoot of |z_e| after a switch', 'm')
    max_settling_switch_s: float = metric('max settling time after a switch', 's')
    unsettled_switches: int = metric('switches not settled by the next', '', default=0)
    steady_y_mean_m: float = metric('steady |y_e| on lines, mean', 'm')
    steady_y_max_m: float = metric('steady |y_e| on lines, max', 'm')
    steady_z_mean_m: float = metric('steady |z_e| on lines, mean', 'm')
    steady_z_max_m: float = metric('steady |z_e| on lines, max', 'm')
    speed_error_mean_mps: float = metric('u_r - u_rd, mean', 'm/s', better='abs')
    speed_error_rms_mps: float = metric('u_r - u_rd, RMS', 'm/s')
    target_speed_error_mean_mps: float = metric(
        'u_F - speed over ground, mean', 'm/s', better='abs')
    target_speed_error_rms_mps: float = metric('u_F - speed over ground, RMS', 'm/s')
    alpha_hat_error_rms_rad: float = metric('RMS alpha_hat - alpha', 'deg', DEG)
    beta_hat_error_rms_rad: float = metric('RMS beta_hat - beta', 'deg', DEG)
    stern_plane_rms_rad: float = metric('RMS stern plane', 'deg', DEG)
    rudder_rms_rad: float = metric('RMS rudder', 'deg', DEG)
    propeller_mean_radps: float = metric('mean propeller speed', 'rpm', RPM)
    x_tau_abs_integral_ns: float = metric('integral of |X_tau| dt', 'N s')
    stern_plane_tv_radps: float = metric('stern plane total variation / s (actual)', 'deg/s', DEG)
    rudder_tv_radps: float = metric('rudder total variation / s (actual)', 'deg/s', DEG)
    stern_plane_cmd_tv_radps: float = metric(
        'stern plane total variation / s (commanded)', 'deg/s', DEG)
    rudder_cmd_tv_radps: float = metric('rudder total variation / s (commanded)', 'deg/s', DEG)
    stern_plane_tv_steady_radps: float = metric(
        'stern plane total variation / s, steady tracking', 'deg/s', DEG)
    rudder_tv_steady_radps: float = metric(
        'rudder total variation / s, steady tracking', 'deg/s', DEG)
    propeller_sat_share: float = metric('propeller at a limit, whole run', '%', 100.0)
    propeller_sat_share_conv: float = metric('propeller at a limit after convergence', '%', 100.0)
    propeller_sat_burst_max_s: float = metric('propeller: longest burst at a limit', 's')
    propeller_rate_limited_share: float = metric('propeller at its rate limit', '%', 100.0)
    propeller_limit_returns: float = metric('propeller: returns to a limit', '')
    propeller_limit_cycle_share: float = metric('propeller in a limit cycle', '%', 100.0)
    stern_plane_sat_share: float = metric('stern plane at a limit, whole run', '%', 100.0)
    stern_plane_sat_share_conv: float = metric(
        'stern plane at a limit after convergence', '%', 100.0)
    stern_plane_sat_burst_max_s: float = metric('stern plane: longest burst at a limit', 's')
    stern_plane_rate_limited_share: float = metric('stern plane at its rate limit', '%', 100.0)
    stern_plane_limit_returns: float = metric('stern plane: returns to a limit', '')
    stern_plane_limit_cycle_share: float = metric('stern plane in a limit cycle', '%', 100.0)
    rudder_sat_share: float = metric('rudder at a limit, whole run', '%', 100.0)
    rudder_sat_share_conv: float = metric('rudder at a limit after convergence', '%', 100.0)
    rudder_sat_burst_max_s: float = metric('rudder: longest burst at a limit', 's')
    rudder_rate_limited_share: float = metric('rudder at its rate limit', '%', 100.0)
    rudder_limit_returns: float = metric('rudder: returns to a limit', '')
    rudder_limit_cycle_share: float = metric('rudder in a limit cycle', '%', 100.0)
    path_distance_mean_after_m: float = metric(
        'mean distance to the path after tracking_after_s', 'm')
    stern_plane_cmd_tv_after_radps: float = metric(
        'stern plane travel after the settle time (commanded)', 'deg/s', DEG)
    rudder_cmd_tv_after_radps: float = metric(
        'rudder travel after the settle time (commanded)', 'deg/s', DEG)
    stern_plane_tv_after_radps: float = metric(
        'stern plane travel after the settle time (actual)', 'deg/s', DEG)
    rudder_tv_after_radps: float = metric(
        'rudder travel after the settle time (actual)', 'deg/s', DEG)
    propeller_steps: float = metric('propeller steps (command change >= step), whole run', '')
    propeller_steps_after: float = metric('propeller steps after the settle time', '')
    propeller_sat_share_after: float = metric(
        'propeller at a limit after the settle time', '%', 100.0)
    stern_plane_sat_share_after: float = metric(
        'stern plane at a limit after the settle time', '%', 100.0)
    rudder_sat_share_after: float = metric('rudder at a limit after the settle time', '%', 100.0)
    propeller_rate_limited_share_after: float = metric(
        'propeller at its rate limit after the settle time', '%', 100.0)
    stern_plane_rate_limited_share_after: float = metric(
        'stern plane at its rate limit after the settle time', '%', 100.0)
    rudder_rate_limited_share_after: float = metric(
        'rudder at its rate limit after the settle time', '%', 100.0)
    judged_on_truth: float = metric('metrics of the truth (sensor model on)', '', better=None)
    missed_deadlines: float = metric('missed deadlines', '')
    steps: float = metric('plant steps', '', better=None)
    real_time_factor: float = metric('real-time factor', '', better=None)
    switches: list = field(default_factory=list)       # per switch: dicts
    line_segments: list = field(default_factory=list)  # per line segment: dicts
    notes: list = field(default_factory=list)          # what could not be computed
    bag_problems: list = field(default_factory=list)   # what the reader could not read

    def scalars(self):
        """{name: value} of the scalar metrics (everything but name and the lists)."""
        return {k: v for k, v in self.__dict__.items()
                if k not in ('name', 'switches', 'line_segments', 'notes', 'bag_problems')}


# (key, label, unit shown, factor SI -> shown, better) of each metric, from RunMetrics.
METRIC_TABLE = tuple((f.name, *f.metadata['table']) for f in fields(RunMetrics)
                     if 'table' in f.metadata)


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
