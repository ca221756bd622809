"""The waypoint path fitted to the vehicle (`path.fit_to_vehicle`): pure Python, no ROS.

`fit_path(values, limits)` makes the path of the node's parameters (auv_path.
waypoint_path) flyable for the described vehicle, whose ManeuverLimits come from
auv_path.feasibility (the steady states of its vehicle.* description at u_rd, or the
measured table, over ground in the mission's current: auv_path.parameters.
mission_current), with a margin m =
`path.fit_margin` >= 1: every radius at least m times the smallest the vehicle holds,
every climb and dive at most 1/m of the steepest. The margin leaves fin for the
feedback: the paper's path (10 m fillets, 17.7 deg helix) keeps m = 1.5 for the
REMUS-100 (6.59 m, 26.8 deg).

What it may change, in this order, and only where the path asks for more:
1. a line leg steeper than allowed: its end waypoint moves along the leg's azimuth, so
   that the leg keeps its depth change at the allowed slope; the waypoints after it move
   with it (the rest of the path keeps its shape);
2. a helix steeper or tighter than allowed: path.helix.radius grows (only for a whole
   number of turns, which ends on its second waypoint at any radius);
3. corners and junctions tighter than allowed: path.fillet_radius grows to m times the
   larger of the two radii (a tilted corner turns in both planes; a radius the
   description does not bound, inf, is left out and said so);
4. line legs too short for the fillets of that radius at both their ends (the setbacks
   R tan(delta/2) of the corners between lines): the leg's end waypoint moves along the
   leg until the leg holds both, the waypoints after it with it (the corners keep their
   angles, the rest of the path its shape); where a leg still has no room (a helix-line
   junction), the fillet radius is the largest the legs hold (bisection on the
   construction), and the change says so.
A path the vehicle already flies is returned as it is (the same parameters, the same
numbers). Each change is one sentence naming the segment by its waypoints, what it
asked and what the fitted path asks there.
"""

import math
import re

import numpy as np

from auv_common.params import ConfigError
from auv_path.feasibility import check_path, over_ground, segment_demands
from auv_path.waypoint_path import path_from_parameters


def check_margin(margin):
    """path.fit_margin as a float >= 1; ConfigError otherwise."""
    if isinstance(margin, bool) or not (isinstance(margin, (int, float))
                                        and math.isfinite(margin) and margin >= 1.0):
        raise ConfigError(f'path.fit_margin: must be a finite number >= 1, got {margin!r}')
    return float(margin)


def fit_limits(limits, current, margin):
    """The limits a fitted path keeps: over ground (auv_path.feasibility.over_ground),
    radii times `margin`, climb and dive divided by it."""
    ground = over_ground(limits, current)
    return ground._replace(turn_radius=margin * ground.turn_radius,
                           pitch_radius=margin * ground.pitch_radius,
                           climb=ground.climb / margin, dive=ground.dive / margin)


def _point(p):
    return '(' + ', '.join(f'{v:.6g}' for v in p) + ')'


def _steep_lines(values, allowed):
    """Waypoints with every too-steep line leg laid down to the allowed slope; (flat
    waypoints, [sentence per moved leg])."""
    given = np.asarray(values['path.waypoints'], dtype=float).reshape(-1, 3)
    points = given.copy()
    notes = []
    for i, kind in enumerate(values['path.segment_types']):
        if kind != 'line':
            continue
        d = points[i + 1] - points[i]
        h = math.hypot(d[0], d[1])
        if h <= 0.0:
            continue        # vertical: build_path refuses it with its own message
        slope = math.atan2(-d[2], h)              # + climbs (z is down)
        limit = allowed.climb if slope > 0.0 else allowed.dive
        if abs(slope) <= limit + 1e-12:
            continue
        shift = (abs(d[2]) / math.tan(limit) - h) * np.array([d[0] / h, d[1] / h, 0.0])
        notes.append(
            f'line from waypoint {i + 1} to waypoint {i + 2} {"climbs" if slope > 0 else "dives"}'
            f' at {math.degrees(abs(slope)):.1f} deg: '
            f'{_move_end(points, i, shift, given, f", to {math.degrees(limit):.1f} deg")}')
    return [float(v) for v in points.reshape(-1)], notes


def _move_end(points, i, shift, given, what=''):
    """Moves the end waypoint of leg i and every later one by `shift` (in place, the
    rest of the path keeps its shape); the sentence saying so, from where the waypoint
    was as `given` (an earlier move may have moved it already) to where it is now."""
    points[i + 1:] += shift
    after = len(points) - i - 2
    return (f'waypoint {i + 2} moved {float(np.linalg.norm(shift)):.2f} m along the leg, '
            f'{_point(given[i + 1])} -> {_point(points[i + 1])}{what}'
            + (f' (the {after} waypoint{"s" if after > 1 else ""} after it with it)'
               if after else ''))


def _helix_radius(values, allowed):
    """path.helix.radius for helix legs that climb, dive or turn beyond the allowed
    limits (None: keep it); the radius for a whole number of turns only."""
    if 'helix' not in values['path.segment_types']:
        return None
    radius, pitch = values['path.helix.radius'], values['path.helix.pitch']
    rise = abs(pitch) / (2.0 * math.pi)
    limit = allowed.dive if pitch > 0.0 else allowed.climb
    needed = max(rise / math.tan(limit), allowed.turn_radius)  # (R^2 + c^2)/R >= R
    if radius >= needed - 1e-12:
        return None
    turns = values['path.helix.turns']
    if abs(turns - round(turns)) > 1e-9:
        return None         # the end would move: left to the feasibility check's warning
    return needed


