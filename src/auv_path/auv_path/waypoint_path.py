"""The desired path through waypoints (path.* of config/path.yaml): straight legs and
helices (auv_path.geometry), their corners and helix-line junctions rounded with circular
arcs (`transition='arc'`, the paper's path) or with the curvature-continuous transitions
of auv_path.clothoid (`transition='clothoid'`). See docs/path.md for the construction of
the corners.
"""

import math
from collections import namedtuple

import numpy as np

from auv_common.params import ConfigError
from auv_path import clothoid
from auv_path.geometry import (LENGTH_EPS, TWO_PI, Arc, Helix, Line, Path3D, corner_angle,
                               format_point, unit_vector)

SEGMENT_TYPES = ('line', 'helix')
TRANSITIONS = ('arc', 'clothoid')   # path.transition: how corners and junctions are rounded
SENSES = {'clockwise': 1, 'counterclockwise': -1}
KEY = 'path.waypoints'


def _fillet(corner, t1, t2, radius, label):
    """The arc of `radius` tangent to the line arriving along t1 and the line leaving
    along t2 at `corner`, in their plane; (arc or None, setback d = R tan(delta/2))."""
    angle = corner_angle(t1, t2, label, 'fillet')
    if angle is None:
        return None, 0.0
    delta, cos_delta = angle
    normal = t2 - cos_delta * t1
    setback = radius * math.tan(0.5 * delta)
    try:
        arc = Arc(corner - setback * t1, t1, normal, radius, delta)
    except ValueError as error:
        raise ConfigError(f'{label}: the corner fillet {error}') from None
    return arc, setback


def _turn_towards(start, tangent, target, radius, label):
    """Arc of `radius` leaving `start` along `tangent`, in the plane of the tangent and
    `target`, until the line to `target` is tangent to it; (arc or None, end point).
    """
    w = np.asarray(target, dtype=float) - start
    along = float(w @ tangent)
    across_vec = w - along * tangent
    across = float(np.linalg.norm(across_vec))
    if across < 1e-12 * max(1.0, float(np.linalg.norm(w))) and along > 0.0:
        return None, start
    if across < 1e-12:
        raise ConfigError(f'{label}: the next waypoint lies straight behind the helix end')
    normal = across_vec / across
    a, b = along, across - radius      # target relative to the centre, in (t, n)
    rho = math.hypot(a, b)
    if rho <= radius * (1.0 + 1e-12):
        raise ConfigError(f'{label}: the next waypoint is within path.fillet_radius '
                          f'{radius:g} m of the turn: no arc can reach it tangentially')
    phi = (math.atan2(b, a) + math.asin(radius / rho)) % TWO_PI
    if phi < 1e-12 or phi > TWO_PI - 1e-9:   # already aimed at the target (rounding)
        return None, start
    try:
        arc = Arc(start, tangent, normal, radius, phi)
    except ValueError as error:
        raise ConfigError(f'{label}: the junction arc {error}') from None
    return arc, arc.point(arc.length)


def _helix_part(helix, cut_start, cut_end, label):
    """The helix without its first `cut_start` and last `cut_end` m of arc length."""
    remaining = helix.length - cut_start - cut_end
    if remaining <= LENGTH_EPS:
        raise ConfigError(f'{label} is too short for its curvature-continuous junctions '
                          f'(they take {cut_start + cut_end:.3f} m of its {helix.length:.3f} m)')
    return Helix(helix.point(cut_start), helix.heading + helix.sense * cut_start / helix.c,
                 helix.radius, helix.pitch, remaining / (TWO_PI * helix.c), helix.sense)


def _flip_arc(arc):
    """An arc built backwards (from the waypoint against the helix start tangent),
    returned the way the path runs: from its far end to the waypoint."""
    end = arc.point(arc.length)
    tangent_end = -arc.tangent(arc.length)
    normal = arc.centre - end
    return Arc(end, tangent_end, normal, arc.radius, arc.angle)


