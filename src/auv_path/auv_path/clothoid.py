"""Curvature-continuous (G2) transitions between path segments: Euler spirals and blends.

Pure Python (math + numpy), no ROS. With ``path.transition: clothoid`` these replace the
circular fillets and junction arcs of auv_path.geometry, so that the curvature, and with
it the frame rates q_F = u_F dtheta_F/ds and r_F = u_F cos(theta_F) dpsi_F/ds, is
continuous along the whole path instead of stepping at the ends of every arc.

A `Clothoid` is a planar piece whose curvature varies linearly with arc length u,
kappa(u) = kappa0 + (kappa1 - kappa0) u / L (an Euler spiral; kappa0 = kappa1 is a circular
arc), in the plane of its start tangent t0 and the normal n0 towards which it turns:

    phi(u) = kappa0 u + (kappa1 - kappa0) u^2 / (2 L)         (turn angle, rad)
    t(u) = cos(phi) t0 + sin(phi) n0,  dt/ds = kappa(u) (-sin(phi) t0 + cos(phi) n0)
    p(u) = p0 + X(u) t0 + Y(u) n0,     X = int_0^u cos(phi), Y = int_0^u sin(phi)

A `Transition` (one path segment) is a chain of such pieces. theta_F, psi_F,
dtheta_F/ds and cos(theta_F) dpsi_F/ds follow from t and dt/ds in closed form (as for
geometry.Arc); the position integrals (Fresnel integrals) are Gauss-Legendre quadratures
of GAUSS_NODES nodes on [0, u], exact to rounding for the turn angles of a piece (below
1e-12 m against an adaptive quadrature: tests/test_path_transitions.py).

- Corners between lines (`corner_transition`): spiral - arc - spiral in the plane of the
  corner, spirals of `spiral_length` (curvature 0 -> 1/R' linearly), arc of the fillet
  radius R where the legs have room for it; where they do not (the straight part that
  the fillets leave is shorter than what the spirals add), the transition keeps within
  its share of the leg and the arc's radius R' drops below R (at worst a pure spiral
  pair, whose peak curvature tends to 2/R for small corners).
- Corners whose fillets meet with no straight between them, in one plane, turning the
  same way (`corner_groups`: the U-turns of the paper's path and of a lawnmower), are
  one circular arc in the arc option: one spiral - arc - spiral replaces the group
  (`group_transition`: a half turn keeps the first and last fillets' tangent points and
  bulges beyond the arc's apex by about spiral_length / 2), cut into one segment per
  corner where the fillets met, so that there is no dip to zero curvature between them
  and a run has the same segment switches as with arcs.
- Helix - line junctions (`helix_junction`): an `AngleBlend` (tangent angles given as
  polynomials) leaves the helix before its waypoint with the helix's curvature and lands
  on the line, which keeps both of its waypoints; a line - helix junction is its mirror
  image (`Reversed`).
Every junction of pieces and of a transition with its neighbours has continuous position,
tangent and curvature vector (G2); the curvature's derivative steps (the spirals' ends).
"""

import bisect
import math

import numpy as np

from auv_common.params import ConfigError
from auv_path.geometry import (AZIMUTH_REFERENCES, LENGTH_EPS, MIN_COS_ELEVATION, TWO_PI,
                               azimuth_references, check_not_vertical, corner_angle,
                               tangent_vector, unit_vector, unwrapped_azimuth)

GAUSS_NODES = 24
_GL_X, _GL_W = np.polynomial.legendre.leggauss(GAUSS_NODES)
_GL_X = 0.5 * (_GL_X + 1.0)     # nodes on [0, 1]
_GL_W = 0.5 * _GL_W


def _fresnel(kappa0, sharpness, u):
    """(X, Y) = int_0^u (cos, sin)(kappa0 v + sharpness v^2 / 2) dv, m."""
    v = u * _GL_X
    phi = v * (kappa0 + 0.5 * sharpness * v)
    return u * float(_GL_W @ np.cos(phi)), u * float(_GL_W @ np.sin(phi))


