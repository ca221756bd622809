"""The paper's figures (Yao et al. 2019, Fig. 4-8) from recorded runs, methods overlaid.

Each `*_figure` function takes a list of RunData (auv_bag.bag_reader), draws one line per
run labelled with what the run is (the same colour for a run in every figure) and returns
the matplotlib Figure; `draw_all` saves them as PNG. Angles are drawn in degrees, rates in
deg/s, the propeller in rpm. Matplotlib with the Agg backend (no display).

Each figure is scaled to show what the text says about it: the errors (Fig. 5) have a
second column after the vehicles have settled on the path (the 20 m start offset would
hide the sub-metre differences); the angles of attack and sideslip (Fig. 6) are scaled
to the run after the start (at rest they are undefined and spike); the commands of
Fig. 7 are drawn over the actual actuator state, with the actuators' limits.

A run is named in the legends by what it is (`run_label`: the "method N: ..." part of
its runner.description, else its name and laws), and every time axis marks each run's
convergence time t_c with a dotted line and its value: the report's computation
(auv_eval.signal_stats.convergence_time, |P_e1| <= converge_band_m held converge_hold_s).
Fig. 8 has a panel of u_r - u_rd after the convergence, scaled to it: at full scale the
speed errors of the methods are hidden under the start.
"""

import math
import os

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

import numpy as np  # noqa: E402

from auv_eval.metrics import RPM, MetricSettings, format_value  # noqa: E402
from auv_eval.saturation import ACTUATOR_JOINTS, actuator_ranges  # noqa: E402
from auv_eval.signal_stats import align, convergence_time  # noqa: E402

DPI = 120
DEG = 180.0 / math.pi
START_SKIP = 10.0     # s: Fig. 6's scale ignores the first seconds (the start from rest)
FIGURES = (('fig4_path.png', 'path'), ('fig5_errors.png', 'errors'),
           ('fig6_estimates.png', 'estimates'), ('fig7_inputs.png', 'inputs'),
           ('fig8_speeds.png', 'speeds'))


def _colours(runs):
    cycle = plt.rcParams['axes.prop_cycle'].by_key()['color']
    return [cycle[i % len(cycle)] for i in range(len(runs))]


def run_label(run):
    """What a run is, for a legend: the part of its scenario's runner.description that
    names the method ("method 1: improved ILOS + BASMC" of "Yao et al. 2019, method 1:
    improved ILOS + BASMC, REMUS-100, ..."), else its name with its guidance and
    autopilot laws ("lawnmower (classic_ilos + pid)"), else its name."""
    description = run.parameter('runner', 'description', '') or ''
    for part in str(description).split(', '):
        if part.lower().startswith('method') and ':' in part:
            return part.strip()
    laws = [run.parameter(node, 'law') for node in ('guidance', 'autopilot')]
    if all(laws):
        return f'{run.name} ({laws[0]} + {laws[1]})'
    return run.name


def convergence_times(runs, settings=None):
    """Each run's convergence time t_c (s), as the report computes it
    (auv_eval.signal_stats.convergence_time of |P_e1| = sqrt(x_e^2 + y_e^2 + z_e^2) with the
    settings' band and hold); NaN for a run that never converges or has no errors."""
    settings = settings or MetricSettings()
    times = []
    for run in runs:
        if not run.has('path/errors', 'x_e'):
            times.append(math.nan)
            continue
        s = run.series['path/errors']
        norm = np.sqrt(np.asarray(s['x_e']) ** 2 + np.asarray(s['y_e']) ** 2
                       + np.asarray(s['z_e']) ** 2)
        times.append(convergence_time(s.t, norm, settings.converge_band_m,
                                      settings.converge_hold_s))
    return times