def _setbacks(points, types, radius):
    """{waypoint index: R tan(delta/2)}, the length of each leg that the fillet of
    `radius` takes at every corner between two line legs (0 at the ends and at helix
    junctions, which _largest_fillet covers)."""
    setbacks = {}
    for j in range(1, len(points) - 1):
        if types[j - 1] != 'line' or types[j] != 'line':
            continue
        a, b = points[j] - points[j - 1], points[j + 1] - points[j]
        cosine = float(a @ b) / (float(np.linalg.norm(a)) * float(np.linalg.norm(b)))
        delta = math.acos(max(-1.0, min(1.0, cosine)))
        setbacks[j] = radius * math.tan(0.5 * delta) if delta < math.pi - 1e-9 else 0.0
    return setbacks


def _lengthen_legs(values, given, radius):
    """Waypoints with every line leg too short for the fillets of `radius` at both its
    ends lengthened along itself, the later waypoints moved with its end (corner angles
    and the rest of the path's shape kept); (flat waypoints, [sentence per leg]); the
    sentences give the waypoints from where they were in `given` (n x 3)."""
    points = np.asarray(values['path.waypoints'], dtype=float).reshape(-1, 3).copy()
    types = values['path.segment_types']
    setbacks = _setbacks(points, types, radius)     # angles do not change: fixed
    notes = []
    for i, kind in enumerate(types):
        if kind != 'line':
            continue
        d = points[i + 1] - points[i]
        length = float(np.linalg.norm(d))
        need = setbacks.get(i, 0.0) + setbacks.get(i + 1, 0.0)
        if length <= 0.0 or need <= length + 1e-9:
            continue
        grow = need - length + 1e-6     # the construction's check keeps 1e-9 m
        notes.append(
            f'line from waypoint {i + 1} to waypoint {i + 2} is {length:.2f} m long; its '
            f'fillets of {radius:.3f} m need {need:.2f} m: '
            f'{_move_end(points, i, grow * d / length, given)}')
    return [float(v) for v in points.reshape(-1)], notes


def _largest_fillet(values, low, high):
    """The largest fillet radius in [low, high] for which the path builds (bisection; a
    larger fillet needs more of the legs)."""
    try:
        path_from_parameters(dict(values, **{'path.fillet_radius': high}))
        return high
    except ConfigError:
        pass
    for _ in range(40):
        mid = 0.5 * (low + high)
        try:
            path_from_parameters(dict(values, **{'path.fillet_radius': mid}))
            low = mid
        except ConfigError:
            high = mid
    return low


def _key(label):
    """A segment's label without its coordinates (they move with the waypoints)."""
    return re.sub(r' \([^)]*\)', '', label)


def _shown(what, value):
    if what in ('climb', 'dive'):
        return f'{math.degrees(value):.1f} deg'
    return f'{value:.2f} m' if math.isfinite(value) else 'straight'


def fit_path(values, limits, current=0.0):
    """(Path3D, changes, fitted values): the path of the node's flat parameters
    `values` made flyable for ManeuverLimits `limits` with path.fit_margin over ground
    in a current of up to `current` m/s (see the module docstring). `changes` is a list of
    sentences, one per parameter changed and one per segment that asked for more than
    the fitted limits (empty: the path is unchanged, the same object the parameters
    build). ConfigError for a bad margin or path."""
    margin = check_margin(values['path.fit_margin'])
    allowed = fit_limits(limits, current, margin)
    original = path_from_parameters(values)
    findings = check_path(original, allowed)
    if not findings:
        return original, [], values
    fitted = dict(values)
    changes = []
    fitted['path.waypoints'], moved = _steep_lines(values, allowed)
    changes += moved
    helix = _helix_radius(values, allowed)
    if helix is not None:
        fitted['path.helix.radius'] = helix
        changes.append(f'path.helix.radius {values["path.helix.radius"]:g} -> {helix:.3f} m')
    radii = [r for r in (allowed.turn_radius, allowed.pitch_radius) if math.isfinite(r)]
    needed = max(radii, default=values['path.fillet_radius'])
    if not math.isfinite(allowed.pitch_radius):
        changes.append('the description holds no steady vertical radius (inf): the '
                       'fillets are sized to the turn radius')
    if any(f.what.endswith('radius') and not f.label.startswith(('line', 'helix'))
           for f in findings) and values['path.fillet_radius'] < needed:
        fitted['path.waypoints'], lengthened = _lengthen_legs(
            fitted, np.asarray(values['path.waypoints'], dtype=float).reshape(-1, 3), needed)
        changes += lengthened
        radius = _largest_fillet(fitted, values['path.fillet_radius'], needed)
        fitted['path.fillet_radius'] = radius
        changes.append(f'path.fillet_radius {values["path.fillet_radius"]:g} -> {radius:.3f} m'
                       + ('' if radius >= needed - 1e-9 else
                          f' (the legs have no room for {needed:.3f} m)'))
    path = path_from_parameters(fitted)
    demands = {_key(label): worst for _, label, worst in segment_demands(path)}
    for f in findings:
        worst = demands.get(_key(f.label))
        now = 'gone' if worst is None else (
            _shown(f.what, 1.0 / worst[f.what][0] if worst[f.what][0] > 0.0 else math.inf)
            if f.what.endswith('radius') else _shown(f.what, worst[f.what][0]))
        limit = getattr(allowed, {'turn radius': 'turn_radius', 'vertical radius':
                                  'pitch_radius'}.get(f.what, f.what))
        changes.append(f'{f.label}: {f.what} {_shown(f.what, f.needed)} -> {now} (the '
                       f'vehicle with margin {margin:g}: '
                       f'{"at least" if f.what.endswith("radius") else "at most"} '
                       f'{_shown(f.what, limit)})')
    return path, changes, fitted
