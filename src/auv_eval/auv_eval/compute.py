"""The metrics of a path-following run computed from its recorded time series alone:
compute_metrics, topic by topic, and the run they judge (truth_view).

Pure numpy: the input is a `RunData` (auv_bag.bag_reader; anything with ``.name``,
``.series`` {topic: Series with .stamp_ns, .t, .values} and ``.has(topic, field)``), the
output an auv_eval.metrics.RunMetrics. The definitions are those of auv_eval.metrics'
docstring and docs/compare.md.
"""

import copy
import math

import numpy as np

from auv_common.propeller import rpm_to_rad_s
from auv_eval.metrics import DEFAULT_SETTINGS, NAN, RunMetrics
from auv_eval.saturation import (ACTUATOR_JOINTS, actuator_ranges, burst_durations,
                                 limit_bursts, limit_cycle_share, limit_flags, limit_returns,
                                 rate_limited_share)
from auv_eval.signal_stats import (align, convergence_time, max_abs, mean,
                                   overshoot_after_switch, rms, settling_time,
                                   steady_tracking_mask, step_count, switch_indices,
                                   total_variation_rate, total_variation_rate_on, zoh_integral)
from auv_path.error_model import tracking_errors

POSE_FIELDS = ('x', 'y', 'z', 'theta_F', 'psi_F')             # of the target message
ERROR_FIELDS = ('x_e', 'y_e', 'z_e', 'theta_e', 'psi_e')      # of path/errors


def compute_metrics(run, settings=DEFAULT_SETTINGS, ranges=None):
    """RunMetrics of `run` (RunData); everything a bag lacks is NaN with a note.
    `ranges`: the ActuatorRanges of the run (None: from the scenario the run recorded)."""
    m = RunMetrics(name=run.name, bag_problems=list(getattr(run, 'problems', [])))
    run = truth_view(run, m.notes)
    m.judged_on_truth = float(run.has('truth/odometry'))
    if run.has('path/errors', 'y_e'):
        _path_error_metrics(run, m, settings)
    else:
        m.notes.append('no path/errors: no error metrics')
    _speed_and_estimate_metrics(run, m)
    _fin_metrics(run, m, settings)
    _saturation_metrics(run, m, settings, ranges)
    _activity_metrics(run, m, settings)
    if run.has('wrench_cmd', 'X_tau'):
        w = run.series['wrench_cmd']
        m.x_tau_abs_integral_ns = zoh_integral(w.t, np.abs(w['X_tau']))
    else:
        m.notes.append('no wrench_cmd: no thrust integral')
    if run.has('plant/status'):
        status = run.series['plant/status']
        for key in ('missed_deadlines', 'steps', 'real_time_factor'):
            if key in status:
                setattr(m, key, float(status[key][-1]))
    else:
        m.notes.append('no plant/status: missed deadlines unknown')
    return m


def truth_view(run, notes=None):
    """The run the metrics judge: `run` itself, or, when it has truth/odometry (the
    plant's sensor model was on), a shallow copy whose odometry and water_velocity are
    truth/odometry and truth/water_velocity and whose path/errors x_e, y_e, z_e, theta_e,
    psi_e are those of the true pose relative to the target message (tracking_errors, the
    path node's definition), on the instants all three have. `notes` gets a line when the
    target lacks its pose (the measured errors are kept then)."""
    if not run.has('truth/odometry'):
        return run
    view = copy.copy(run)
    view.series = dict(run.series)
    view.series['odometry'] = run.series['truth/odometry']
    if run.has('truth/water_velocity'):
        view.series['water_velocity'] = run.series['truth/water_velocity']
    if not run.has('path/errors'):
        return view
    if not all(run.has('target', f) for f in POSE_FIELDS):
        if notes is not None:
            notes.append('target lacks its pose: the errors are the measured ones')
        return view
    view.series['path/errors'] = _true_errors(run)
    return view


def _true_errors(run):
    """path/errors with x_e .. psi_e those of truth/odometry relative to the target, on
    the stamps path/errors, target and truth/odometry have in common."""
    errors, target, truth = (run.series[k] for k in ('path/errors', 'target',
                                                     'truth/odometry'))
    common = np.intersect1d(np.intersect1d(errors.stamp_ns, target.stamp_ns),
                            truth.stamp_ns)
    ie = np.searchsorted(errors.stamp_ns, common)
    it = np.searchsorted(target.stamp_ns, common)
    io = np.searchsorted(truth.stamp_ns, common)
    values = {k: np.asarray(v)[ie] for k, v in errors.values.items()}
    true_errors = np.array([tracking_errors(
        [truth[f][j] for f in ('x', 'y', 'z', 'phi', 'theta', 'psi')],
        (target['x'][i], target['y'][i], target['z'][i]), target['theta_F'][i],
        target['psi_F'][i]) for i, j in zip(it, io)], dtype=float).reshape(-1, 5)
    for n, name in enumerate(ERROR_FIELDS):
        values[name] = true_errors[:, n]
    rates = {k: np.asarray(v)[ie] for k, v in errors.rates.items()}
    return type(errors)(common.astype(np.int64), values, rates)