def _mark_convergence(axes, runs, colours, times, labelled):
    """A dotted vertical line at each run's t_c on every axis of `axes`; the values are
    written (as the report formats them) at the top of the axes in `labelled`."""
    for ax in axes:
        for run, colour, t_c in zip(runs, colours, times):
            if math.isnan(t_c):
                continue
            ax.axvline(t_c, color=colour, ls=':', lw=1.2, gid=f'convergence {run.name}')
            if ax in labelled:
                ax.text(t_c, 0.98, f' t_c = {format_value(t_c)} s', color=colour,
                        fontsize=7, va='top', ha='left', rotation=90,
                        transform=ax.get_xaxis_transform())


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _no_data(ax, what):
    ax.text(0.5, 0.5, f'no {what} in the bags', ha='center', va='center',
            transform=ax.transAxes, color='grey')


def _plot_field(ax, runs, colours, topic, name, scale=1.0, style='-', label_suffix='',
                lw=1.2):
    """One line per run of topic/name against time; returns how many were drawn."""
    drawn = 0
    for run, colour in zip(runs, colours):
        if run.has(topic, name):
            s = run.series[topic]
            ax.plot(s.t, s[name] * scale, style, color=colour, lw=lw,
                    label=f'{run_label(run)}{label_suffix}')
            drawn += 1
    return drawn


def _finish(ax, ylabel, drawn, what):
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if drawn:
        ax.legend(fontsize=7, loc='best')
    else:
        _no_data(ax, what)


def path_figure(runs):
    """Fig. 4: the desired path and each track in 3-D and in three projections."""
    colours = _colours(runs)
    fig = plt.figure(figsize=(11, 8.5))
    ax3 = fig.add_subplot(2, 2, 1, projection='3d')
    ax_xy = fig.add_subplot(2, 2, 2)
    ax_xz = fig.add_subplot(2, 2, 3)
    ax_yz = fig.add_subplot(2, 2, 4)
    desired = next((r.path_points for r in runs if len(r.path_points)), None)
    if desired is not None:
        ax3.plot(desired[:, 0], desired[:, 1], desired[:, 2], 'k--', lw=1, label='desired')
        ax_xy.plot(desired[:, 1], desired[:, 0], 'k--', lw=1, label='desired')
        ax_xz.plot(desired[:, 0], desired[:, 2], 'k--', lw=1, label='desired')
        ax_yz.plot(desired[:, 1], desired[:, 2], 'k--', lw=1, label='desired')
    for run, colour in zip(runs, colours):
        if not run.has('odometry', 'x'):
            continue
        o = run.series['odometry']
        ax3.plot(o['x'], o['y'], o['z'], color=colour, lw=1.2, label=run_label(run))
        ax_xy.plot(o['y'], o['x'], color=colour, lw=1.2, label=run_label(run))
        ax_xz.plot(o['x'], o['z'], color=colour, lw=1.2, label=run_label(run))
        ax_yz.plot(o['y'], o['z'], color=colour, lw=1.2, label=run_label(run))
    ax3.set_xlabel('xi north (m)')
    ax3.set_ylabel('eta east (m)')
    ax3.set_zlabel('zeta depth (m)')
    ax3.invert_zaxis()
    ax3.set_title('3-D path (NED, depth down)')
    ax_xy.set_xlabel('eta east (m)')
    ax_xy.set_ylabel('xi north (m)')
    ax_xy.set_title('horizontal projection')
    ax_xy.set_aspect('equal', adjustable='datalim')
    for ax, xl, title in ((ax_xz, 'xi north (m)', 'vertical projection xi-zeta'),
                          (ax_yz, 'eta east (m)', 'vertical projection eta-zeta')):
        ax.set_xlabel(xl)
        ax.set_ylabel('zeta depth (m)')
        ax.invert_yaxis()
        ax.set_title(title)
    for ax in (ax3, ax_xy, ax_xz, ax_yz):
        ax.legend(fontsize=7, loc='best')
    for ax in (ax_xy, ax_xz, ax_yz):
        ax.grid(True, alpha=0.3)
    fig.suptitle('Fig. 4: desired path and vehicle tracks')
    fig.tight_layout()
    return fig