def build_path(waypoints, segment_types, fillet_radius, helix_radius=20.0, helix_pitch=40.0,
               helix_turns=1.0, helix_sense='clockwise', helix_start_heading=0.0,
               transition='arc', spiral_length=None):
    """A Path3D through `waypoints` (flat [x1, y1, z1, x2, ...] or (n, 3), NED, m).

    `segment_types[i]` is 'line' or 'helix' for the leg from waypoint i+1 to i+2
    (1-based). Lines meeting at a waypoint are joined by a circular arc of
    `fillet_radius` m in the plane of the corner (tangent continuous, the corner itself is
    cut). A helix leg starts at its first waypoint with azimuth `helix_start_heading`
    (rad) if it begins the path, else with the azimuth of the leg before it; it has
    `helix_radius`, `helix_pitch` (m of depth per turn, + descending), `helix_turns` and
    `helix_sense` ('clockwise' seen from above = psi increasing, or 'counterclockwise'),
    and must end on its second waypoint. Where a helix meets a line, the helix keeps its
    waypoint and an arc of `fillet_radius` in the plane of the helix tangent and the far
    waypoint of the line turns onto the line, which then runs tangent from that arc.

    `transition` 'arc' (the above) or 'clothoid': every fillet and junction arc is
    replaced by a curvature-continuous auv_path.clothoid.Transition with spirals of
    `spiral_length` m (corners keep the fillet's tangent points; see that module).
    Every segment has a `label` naming it by its waypoints (for messages).

    Raises ConfigError naming the waypoint (1-based) and the problem.
    """
    points, types = _checked_waypoints(waypoints, segment_types)
    spiral_length = _checked_shape(fillet_radius, helix_radius, helix_pitch, helix_turns,
                                   helix_sense, helix_start_heading, transition,
                                   spiral_length)
    helix = HelixShape(helix_radius, helix_pitch, helix_turns, helix_sense,
                       helix_start_heading)
    legs = _legs(points, types, helix)
    junction_arcs = _helix_junctions(points, legs, transition, fillet_radius, spiral_length)
    corners = _corner_transitions(points, legs, transition, fillet_radius, spiral_length)
    return Path3D(_segments(points, legs, junction_arcs, corners, fillet_radius))


HelixShape = namedtuple('HelixShape', 'radius pitch turns sense start_heading')
CornerTransitions = namedtuple('CornerTransitions', 'fillets cut_in cut_out skipped')


def _checked_waypoints(waypoints, segment_types):
    """(points (n, 3), leg types) of path.waypoints and path.segment_types; ConfigError
    names the waypoint or leg (1-based) and the problem."""
    key = KEY
    flat = np.asarray(waypoints, dtype=float).reshape(-1)
    if flat.size % 3 != 0:
        raise ConfigError(f'{key}: {flat.size} numbers is not a list of (x, y, z) triples')
    points = flat.reshape(-1, 3)
    n = len(points)
    if n < 2:
        raise ConfigError(f'{key}: a path needs at least two waypoints, got {n}')
    for i, p in enumerate(points):
        if not np.all(np.isfinite(p)):
            raise ConfigError(f'{key}: waypoint {i + 1} {format_point(p)} is not finite')
    types = [str(t) for t in segment_types]
    if len(types) != n - 1:
        raise ConfigError(f'path.segment_types: {len(types)} types for {n - 1} legs '
                          f'({n} waypoints): give one per leg')
    for i, t in enumerate(types):
        if t not in SEGMENT_TYPES:
            raise ConfigError(f'path.segment_types: leg {i + 1} (waypoint {i + 1} to '
                              f'{i + 2}) has type {t!r}, expected one of {SEGMENT_TYPES}')
    return points, types


def _checked_shape(fillet_radius, helix_radius, helix_pitch, helix_turns, helix_sense,
                   helix_start_heading, transition, spiral_length):
    """The spiral length in force (clothoid transitions) after checking the corners' and
    the helices' shape parameters; ConfigError names the key."""
    for name, value in (('path.fillet_radius', fillet_radius),
                        ('path.helix.radius', helix_radius),
                        ('path.helix.turns', helix_turns)):
        if not (math.isfinite(value) and value > 0.0):
            raise ConfigError(f'{name}: must be a finite number > 0, got {value}')
    for name, value in (('path.helix.pitch', helix_pitch),
                        ('path.helix.start_heading', helix_start_heading)):
        if not math.isfinite(value):
            raise ConfigError(f'{name}: must be finite, got {value}')
    if transition not in TRANSITIONS:
        raise ConfigError(f'path.transition: {transition!r}, expected one of {TRANSITIONS}')
    if transition == 'clothoid':
        spiral_length = clothoid.check_spiral_length(spiral_length)
    if helix_sense not in SENSES:
        raise ConfigError(f'path.helix.sense: {helix_sense!r}, expected one of '
                          f'{tuple(SENSES)}')
    return spiral_length