# --- path/errors ---
def _path_error_metrics(run, m, settings):
    """The error, convergence, switch and steady line metrics of path/errors."""
    errors = run.get('path/errors')
    t = errors.t
    y_e, z_e = errors['y_e'], errors['z_e']
    m.samples = len(errors)
    m.duration_s = float(t[-1] - t[0]) if t.size else NAN
    if 's' in errors and 'path_length' in errors and errors['path_length'][-1] > 0:
        m.path_fraction = float(errors['s'][-1] / errors['path_length'][-1])
    conv = _error_metrics(m, errors, settings)
    cross = np.sqrt(y_e ** 2 + z_e ** 2)
    m.path_distance_mean_after_m = mean(cross[t >= settings.tracking_after_s])
    _switch_metrics(m, errors, cross, settings)
    flags = _line_segment_flags(run, errors, settings) if 'segment' in errors else None
    if flags is None:
        m.notes.append('no q_F/r_F (target or guidance/reference): no steady line errors')
        return
    _steady_line_metrics(m, errors, conv, flags, settings)


def _error_metrics(m, errors, settings):
    """RMS and max of x_e, y_e, z_e over the whole run and after convergence, and the
    convergence time; returns the samples after convergence (a mask)."""
    t = errors.t
    x_e, y_e, z_e = errors['x_e'], errors['y_e'], errors['z_e']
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
    return conv


def _switch_metrics(m, errors, cross, settings):
    """Settling times from the start and after each segment switch, the overshoot of
    |y_e| and |z_e| after each switch (m.switches) and their maxima."""
    t, y_e, z_e = errors.t, errors['y_e'], errors['z_e']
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


def _steady_line_metrics(m, errors, conv, flags, settings):
    """Mean and max |y_e|, |z_e| over the last steady_fraction of each line segment,
    after convergence (m.line_segments), and over the lines."""
    t, y_e, z_e = errors.t, errors['y_e'], errors['z_e']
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


# --- Speeds and estimates ---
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


def _speed_and_estimate_metrics(run, m):
    """The speed error, the target speed error and the errors of the guidance's
    estimates alpha_hat, beta_hat, after convergence."""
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


# --- Actuators ---
def _fin_metrics(run, m, settings):
    """RMS and total variation per second of the actual fins (whole run and in steady
    tracking), of the commanded fins, and the mean |propeller speed|."""
    act = run.series['actuator_state'] if run.has('actuator_state') else None
    for joint in ('stern_plane', 'rudder'):
        if run.has('actuator_state', joint):
            setattr(m, f'{joint}_rms_rad', rms(act[joint]))
            setattr(m, f'{joint}_tv_radps', total_variation_rate(act.t, act[joint]))
    if run.has('actuator_state', 'propeller'):
        m.propeller_mean_radps = mean(np.abs(act['propeller']))
    if act is None:
        m.notes.append('no actuator_state: no actual fin/propeller metrics')
    for joint in ('stern_plane', 'rudder'):
        if run.has('actuator_cmd', joint):
            cmd = run.series['actuator_cmd']
            setattr(m, f'{joint}_cmd_tv_radps', total_variation_rate(cmd.t, cmd[joint]))
    if act is not None and m.switches is not None:
        keep = steady_tracking_mask(act.t, m.t_converge_s, [sw['t_s'] for sw in m.switches],
                                    settings.switch_transient_s)
        for joint in ('stern_plane', 'rudder'):
            if joint in act:
                setattr(m, f'{joint}_tv_steady_radps',
                        total_variation_rate_on(act.t, act[joint], keep))


def _saturation_metrics(run, m, settings, ranges):
    """The saturation metrics of each actuator (see auv_eval.metrics' docstring)."""
    if ranges is None:
        ranges = actuator_ranges(run)
    if ranges is None:
        m.notes.append('the scenario lacks the actuator limits (plant vehicle.*, autopilot '
                       'actuators.reverse_thrust): no saturation metrics')
        return
    if not run.has('actuator_cmd'):
        m.notes.append('no actuator_cmd: no saturation metrics')
    act = run.series['actuator_state'] if run.has('actuator_state') else None
    after = settings.activity_after_s
    for joint in ACTUATOR_JOINTS:
        lower, upper, rate = ranges.of_joint(joint)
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
        late = t >= after
        bursts = limit_bursts(flags)
        returns = limit_returns(t, x, bursts, lower, upper, settings.limit_cycle_depth,
                                settings.limit_cycle_window_s)
        setattr(m, f'{joint}_sat_share', float(np.mean(at_limit)))
        setattr(m, f'{joint}_sat_share_conv',
                float(np.mean(at_limit[conv])) if conv.any() else NAN)
        setattr(m, f'{joint}_sat_share_after',
                float(np.mean(at_limit[late])) if late.any() else NAN)
        setattr(m, f'{joint}_sat_burst_max_s', max(burst_durations(t, bursts), default=0.0))
        setattr(m, f'{joint}_limit_returns', float(len(returns)))
        setattr(m, f'{joint}_limit_cycle_share', limit_cycle_share(
            t, bursts, returns, settings.limit_cycle_min_returns))


def _activity_metrics(run, m, settings):
    """Fin travel after activity_after_s and the propeller steps (auv_eval.metrics'
    docstring)."""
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
        step = rpm_to_rad_s(settings.prop_step_rpm)
        m.propeller_steps = float(step_count(cmd['propeller'], step))
        late = cmd.t >= after
        m.propeller_steps_after = float(step_count(cmd['propeller'][late], step))