def _scale_to(ax, runs, topic, name, scale, t_from, margin=0.1):
    """Set the y limits of `ax` to the samples of topic/name at t >= t_from (all runs)."""
    values = []
    for run in runs:
        if run.has(topic, name):
            s = run.series[topic]
            keep = np.asarray(s.t) >= t_from
            values.append(np.asarray(s[name])[keep] * scale)
    values = np.concatenate(values) if values else np.zeros(0)
    values = values[np.isfinite(values)]
    if values.size:
        low, high = float(values.min()), float(values.max())
        pad = max(margin * (high - low), 1e-3)
        ax.set_ylim(low - pad, high + pad)


def settled_time(runs, settings=None):
    """The latest over the runs of their convergence times (`convergence_times`), at most
    half of the longest run (a run that never converges counts as half of its length);
    0 without errors."""
    latest, end = 0.0, 0.0
    for run, t_c in zip(runs, convergence_times(runs, settings)):
        if not run.has('path/errors', 'x_e'):
            continue
        t_end = float(run.series['path/errors'].t[-1])
        end = max(end, t_end)
        latest = max(latest, 0.5 * t_end if math.isnan(t_c) else t_c)
    return min(latest, 0.5 * end)


def errors_figure(runs, settings=None):
    """Fig. 5: position errors x_e, y_e, z_e (m) and attitude errors theta_e, psi_e (deg):
    the whole run on the left, on the right from `settled_time` on, scaled to it; each
    run's convergence time marked on the left."""
    settings = settings or MetricSettings()
    colours = _colours(runs)
    times = convergence_times(runs, settings)
    fig, axes = plt.subplots(5, 2, figsize=(13, 11), sharex='col',
                             gridspec_kw={'width_ratios': [1, 1.4]})
    rows = (('x_e', 'x_e (m)', 1.0), ('y_e', 'y_e (m)', 1.0), ('z_e', 'z_e (m)', 1.0),
            ('theta_e', 'theta_e^B (deg)', DEG), ('psi_e', 'psi_e^B (deg)', DEG))
    t_settled = settled_time(runs, settings)
    t_end = max((float(r.series['path/errors'].t[-1]) for r in runs
                 if r.has('path/errors', 'x_e')), default=1.0)
    for i, ((ax, zoom), (name, label, scale)) in enumerate(zip(axes, rows)):
        drawn = _plot_field(ax, runs, colours, 'path/errors', name, scale)
        _finish(ax, label, drawn, f'path/errors {name}')
        ax.axvspan(t_settled, t_end, color='grey', alpha=0.1, lw=0)
        ax.set_xlim(0.0, t_end)
        drawn = _plot_field(zoom, runs, colours, 'path/errors', name, scale)
        _finish(zoom, label, drawn, f'path/errors {name}')
        zoom.set_xlim(t_settled, t_end)
        _scale_to(zoom, runs, 'path/errors', name, scale, t_settled)
        zoom.axhline(0.0, color='k', lw=0.6)
        if i:  # one legend, top right
            for a in (ax, zoom):
                if a.get_legend() is not None:
                    a.get_legend().remove()
        elif ax.get_legend() is not None:
            ax.get_legend().remove()
    _mark_convergence(axes[:, 0], runs, colours, times, labelled=(axes[0, 0],))
    axes[0, 0].set_title('whole run (dotted: each run\'s convergence time t_c; '
                         'shaded: the right column)', fontsize=9)
    axes[0, 1].set_title(f'after convergence (|P_e1| <= {settings.converge_band_m:g} m held '
                         f'{settings.converge_hold_s:g} s, every run: t >= {t_settled:.0f} s), '
                         'scaled to it', fontsize=9)
    axes[-1, 0].set_xlabel('t (s)')
    axes[-1, 1].set_xlabel('t (s)')
    fig.suptitle('Fig. 5: position and attitude errors in {SF}')
    fig.tight_layout()
    return fig