class Clothoid:
    """Planar piece of linearly varying curvature (see the module docstring): from
    `start` along the unit `tangent0`, turning towards `normal` (made orthogonal to
    tangent0), curvature `kappa0` -> `kappa1` (1/m, >= 0) over `length` m."""

    kind = 'clothoid'

    def __init__(self, start, tangent0, normal, kappa0, kappa1, length):
        self.start = np.asarray(start, dtype=float)
        self.t0 = unit_vector(tangent0)
        normal = np.asarray(normal, dtype=float)
        self.n0 = unit_vector(normal - np.dot(normal, self.t0) * self.t0)
        self.kappa0, self.kappa1 = float(kappa0), float(kappa1)
        if self.kappa0 < 0.0 or self.kappa1 < 0.0:
            raise ValueError('clothoid curvatures must be >= 0 (the normal gives the side)')
        self.length = float(length)
        self.sharpness = (self.kappa1 - self.kappa0) / self.length
        self.angle = self.phi(self.length)
        self.psi_offset = 0.0
        self._check_not_vertical()
        self._psi_refs = azimuth_references(self.tangent, self.length)

    def phi(self, u):
        """Turn angle after local arc length u, rad."""
        return u * (self.kappa0 + 0.5 * self.sharpness * u)

    def curvature(self, u):
        """kappa(u), 1/m."""
        return self.kappa0 + self.sharpness * u

    def _check_not_vertical(self):
        # phi increases with u over [0, angle]: the tangent sweeps the same plane as an arc's.
        check_not_vertical(self.t0, self.n0, self.angle, 'transition')

    def tangent(self, u):
        phi = self.phi(u)
        return math.cos(phi) * self.t0 + math.sin(phi) * self.n0

    def normal(self, u):
        """The unit normal in the piece's plane towards which it turns, at u."""
        phi = self.phi(u)
        return math.cos(phi) * self.n0 - math.sin(phi) * self.t0

    def point(self, u):
        x, y = _fresnel(self.kappa0, self.sharpness, u)
        return self.start + x * self.t0 + y * self.n0

    def frame(self, u):
        """(x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds) at local arc length u."""
        phi = self.phi(u)
        c, s = math.cos(phi), math.sin(phi)
        k = self.curvature(u)
        t0, n0 = self.t0, self.n0
        tx, ty, tz = (c * t0[0] + s * n0[0], c * t0[1] + s * n0[1], c * t0[2] + s * n0[2])
        kx, ky, kz = (k * (c * n0[0] - s * t0[0]), k * (c * n0[1] - s * t0[1]),
                      k * (c * n0[2] - s * t0[2]))
        horizontal = math.hypot(tx, ty)          # = cos(theta)
        theta = math.atan2(-tz, horizontal)
        raw_psi = math.atan2(ty, tx)
        psi = unwrapped_azimuth(self._psi_refs, u, self.length, raw_psi)
        x, y, z = self.point(u)
        return (x, y, z, theta, psi + self.psi_offset,
                -kz / horizontal, (tx * ky - ty * kx) / horizontal)

    def then(self, kappa0, kappa1, length):
        """The piece that continues this one in its plane (G1; G2 if kappa0 equals this
        piece's end curvature)."""
        end = self.length
        return Clothoid(self.point(end), self.tangent(end), self.normal(end),
                        kappa0, kappa1, length)


