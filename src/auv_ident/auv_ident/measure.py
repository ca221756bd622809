"""What the manoeuvres measured, per speed: turn radius, vertical radius, climb, dive.

Pure numpy, no ROS. The figures come from the recorded track itself, at steady state,
not from the fitted model (in a model whose terms all scale with u^2 the radius cannot
change with the speed; a real vehicle's does):

- turn radius at a speed: each full-rudder circle flown at it (auv_ident.schedule,
  measure 'turn'), over its last `window` s (steady yaw rate): R = mean(sqrt(u_r^2 +
  v_r^2)) / mean(|r|), the radius relative to the water; the mean of both sides;
- climb and dive: the full stern-plane steps ('climb', 'dive'), the flight-path
  elevation of the track over their last 3 `window` s, atan2(-dz, horizontal distance);
- vertical radius: in those steps, from their start to the instant the elevation first
  reaches its steady value (the pull into the climb or dive), the smallest
  |ds / dgamma| = U / |dgamma/dt| of the track (gamma its elevation, smoothed over 1 s);
  the larger of the climb's and the dive's (the one either direction holds).

`table(runs, window)` gives, of [(Samples, flown)], {speeds, turn_radius,
vertical_radius, climb_deg, dive_deg, rpm, unsettled} (lists, NaN where no manoeuvre
settled), the `maneuvering.*` block
that identify writes into the vehicle file; `measured_limits(table, speed)` interpolates
it at a speed (the feasibility check's figures at the speed asked); `replay(samples,
maneuvers)` recovers what was flown from a recording (the schedule is a pure function
of the instants it saw).
"""

import math

import numpy as np
import yaml

from auv_ident.schedule import Abort
# The table's reader is the path node's too (auv_path.measured); its names are this
# module's as before.
from auv_path.measured import (KEYS, PREFIX, MeasuredLimits,  # noqa: F401
                               measured_limits, read_table)


def _span(samples, start, end):
    return (samples.t >= start) & (samples.t <= end)


def turn_radius(samples, flown, window):
    """Mean over `flown` (full-rudder circles) of U / |r| over each one's last `window` s."""
    radii = []
    for f in flown:
        k = _span(samples, f.end - window, f.end)
        speed = np.hypot(samples.nu_r[k, 0], samples.nu_r[k, 1]).mean()
        radii.append(speed / np.abs(samples.nu_r[k, 5]).mean())
    return float(np.mean(radii)) if radii else math.nan


def elevation(samples, start, end):
    """Flight-path elevation of the track between `start` and `end` (rad, up > 0)."""
    k = np.flatnonzero(_span(samples, start, end))
    (x0, y0, z0), (x1, y1, z1) = samples.eta[k[0], :3], samples.eta[k[-1], :3]
    return float(math.atan2(-(z1 - z0), math.hypot(x1 - x0, y1 - y0)))


def vertical_radius(samples, f, steady):
    """The smallest U / |dgamma/dt| of the track of step `f` until its elevation first
    reaches `steady` (rad)."""
    k = _span(samples, f.start, f.end)
    t, xyz = samples.t[k], samples.eta[k, :3]
    if len(t) < 5:
        return math.nan
    vel = np.gradient(xyz, t, axis=0)
    horizontal = np.hypot(vel[:, 0], vel[:, 1])
    n = max(1, int(round(1.0 / float(np.median(np.diff(t))))))
    gamma = np.convolve(np.arctan2(-vel[:, 2], horizontal), np.ones(n) / n, mode='same')
    reached = np.flatnonzero(np.abs(gamma) >= abs(steady))
    stop = reached[0] + 1 if len(reached) else len(t)
    rate = np.abs(np.gradient(gamma, t))[n:max(stop, n + 1)]
    speed = np.hypot(horizontal, vel[:, 2])[n:max(stop, n + 1)]
    return float(np.min(speed / np.maximum(rate, 1e-9))) if len(rate) else math.nan


def _at_speed(runs, speed, window):
    """(turn radius, vertical radius, climb deg, dive deg) measured at `speed` in `runs`
    [(Samples, flown)] (the turn radius the mean of every full-rudder circle's, the
    others the last settled step's)."""
    radii, figures, vertical = [], {'climb': math.nan, 'dive': math.nan}, {}
    for samples, flown in runs:
        here = [f for f in flown if f.speed == speed and f.settled]
        turns = [f for f in here if f.measure == 'turn']
        if turns:
            radii.append(turn_radius(samples, turns, window))
        for what, sign in (('climb', 1.0), ('dive', -1.0)):
            steps = [f for f in here if f.measure == what]
            if steps:
                gamma = elevation(samples, steps[-1].end - 3.0 * window, steps[-1].end)
                figures[what] = math.degrees(sign * gamma)
                vertical[what] = vertical_radius(samples, steps[-1], gamma)
    return (float(np.mean(radii)) if radii else math.nan,
            max(vertical.values()) if len(vertical) == 2 else math.nan,
            figures['climb'], figures['dive'])


def table(runs, window):
    """{speeds, turn_radius, vertical_radius, climb_deg, dive_deg: lists per speed
    (NaN where its manoeuvre did not settle), rpm: the rpm the trim pass gave each speed
    (what the mission flies it at), unsettled: the names of the manoeuvres whose
    response did not settle, with why} of `runs` [(Samples, flown)]; `window` the
    plan's steady_time."""
    flown = [f for _, run in runs for f in run]
    speeds = sorted({f.speed for f in flown if f.measure in ('turn', 'climb', 'dive')})
    rows = [_at_speed(runs, s, window) for s in speeds]
    out = {'speeds': [float(s) for s in speeds]}
    for j, key in enumerate(KEYS[1:]):
        out[key] = [round(float(row[j]), 4) for row in rows]
    out['rpm'] = [round(float(next(f.rpm for f in flown if f.speed == s)), 1) for s in speeds]
    out['unsettled'] = [f'{f.name}: {f.note}' for f in flown if not f.settled]
    return out


def table_lines(figures):
    """The comment block of the vehicle file holding `figures` (read_table reads it)."""
    lines = ['# Measured on the manoeuvres at each speed (auv_ident.measure; radii m, '
             'climb and dive deg):']
    for key in (k for k in (*KEYS, 'rpm', 'unsettled') if k in figures):
        text = yaml.safe_dump(figures[key], default_flow_style=True, width=10**6).strip()
        lines.append(f'{PREFIX}{key}: {text}')
    return lines


def replay(samples, maneuvers):
    """The Flown list of `maneuvers` (a fresh auv_ident.schedule.Maneuvers of the plan
    flown) fed the recorded instants, as the maneuvers node fed it; up to an abort, if
    the recording had one."""
    for k in range(len(samples)):
        try:
            maneuvers.command(samples.t[k], samples.eta[k], samples.nu_r[k])
        except Abort:
            break
        if maneuvers.done:
            break
    return maneuvers.flown