def estimates_figure(runs):
    """Fig. 6: true alpha, beta (solid) and the estimates alpha_hat, beta_hat (dashed), deg."""
    colours = _colours(runs)
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for ax, (true, est, label) in zip(axes, (('alpha', 'alpha_hat', 'alpha (deg)'),
                                             ('beta', 'beta_hat', 'beta (deg)'))):
        drawn = _plot_field(ax, runs, colours, 'truth/state', true, DEG, '-',
                            f' {true} (true)')
        drawn += _plot_field(ax, runs, colours, 'guidance/internals', est, DEG, '--',
                             f' {est}')
        _finish(ax, label, drawn, f'{true} / {est}')
        # At rest (t = 0) the angles are atan of 0/0: scale to the run after the start.
        _scale_to(ax, runs, 'truth/state', true, DEG, START_SKIP, margin=0.3)
        ax.axhline(0.0, color='k', lw=0.6)
    axes[-1].set_xlabel('t (s)')
    fig.suptitle('Fig. 6: angle of attack and sideslip, true and estimated '
                 f'(scaled to t >= {START_SKIP:g} s: at rest the angles are undefined)')
    fig.tight_layout()
    return fig


def _limits(runs):
    """{joint: (lower, upper)} of the actuators' ranges the runs recorded (the first run
    whose scenario has them; auv_eval.saturation.actuator_ranges), {} without one."""
    for run in runs:
        ranges = actuator_ranges(run)
        if ranges is not None:
            return {j: ranges.of_joint(j)[:2] for j in ACTUATOR_JOINTS}
    return {}


def inputs_figure(runs):
    """Fig. 7: propeller speed (rpm), stern plane and rudder (deg): the actual state
    (broad, pale) under the command (thin, dark, drawn on top), and the limits."""
    colours = _colours(runs)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8.5), sharex=True)
    rows = (('propeller', 'propeller n (rpm)', RPM), ('stern_plane', 'stern plane (deg)', DEG),
            ('rudder', 'rudder (deg)', DEG))
    limits = _limits(runs)
    for ax, (name, label, scale) in zip(axes, rows):
        drawn = 0
        for run, colour in zip(runs, colours):
            if run.has('actuator_state', name):
                s = run.series['actuator_state']
                ax.plot(s.t, s[name] * scale, '-', color=colour, lw=3.0, alpha=0.3,
                        label=f'{run_label(run)} actual')
                drawn += 1
        for run, colour in zip(runs, colours):
            if run.has('actuator_cmd', name):
                s = run.series['actuator_cmd']
                ax.plot(s.t, s[name] * scale, '-', color=colour, lw=0.7,
                        label=f'{run_label(run)} commanded')
                drawn += 1
        if name in limits:
            for value in limits[name]:
                if value != 0.0 or name != 'propeller':
                    ax.axhline(value * scale, color='firebrick', lw=0.9, ls='--')
            ax.text(1.0, limits[name][1] * scale, ' limit', color='firebrick', fontsize=7,
                    va='center', ha='left', transform=ax.get_yaxis_transform())
        _finish(ax, label, drawn, name)
        if ax is not axes[0] and ax.get_legend() is not None:
            ax.get_legend().remove()  # one legend, in the top panel
    axes[-1].set_xlabel('t (s)')
    fig.suptitle('Fig. 7: control inputs: command (thin) over the actual state (broad); '
                 'dashed: limits')
    fig.tight_layout()
    return fig


def _sog(run):
    o = run.series['odometry']
    return o.t, np.sqrt(o['u'] ** 2 + o['v'] ** 2 + o['w'] ** 2)


def _speed_error(run):
    """(t, u_r - u_rd) on the instants water_velocity and guidance/reference share; None
    without both."""
    if not (run.has('water_velocity', 'u_r') and run.has('guidance/reference', 'u_rd')):
        return None
    w, ref = run.series['water_velocity'], run.series['guidance/reference']
    iw, ir = align(w, ref)
    return np.asarray(w.t)[iw], np.asarray(w['u_r'])[iw] - np.asarray(ref['u_rd'])[ir]