def _legs(points, types, helix):
    """Each leg: ['line', anchor_a, anchor_b] (the line through both anchors, which the
    junctions below may move) or a Helix of `helix` (HelixShape) that ends on its second
    waypoint."""
    key = KEY
    n = len(points)
    sense = SENSES[helix.sense]
    legs = []
    for i in range(n - 1):
        a, b = points[i], points[i + 1]
        if types[i] == 'line':
            if np.linalg.norm(b - a) < LENGTH_EPS:
                raise ConfigError(f'{key}: waypoints {i + 1} and {i + 2} are the same point '
                                  f'{format_point(a)}: a line leg needs distinct ends')
            legs.append(['line', a.copy(), b.copy()])
        else:
            if i == 0:
                heading = helix.start_heading
            elif types[i - 1] == 'line':
                d = points[i] - points[i - 1]
                heading = math.atan2(d[1], d[0])
            else:
                heading = legs[i - 1].frame(legs[i - 1].length)[4]
            leg = Helix(a, heading, helix.radius, helix.pitch, helix.turns, sense)
            end = leg.point(leg.length)
            if np.linalg.norm(end - b) > 1e-6 * max(1.0, leg.length):
                raise ConfigError(
                    f'{key}: the helix from waypoint {i + 1} {format_point(a)} (radius '
                    f'{helix.radius:g} m, pitch {helix.pitch:g} m, {helix.turns:g} turns, '
                    f'{helix.sense}, start heading {math.degrees(heading):g} deg) ends at '
                    f'{format_point(np.round(end, 6))}, not at waypoint {i + 2} '
                    f'{format_point(b)}')
            legs.append(leg)
    for i, leg in enumerate(legs):
        if not isinstance(leg, Helix) and abs(unit_vector(leg[2] - leg[1])[2]) > 1.0 - 1e-12:
            raise ConfigError(f'{key}: leg from waypoint {i + 1} to {i + 2} is vertical: '
                              'its azimuth is undefined')
        if (not isinstance(leg, Helix) and 0 < i < len(legs) - 1
                and isinstance(legs[i - 1], Helix) and isinstance(legs[i + 1], Helix)):
            raise ConfigError(f'{key}: the line from waypoint {i + 1} to {i + 2} is between '
                              'two helices: not supported (put a line waypoint between)')
    return legs


def _helix_junctions(points, legs, transition, fillet_radius, spiral_length):
    """{waypoint index (0-based): the arc (or clothoid transition) joining a helix and a
    line there}; the line's anchor at that side moves to the arc's end, and a helix that
    a clothoid junction leaves early is cut (legs changed in place)."""
    key = KEY
    n = len(points)
    junction_arcs = {}  # waypoint index (0-based) -> Arc
    helix_cuts = {i: [0.0, 0.0] for i, leg in enumerate(legs) if isinstance(leg, Helix)}
    for j in range(1, n - 1):
        before, after = legs[j - 1], legs[j]
        label = f'{key}: waypoint {j + 1} {format_point(points[j])}'
        if isinstance(before, Helix) and isinstance(after, Helix):
            if np.linalg.norm(before.tangent(before.length) - after.tangent(0.0)) > 1e-9:
                raise ConfigError(f'{label}: two helices meet with a tangent jump: not '
                                  'supported')
        elif transition == 'clothoid' and isinstance(before, Helix):
            junction_arcs[j], cut, after[1] = clothoid.helix_junction(
                before, True, unit_vector(after[2] - after[1]), fillet_radius, spiral_length,
                label)
            helix_cuts[j - 1][1] = cut
        elif transition == 'clothoid' and isinstance(after, Helix):
            junction_arcs[j], cut, before[2] = clothoid.helix_junction(
                after, False, unit_vector(before[2] - before[1]), fillet_radius, spiral_length,
                label)
            helix_cuts[j][0] = cut
        elif isinstance(before, Helix):
            arc, end = _turn_towards(points[j], before.tangent(before.length),
                                     after[2], fillet_radius, label)
            if arc is not None:
                junction_arcs[j] = arc
                after[1] = end
        elif isinstance(after, Helix):
            # Mirror image: from the waypoint backwards against the helix start tangent.
            arc, end = _turn_towards(points[j], -after.tangent(0.0), before[1],
                                     fillet_radius, label)
            if arc is not None:
                junction_arcs[j] = _flip_arc(arc)
                before[2] = end

    for i, (cut_start, cut_end) in helix_cuts.items():
        if cut_start or cut_end:     # clothoid junctions leave the helix before its waypoint
            legs[i] = _helix_part(
                legs[i], cut_start, cut_end,
                f'{key}: the helix from waypoint {i + 1} {format_point(points[i])}')
    return junction_arcs