class Transition:
    """One path segment made of Clothoid pieces joined end to end (their planes may
    differ where the curvature is 0 between them). Same interface as geometry.Line/Arc:
    frame(u), tangent(u), point(u), length, psi_offset; `pieces`."""

    kind = 'transition'

    def __init__(self, pieces):
        self.pieces = [p for p in pieces if p.length > LENGTH_EPS]
        if not self.pieces:
            raise ValueError('a transition needs a piece of non-zero length')
        self.starts = []
        total = 0.0
        previous = None
        for piece in self.pieces:
            self.starts.append(total)
            total += piece.length
            if previous is not None:
                raw = piece.frame(0.0)[4]
                piece.psi_offset = TWO_PI * round((previous - raw) / TWO_PI)
            previous = piece.frame(piece.length)[4]
        self.length = total
        self.start = self.pieces[0].start
        self.psi_offset = 0.0

    def _locate(self, u):
        index = min(max(bisect.bisect_right(self.starts, u) - 1, 0), len(self.pieces) - 1)
        return self.pieces[index], min(max(u - self.starts[index], 0.0),
                                       self.pieces[index].length)

    def frame(self, u):
        piece, v = self._locate(u)
        x = piece.frame(v)
        return x[:4] + (x[4] + self.psi_offset,) + x[5:]

    def tangent(self, u):
        piece, v = self._locate(u)
        return piece.tangent(v)

    def point(self, u):
        piece, v = self._locate(u)
        return piece.point(v)

    def split(self, turns):
        """Transitions whose junctions are where this one has turned by each of the
        increasing angles `turns` (rad, inside (0, total turn)): the same curve in parts
        (its pieces are planar and turn one way, so the turn angle grows with u)."""
        parts, current, done = [], [], 0.0
        pending = list(turns)
        for piece in self.pieces:
            while pending and done + piece.angle > pending[0]:
                # phi(v) = kappa0 v + sharpness v^2 / 2 = pending[0] - done
                a, b, c = 0.5 * piece.sharpness, piece.kappa0, -(pending.pop(0) - done)
                v = -c / b if abs(a) < 1e-15 else (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
                head = Clothoid(piece.start, piece.t0, piece.n0, piece.kappa0,
                                piece.curvature(v), v)
                tail = Clothoid(piece.point(v), piece.tangent(v), piece.normal(v),
                                piece.curvature(v), piece.kappa1, piece.length - v)
                parts.append(Transition(current + [head]))
                current, done, piece = [], done + head.angle, tail
            current.append(piece)
            done += piece.angle
        parts.append(Transition(current))
        return parts


def curvature_vector(frame):
    """dt/ds (1/m, NED) of a segment's frame tuple (x, y, z, theta, psi, dtheta/ds,
    cos(theta) dpsi/ds): dtheta/ds dt/dtheta + cos(theta) dpsi/ds (-sin psi, cos psi, 0)."""
    theta, psi, dtheta, cdpsi = frame[3], frame[4], frame[5], frame[6]
    st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
    return np.array([-st * cp * dtheta - sp * cdpsi, -st * sp * dtheta + cp * cdpsi,
                     -ct * dtheta])


# --- Planar shapes (in the plane of a transition, start at the origin along x) --------

def _planar_end(specs):
    """(x, y, heading) at the end of pieces (kappa0, kappa1, length) chained in a plane
    from the origin along +x (turning towards +y)."""
    x = y = heading = 0.0
    for kappa0, kappa1, length in specs:
        if length <= 0.0:
            continue
        sharpness = (kappa1 - kappa0) / length
        dx, dy = _fresnel(kappa0, sharpness, length)
        c, s = math.cos(heading), math.sin(heading)
        x, y = x + c * dx - s * dy, y + s * dx + c * dy
        heading += length * (kappa0 + 0.5 * sharpness * length)
    return x, y, heading


def _spiral_arc_spiral(delta, radius, spiral_length):
    """Pieces turning by `delta` rad: spiral (0 -> 1/radius over spiral_length), arc of
    `radius`, spiral back to 0; a pure spiral pair (peak delta / spiral_length) when
    delta < spiral_length / radius leaves no arc."""
    if delta * radius >= spiral_length:
        kappa = 1.0 / radius
        return [(0.0, kappa, spiral_length), (kappa, kappa, radius * delta - spiral_length),
                (kappa, 0.0, spiral_length)]
    kappa = delta / spiral_length
    return [(0.0, kappa, spiral_length), (kappa, 0.0, spiral_length)]


def _build(start, tangent, normal, specs):
    """Clothoid pieces from planar specs, chained from `start` along `tangent`."""
    pieces = []
    for kappa0, kappa1, length in specs:
        if length <= LENGTH_EPS:
            continue
        if pieces:
            pieces.append(pieces[-1].then(kappa0, kappa1, length))
        else:
            pieces.append(Clothoid(start, tangent, normal, kappa0, kappa1, length))
    return pieces


def _bisect(f, lo, hi, tol=1e-13):
    """A root of f in [lo, hi] given f(lo) and f(hi) of opposite signs (or zero)."""
    f_lo = f(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        if (f_mid <= 0.0) == (f_lo <= 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
        if hi - lo < tol * max(1.0, abs(hi)):
            break
    return 0.5 * (lo + hi)


def corner_specs(delta, radius, spiral_length, max_setback):
    """(planar pieces, setback) of the G2 transition of a corner turning by `delta` rad:
    spiral (`spiral_length`) - arc of `radius` - spiral if its setback (distance from the
    corner to where it leaves the line) is at most `max_setback` (m); otherwise the arc's
    radius is lowered until the setback is `max_setback` (a pure spiral pair of that
    setback if the spirals alone need more). `max_setback` >= radius tan(delta/2), the
    fillet's."""

    def setback_of(specs):
        x, y, _ = _planar_end(specs)
        return x - y / math.tan(delta)

    def pair(length):
        kappa = delta / length
        return [(0.0, kappa, length), (kappa, 0.0, length)]

    full = _spiral_arc_spiral(delta, radius, spiral_length)
    if setback_of(full) <= max_setback:
        return full, setback_of(full)
    if setback_of(pair(spiral_length)) >= max_setback:
        # Pure spiral pair: its setback is proportional to its size.
        return pair(spiral_length * max_setback / setback_of(pair(spiral_length))), max_setback
    arc_radius = _bisect(lambda r: setback_of(_spiral_arc_spiral(delta, r, spiral_length))
                         - max_setback, spiral_length / delta, radius)
    return _spiral_arc_spiral(delta, arc_radius, spiral_length), max_setback


def corner_transition(corner, t1, t2, radius, spiral_length, max_setback, label):
    """The G2 transition replacing the fillet of `radius` at `corner` between the line
    arriving along unit t1 and the line leaving along unit t2, in their plane, leaving
    the lines at most `max_setback` m from the corner (corner_specs); (Transition or None
    for a straight corner, setback m)."""
    angle = corner_angle(t1, t2, label, 'transition')
    if angle is None:
        return None, 0.0
    delta, cos_delta = angle
    specs, setback = corner_specs(delta, radius, spiral_length,
                                  max(max_setback, radius * math.tan(0.5 * delta)))
    try:
        return Transition(_build(corner - setback * t1, t1, t2 - cos_delta * t1, specs)), \
            setback
    except ValueError as error:
        raise ConfigError(f'{label}: the corner transition {error}') from None


def uturn_specs(width, radius, spiral_length):
    """Planar pieces of a G2 half turn (pi rad) between antiparallel lines `width` m
    apart (= 2 radius for two back-to-back fillets): spiral - arc - spiral with spirals
    of `spiral_length` and the arc radius solved for that width (a pure spiral pair of
    that width if the spirals alone are wider)."""
    def width_of(specs):
        return _planar_end(specs)[1]

    pair = [(0.0, math.pi / spiral_length, spiral_length),
            (math.pi / spiral_length, 0.0, spiral_length)]
    if width_of(pair) >= width:
        size = spiral_length * width / width_of(pair)
        return [(0.0, math.pi / size, size), (math.pi / size, 0.0, size)]
    arc_radius = _bisect(lambda r: width_of(_spiral_arc_spiral(math.pi, r, spiral_length))
                         - width, spiral_length / math.pi, radius)
    return _spiral_arc_spiral(math.pi, arc_radius, spiral_length)


def corner_groups(corners, directions, angles, fillet_setbacks, leg_lengths):
    """Runs of consecutive corners (waypoint indices) whose fillets meet with no straight
    between them, in one plane and turning the same way, by at most pi rad in all: the
    fillets of such a run are one circular arc, so the transition replaces the run as a
    whole. `directions[i]`: unit direction of line leg i (from waypoint i to i+1);
    `angles[j]`: the turn at corner j, rad; `fillet_setbacks[j]`, `leg_lengths[i]` in m.
    Returns a list of lists."""
    groups = []
    for j in corners:
        if groups and groups[-1][-1] == j - 1:
            last = groups[-1]
            normal_a = np.cross(directions[j - 2], directions[j - 1])
            normal_b = np.cross(directions[j - 1], directions[j])
            turn = sum(angles[i] for i in last + [j])
            gap = leg_lengths[j - 1] - fillet_setbacks[j - 1] - fillet_setbacks[j]
            if (abs(gap) <= 1e-9 * max(1.0, leg_lengths[j - 1])
                    and np.linalg.norm(normal_a) > 1e-12 and np.linalg.norm(normal_b) > 1e-12
                    and float(unit_vector(normal_a) @ unit_vector(normal_b)) > 1.0 - 1e-9
                    and turn <= math.pi + 1e-9):
                last.append(j)
                continue
        groups.append([j])
    return groups


def group_transition(vertices, t_in, t_out, turn, radius, spiral_length, fillet_setback,
                     room_in, room_out, label):
    """The G2 transition of a corner group (corner_groups) from the line arriving along
    unit `t_in` at its first vertex to the line leaving along `t_out` from its last,
    turning by `turn` rad in all; it may take `room_in`, `room_out` m of those lines
    before the first and after the last vertex; `fillet_setback`: the first fillet's
    setback (m). (Transition, setback before the first vertex, setback after the last.)
    - one corner, or a group turning by less than pi: corner_transition at the
      intersection of the two lines (where the group's fillets are one arc of `radius`);
    - a half turn (pi): uturn_specs, from the first fillet's start to the last one's end
      (the group's arc's tangent points), bulging beyond that arc's apex by about
      spiral_length / 2."""
    first, last = np.asarray(vertices[0], dtype=float), np.asarray(vertices[-1], dtype=float)
    if len(vertices) == 1:
        transition, setback = corner_transition(first, t_in, t_out, radius, spiral_length,
                                                min(room_in, room_out), label)
        return transition, setback, setback
    if abs(turn - math.pi) < 1e-6:
        offset = last - first
        across = offset - float(offset @ t_in) * t_in
        try:
            transition = Transition(_build(
                first - fillet_setback * t_in, t_in, across,
                uturn_specs(float(np.linalg.norm(across)), radius, spiral_length)))
        except ValueError as error:
            raise ConfigError(f'{label}: the half-turn transition {error}') from None
        end = transition.point(transition.length)
        return transition, fillet_setback, float((end - last) @ t_out)
    # The lines meet at V = first + a t_in = last - b t_out (least squares; they are
    # coplanar).
    (a, b), *_ = np.linalg.lstsq(np.column_stack([t_in, t_out]), last - first, rcond=None)
    vertex = first + a * t_in
    transition, setback = corner_transition(vertex, t_in, t_out, radius, spiral_length,
                                            min(room_in + a, room_out + b), label)
    return transition, setback - a, setback - b


def _blend_profiles(sigma, length, a0, b0, f1, d, c):
    """(f, df/ds, b, db/ds) of an AngleBlend at sigma = s / L (floats or arrays)."""
    x = sigma
    h, dh = x * (1.0 - x) ** 2, (1.0 - x) * (1.0 - 3.0 * x)       # sigma (1 - sigma)^2
    g, dg = x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x)          # smoothstep
    q, dq = (x * (1.0 - x)) ** 2, 2.0 * x * (1.0 - x) * (1.0 - 2.0 * x)
    return (length * a0 * h + f1 * g + d * q, a0 * dh + (f1 * dg + d * dq) / length,
            length * b0 * h + c * q, b0 * dh + c * dq / length)


class AngleBlend:
    """A G2 transition given by its tangent's angles in a local orthonormal frame (e1, e2,
    e3 = e1 x e2), from `start`, over `length` L (m), sigma = s / L:

        t(s) = cos b (cos f e1 + sin f e2) + sin b e3
        f(sigma) = L a0 sigma (1 - sigma)^2 + f1 (3 - 2 sigma) sigma^2 + d sigma^2 (1 - sigma)^2
        b(sigma) = L b0 sigma (1 - sigma)^2 + c sigma^2 (1 - sigma)^2

    It starts along e1 with curvature vector a0 e2 + b0 e3 (1/m: that of the segment it
    leaves) and ends with zero curvature along cos f1 e1 + sin f1 e2 (b = 0: in the plane
    of e1, e2); d and c shape it in and out of that plane. The frame (theta, psi,
    dtheta/ds, cos(theta) dpsi/ds) is closed-form from t and dt/ds; the position is
    Gauss-Legendre quadrature of t over [0, u] (GAUSS_NODES nodes)."""

    kind = 'transition'

    def __init__(self, start, e1, e2, a0, b0, f1, d, c, length):
        self.start = np.asarray(start, dtype=float)
        self.e1, self.e2 = np.asarray(e1, dtype=float), np.asarray(e2, dtype=float)
        self.e3 = np.cross(self.e1, self.e2)
        self.shape = (float(length), float(a0), float(b0), float(f1), float(d), float(c))
        self.length = float(length)
        self.psi_offset = 0.0
        tz = self._tangents(np.linspace(0.0, 1.0, 8 * AZIMUTH_REFERENCES + 1))[:, 2]
        if math.sqrt(max(0.0, 1.0 - float(np.max(tz * tz)))) < MIN_COS_ELEVATION:
            raise ValueError('transition passes through a vertical tangent (azimuth undefined)')
        self._psi_refs = azimuth_references(self.tangent, self.length)

    def _tangents(self, sigma):
        """Unit tangents (n, 3) at the array sigma."""
        f, _, b, _ = _blend_profiles(sigma, *self.shape)
        cb = np.cos(b)
        return (np.outer(cb * np.cos(f), self.e1) + np.outer(cb * np.sin(f), self.e2)
                + np.outer(np.sin(b), self.e3))

    def _angles(self, u):
        """(t, dt/ds) at local arc length u."""
        f, fs, b, bs = _blend_profiles(u / self.length, *self.shape)
        cf, sf, cb, sb = math.cos(f), math.sin(f), math.cos(b), math.sin(b)
        in_plane = cf * self.e1 + sf * self.e2
        return (cb * in_plane + sb * self.e3,
                fs * cb * (cf * self.e2 - sf * self.e1) + bs * (cb * self.e3 - sb * in_plane))

    def tangent(self, u):
        return self._angles(u)[0]

    def point(self, u):
        return self.start + u * (_GL_W @ self._tangents((u / self.length) * _GL_X))

    def frame(self, u):
        """(x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds) at local arc length u."""
        (tx, ty, tz), (kx, ky, kz) = self._angles(u)
        horizontal = math.hypot(tx, ty)
        psi = unwrapped_azimuth(self._psi_refs, u, self.length, math.atan2(ty, tx))
        x, y, z = self.point(u)
        return (x, y, z, math.atan2(-tz, horizontal), psi + self.psi_offset,
                -kz / horizontal, (tx * ky - ty * kx) / horizontal)


class Reversed:
    """A segment run the other way: position p(L - u), tangent -t(L - u), so theta
    changes sign, psi turns by pi, dtheta/ds keeps its value and cos(theta) dpsi/ds
    changes sign."""

    def __init__(self, segment):
        self.segment = segment
        self.kind = segment.kind
        self.length = segment.length
        self.start = segment.point(segment.length)
        self.psi_offset = 0.0

    def frame(self, u):
        x, y, z, theta, psi, dtheta, cdpsi = self.segment.frame(self.length - u)
        return x, y, z, -theta, psi + math.pi + self.psi_offset, dtheta, -cdpsi

    def tangent(self, u):
        return -self.segment.tangent(self.length - u)

    def point(self, u):
        return self.segment.point(self.length - u)


def _junction_plane(leaving, line, radius, spiral_length):
    """The length L of a helix junction's blend and the plane it turns in, solved
    together by fixed-point iteration (L depends on the turn f1, the leaving point on L):
    `leaving(u)` is (point, tangent, curvature vector) at u from the helix's end, `line`
    the unit direction of the line. Returns (L, leaving point, e1 its tangent, e2 across
    towards the line, e3 = e1 x e2, f1 the angle from e1 to the line, the curvature
    vector there)."""
    length = 2.0 * spiral_length
    for _ in range(50):
        start, e1, curvature = leaving(0.5 * length)
        across = line - float(line @ e1) * e1
        if np.linalg.norm(across) < 1e-9:       # the line continues the tangent's direction
            across = curvature if np.linalg.norm(curvature) > 1e-12 else np.cross(e1, [0, 0, 1])
        e2 = unit_vector(across)
        e3 = np.cross(e1, e2)
        f1 = math.atan2(float(line @ e2), float(line @ e1))
        new_length = max(2.0 * spiral_length, 1.5 * radius * abs(f1))
        if abs(new_length - length) < 1e-12 * length:
            break
        length = new_length
    return length, start, e1, e2, e3, f1, curvature


def _solve_landing(blend_of, length, waypoint, normal, e3, label):
    """The blend's (d, c) that land it on the line through `waypoint`: Newton (numerical
    Jacobian) on its miss at `length` across the line (`normal`: in the turn's plane,
    `e3`: out of it). `blend_of(z)` makes the blend of z = (d, c). ConfigError when the
    iteration does not converge."""
    def residual(z):
        miss = blend_of(z).point(length) - waypoint
        return np.array([float(miss @ normal), float(miss @ e3)])

    z = np.zeros(2)
    for _ in range(40):
        r = residual(z)
        jac = np.column_stack([(residual(z + h) - r) / 1e-7 for h in np.eye(2) * 1e-7])
        step = np.linalg.solve(jac, r)
        z = z - step
        if np.max(np.abs(step)) < 1e-13:
            break
    if not np.max(np.abs(residual(z))) < 1e-9:
        raise ConfigError(f'{label}: no curvature-continuous junction joins the helix to the '
                          'line (the Newton iteration did not converge)')
    return z


def helix_junction(helix, at_end, direction, radius, spiral_length, label):
    """The G2 junction of a helix with the line along unit `direction` through the
    helix's end (`at_end`: helix then line) or start (line then helix): an AngleBlend
    leaving the helix L/2 before that waypoint (by arc length) and landing on the line,
    which keeps both its waypoints. The blend turns in the plane of the helix tangent
    where it leaves and the line (f1: their angle), d and c are solved (Newton) for the
    landing; L = max(2 spiral_length, 1.5 radius |f1|): the smoothstep's in-plane
    curvature (peak 1.5 f1 / L) stays below 1 / radius and rises over at least
    spiral_length. Returns (segment in the path's direction, L/2: the arc length cut
    from the helix at that end, landing point on the line)."""
    def at(u):
        # Leaving point, its tangent (in the direction of construction) and curvature.
        u = helix.length - u if at_end else u
        frame = helix.frame(u)
        tangent = tangent_vector(frame[3], frame[4])
        return np.array(frame[:3]), tangent if at_end else -tangent, curvature_vector(frame)

    waypoint = helix.point(helix.length if at_end else 0.0)
    line = np.asarray(direction, dtype=float) * (1.0 if at_end else -1.0)
    length, start, e1, e2, e3, f1, curvature = _junction_plane(at, line, radius,
                                                               spiral_length)
    if length >= helix.length:
        raise ConfigError(f'{label}: the helix is too short for a junction of '
                          f'{length:.3f} m (path.clothoid.spiral_length, path.fillet_radius)')
    a0, b0 = float(curvature @ e2), float(curvature @ e3)
    normal_in_plane = -math.sin(f1) * e1 + math.cos(f1) * e2

    def blend_of(z):
        return AngleBlend(start, e1, e2, a0, b0, f1, z[0], z[1], length)
    z = _solve_landing(blend_of, length, waypoint, normal_in_plane, e3, label)
    try:
        blend = blend_of(z)
    except ValueError as error:
        raise ConfigError(f'{label}: the junction transition {error}') from None
    landing = blend.point(length)
    if float((landing - waypoint) @ line) <= 0.0:
        raise ConfigError(f'{label}: the junction lands on the line behind the waypoint')
    return (blend if at_end else Reversed(blend)), 0.5 * length, landing


def check_spiral_length(value):
    """ConfigError unless path.clothoid.spiral_length is a finite number > 0 m."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not (math.isfinite(value) and value > 0.0):
        raise ConfigError(f'path.clothoid.spiral_length: must be a finite number > 0 m, '
                          f'got {value!r}')
    return float(value)