def speeds_figure(runs, settings=None):
    """Fig. 8: u_r vs u_rd, u_r - u_rd after the convergence (scaled to it), u_F vs speed
    over ground (m/s); q vs q_d, r vs r_d (deg/s); each run's convergence time marked."""
    colours = _colours(runs)
    times = convergence_times(runs, settings)
    t_settled = settled_time(runs, settings)
    fig, axes = plt.subplots(5, 1, figsize=(10, 12.5), sharex=True)
    ax = axes[0]
    drawn = _plot_field(ax, runs, colours, 'water_velocity', 'u_r', 1.0, '-', ' u_r')
    drawn += _plot_field(ax, runs, colours, 'guidance/reference', 'u_rd', 1.0, '--', ' u_rd')
    _finish(ax, 'u_r, u_rd (m/s)', drawn, 'u_r / u_rd')
    ax = axes[1]
    drawn, after = 0, []
    for run, colour in zip(runs, colours):
        speed_error = _speed_error(run)
        if speed_error is None:
            continue
        t, e = speed_error
        ax.plot(t, e, '-', color=colour, lw=1.0, label=f'{run_label(run)} u_r - u_rd')
        after.append(e[(t >= t_settled) & np.isfinite(e)])
        drawn += 1
    _finish(ax, 'u_r - u_rd (m/s)', drawn, 'u_r - u_rd')
    after = np.concatenate(after) if after else np.zeros(0)
    if after.size:  # scaled to the run after the convergence, not to the start
        low, high = float(after.min()), float(after.max())
        pad = max(0.1 * (high - low), 1e-3)
        ax.set_ylim(low - pad, high + pad)
    ax.axhline(0.0, color='k', lw=0.6)
    ax.set_title(f'u_r - u_rd scaled to t >= {t_settled:.0f} s (every run converged)',
                 fontsize=9)
    ax = axes[2]
    drawn = _plot_field(ax, runs, colours, 'path/errors', 'u_F', 1.0, '-', ' u_F')
    for run, colour in zip(runs, colours):
        if run.has('odometry', 'u'):
            t, sog = _sog(run)
            ax.plot(t, sog, '--', color=colour, lw=1.2,
                    label=f'{run_label(run)} speed over ground')
            drawn += 1
    _finish(ax, 'u_F, |v| (m/s)', drawn, 'u_F / speed over ground')
    for ax, (rate, ref) in zip(axes[3:], (('q', 'q_d'), ('r', 'r_d'))):
        drawn = _plot_field(ax, runs, colours, 'odometry', rate, DEG, '-', f' {rate}')
        drawn += _plot_field(ax, runs, colours, 'autopilot/internals', ref, DEG, '--',
                             f' {ref}')
        _finish(ax, f'{rate}, {ref} (deg/s)', drawn, f'{rate} / {ref}')
    _mark_convergence(axes, runs, colours, times, labelled=(axes[0],))
    axes[-1].set_xlabel('t (s)')
    fig.suptitle('Fig. 8: speeds and angular rates with their references '
                 '(dotted: convergence times)')
    fig.tight_layout()
    return fig


BUILD = {'path': path_figure, 'errors': errors_figure, 'estimates': estimates_figure,
         'inputs': inputs_figure, 'speeds': speeds_figure}
TIMED = ('errors', 'speeds')  # the figures that mark the convergence (take the settings)


def build(kind, runs, settings=None):
    """The matplotlib Figure of `kind` (a key of BUILD) for `runs`."""
    return BUILD[kind](runs, settings) if kind in TIMED else BUILD[kind](runs)


def draw_all(runs, out_dir, settings=None):
    """Every figure into out_dir as PNG (DPI); returns [(file name, path)]. `settings`:
    the report's MetricSettings (the convergence band and hold), None for the defaults."""
    if not runs:
        raise ValueError('draw_all: no runs to draw')
    os.makedirs(out_dir, exist_ok=True)
    return [(name, _save(build(kind, runs, settings), os.path.join(out_dir, name)))
            for name, kind in FIGURES]