def _corner_transitions(points, legs, transition, fillet_radius, spiral_length):
    """The fillets (or clothoid transitions) between line legs: CornerTransitions of
    {waypoint index: segment}, the lengths cut from the legs arriving at and leaving each
    corner, and the line legs inside a corner group (no straight part)."""
    key = KEY
    n = len(points)
    corners = [j for j in range(1, n - 1)
               if not (isinstance(legs[j - 1], Helix) or isinstance(legs[j], Helix))]
    directions = {i: unit_vector(leg[2] - leg[1]) for i, leg in enumerate(legs)
                  if not isinstance(leg, Helix)}
    angles = {j: math.acos(max(-1.0, min(1.0, float(directions[j - 1] @ directions[j]))))
              for j in corners}          # turn at each corner, rad
    fillet_setbacks = {j: fillet_radius * math.tan(0.5 * angles[j]) for j in corners}

    def room(i, j):
        # The part of line leg i that the transition at waypoint j (one of its ends) may
        # take: all of it, or its share in proportion to the fillets' setbacks.
        other = fillet_setbacks.get(i + 1 if j == i else i, 0.0)
        total = float(np.linalg.norm(legs[i][2] - legs[i][1]))
        return total if other <= 0.0 else total * fillet_setbacks[j] / (
            fillet_setbacks[j] + other)

    fillets = {}       # waypoint index -> the segment rounding the corner there
    cut_in = {}        # waypoint index -> m cut from the end of the leg arriving there
    cut_out = {}       # waypoint index -> m cut from the start of the leg leaving it
    skipped = set()    # line legs inside a corner group (no straight part)
    if transition == 'clothoid':
        lengths = {i: float(np.linalg.norm(legs[i][2] - legs[i][1])) for i in directions}
        for group in clothoid.corner_groups(corners, directions, angles, fillet_setbacks,
                                            lengths):
            first, last = group[0], group[-1]
            label = f'{key}: waypoint {first + 1} {format_point(points[first])}' + (
                f' to {last + 1} {format_point(points[last])}' if last != first else '')
            arc, cut_in[first], cut_out[last] = clothoid.group_transition(
                [points[j] for j in group], directions[first - 1], directions[last],
                sum(angles[j] for j in group),
                fillet_radius, spiral_length, fillet_setbacks[first],
                room(first - 1, first), room(last, last), label)
            if arc is not None and last != first:
                # In parts that meet where the fillets did (same tangent there).
                turns = list(np.cumsum([angles[j] for j in group[:-1]]))
                for j, part in zip(group, arc.split(turns)):
                    fillets[j] = part
            else:
                fillets[first] = arc
            skipped.update(range(first, last))
    else:
        for j in corners:
            label = f'{key}: waypoint {j + 1} {format_point(points[j])}'
            fillets[j], setback = _fillet(points[j], directions[j - 1], directions[j],
                                          fillet_radius, label)
            cut_in[j] = cut_out[j] = setback
    return CornerTransitions(fillets, cut_in, cut_out, skipped)


def _segments(points, legs, junction_arcs, corners, fillet_radius):
    """The path's segments in order, each labelled by its waypoints: junction arcs,
    corner transitions, helices and what remains of each line leg."""
    key = KEY
    fillets, cut_in, cut_out, skipped = corners
    segments = []
    for i, leg in enumerate(legs):
        if i in junction_arcs:
            junction_arcs[i].label = f'junction at waypoint {i + 1} {format_point(points[i])}'
            segments.append(junction_arcs[i])
        if i in fillets and fillets[i] is not None:
            fillets[i].label = f'corner at waypoint {i + 1} {format_point(points[i])}'
            segments.append(fillets[i])
        leg_label = (f'waypoint {i + 1} {format_point(points[i])} to waypoint {i + 2} '
                     f'{format_point(points[i + 1])}')
        if isinstance(leg, Helix):
            leg.label = f'helix from {leg_label}'
            segments.append(leg)
            continue
        if i in skipped:
            continue     # no straight part between the corners of a group
        a, b = leg[1], leg[2]
        direction = unit_vector(b - a)
        total = float(np.linalg.norm(b - a))
        cut_start, cut_end = cut_out.get(i, 0.0), cut_in.get(i + 1, 0.0)
        if cut_start + cut_end > total + 1e-9:
            worst = i + 1 if cut_end >= cut_start else i
            raise ConfigError(
                f'{key}: waypoint {worst + 1} {format_point(points[worst])}: corner too '
                f'sharp for path.fillet_radius {fillet_radius:g} m: the fillets need '
                f'{cut_start + cut_end:.3f} m of the leg from waypoint {i + 1} to {i + 2}, '
                f'which is {total:.3f} m long')
        segments.append(Line(a + cut_start * direction, direction,
                             max(0.0, total - cut_start - cut_end)))
        segments[-1].label = f'line from {leg_label}'
    return segments


def path_from_parameters(values):
    """build_path from a node's flat parameters (the `path.` ones of config/path.yaml)."""
    return build_path(values['path.waypoints'], values['path.segment_types'],
                      values['path.fillet_radius'], values['path.helix.radius'],
                      values['path.helix.pitch'], values['path.helix.turns'],
                      values['path.helix.sense'], values['path.helix.start_heading'],
                      values['path.transition'], values['path.clothoid.spiral_length'])
