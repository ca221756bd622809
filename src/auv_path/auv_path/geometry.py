"""The desired path: straight lines, circular arcs and helices, parametrised by arc length.

Pure Python (math + numpy), no ROS. Every segment gives, at a local arc length u (m), the
position (NED, m), the tangent's elevation theta_F (rad, positive up as the NED pitch,
so a descending tangent has theta_F < 0) and azimuth psi_F (rad, clockwise from north),
and the frame rates of docs/method.md §2 per unit arc length: dtheta_F/ds and
cos(theta_F) dpsi_F/ds (so that q_F = u_F dtheta_F/ds and r_F = u_F cos(theta_F) dpsi_F/ds),
all analytically. The unit tangent is t = [cos(theta) cos(psi), cos(theta) sin(psi),
-sin(theta)].

`Path3D` joins segments and finds the one holding an arc length s by bisection on the
cumulative lengths; auv_path.waypoint_path builds one from waypoints.
"""

import bisect
import math
from collections import namedtuple

import numpy as np

from auv_common.angles import TWO_PI, wrap_to_pi
from auv_common.params import ConfigError

# A tangent this close to vertical has no azimuth: such paths are refused.
MIN_COS_ELEVATION = 1e-6
# Lengths below this (m) count as zero (e.g. the straight part between two fillets
# that use the whole of a leg).
LENGTH_EPS = 1e-9
AZIMUTH_REFERENCES = 16  # azimuth references per arc

PathPoint = namedtuple('PathPoint', 'position theta psi dtheta_ds cos_theta_dpsi_ds segment')
PathPoint.__doc__ = """The frame {SF} of the path at one arc length.

position: np.ndarray (3,), NED, m; theta, psi: tangent elevation and azimuth, rad (psi
continuous along the path, not wrapped); dtheta_ds: rad/m; cos_theta_dpsi_ds:
cos(theta) dpsi/ds, rad/m; segment: index of the segment in Path3D.segments."""


def unit_vector(vector):
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def tangent_angles(tangent):
    """(theta, psi) of a unit tangent in NED: elevation positive up, azimuth from north."""
    tx, ty, tz = float(tangent[0]), float(tangent[1]), float(tangent[2])
    return math.atan2(-tz, math.hypot(tx, ty)), math.atan2(ty, tx)


def tangent_vector(theta, psi):
    """The unit tangent [c(theta)c(psi), c(theta)s(psi), -s(theta)] (NED)."""
    ct = math.cos(theta)
    return np.array([ct * math.cos(psi), ct * math.sin(psi), -math.sin(theta)])


class Line:
    """Straight segment from `start` along the unit `direction` for `length` m."""

    kind = 'line'

    def __init__(self, start, direction, length):
        self.start = np.asarray(start, dtype=float)
        self.direction = unit_vector(direction)
        self.length = float(length)
        self.theta, self.psi = tangent_angles(self.direction)
        self.psi_offset = 0.0  # set by Path3D so that psi is continuous

    def frame(self, u):
        """(x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds) at local arc length u."""
        d = self.direction
        return (self.start[0] + u * d[0], self.start[1] + u * d[1], self.start[2] + u * d[2],
                self.theta, self.psi + self.psi_offset, 0.0, 0.0)

    def tangent(self, u):
        return self.direction.copy()

    def point(self, u):
        return self.start + u * self.direction


def azimuth_references(tangent, length):
    """Unwrapped azimuths of tangent(u) (rad) at AZIMUTH_REFERENCES + 1 points evenly over
    [0, length]: the references that keep psi continuous within a curve where atan2 would
    wrap."""
    n = AZIMUTH_REFERENCES
    refs = [tangent_angles(tangent(k * length / n))[1] for k in range(n + 1)]
    for i in range(1, n + 1):
        refs[i] = refs[i - 1] + wrap_to_pi(refs[i] - refs[i - 1])
    return refs


def unwrapped_azimuth(refs, u, length, raw_psi):
    """raw_psi (rad, from atan2) made continuous at u in [0, length] of a curve: within pi
    of the nearest of its azimuth_references `refs`."""
    ref = refs[min(max(int(round(AZIMUTH_REFERENCES * u / length)), 0), AZIMUTH_REFERENCES)]
    return ref + wrap_to_pi(raw_psi - ref)


def check_not_vertical(t0, n0, angle, what):
    """ValueError unless the tangent cos(phi) t0 + sin(phi) n0 (unit t0, n0 orthogonal)
    stays off the vertical for phi in [0, angle] (a plane curve turning by `angle` rad):
    t_z(phi) = A cos(phi - phi_star), largest at an end or at phi_star + k pi."""
    a, b = t0[2], n0[2]
    candidates = [0.0, angle]
    phi_star = math.atan2(b, a)
    for k in range(-2, 5):
        phi = phi_star + k * math.pi
        if 0.0 < phi < angle:
            candidates.append(phi)
    worst = max(abs(math.cos(p) * a + math.sin(p) * b) for p in candidates)
    if math.sqrt(max(0.0, 1.0 - worst * worst)) < MIN_COS_ELEVATION:
        raise ValueError(f'{what} passes through a vertical tangent (azimuth undefined)')


class Arc:
    """Circular arc of `radius` m in the plane of (start tangent, normal), turning by
    `angle` rad from `start` with unit tangent `tangent0` towards the unit `normal`
    (which points from the start to the centre and is orthogonal to tangent0).

    Position c - R cos(phi) n + R sin(phi) t0, tangent cos(phi) t0 + sin(phi) n,
    phi = u / R; curvature 1/R.
    """

    kind = 'arc'

    def __init__(self, start, tangent0, normal, radius, angle):
        self.start = np.asarray(start, dtype=float)
        self.t0 = unit_vector(tangent0)
        self.n0 = unit_vector(np.asarray(normal, dtype=float) - np.dot(normal, self.t0) * self.t0)
        self.radius = float(radius)
        self.angle = float(angle)
        self.length = self.radius * self.angle
        self.centre = self.start + self.radius * self.n0
        self.psi_offset = 0.0
        self._check_not_vertical()
        self._psi_refs = azimuth_references(self.tangent, self.length)

    def _check_not_vertical(self):
        check_not_vertical(self.t0, self.n0, self.angle, 'arc')

    def tangent(self, u):
        phi = u / self.radius
        return math.cos(phi) * self.t0 + math.sin(phi) * self.n0

    def point(self, u):
        phi = u / self.radius
        return self.centre - self.radius * math.cos(phi) * self.n0 \
            + self.radius * math.sin(phi) * self.t0

    def frame(self, u):
        """(x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds) at local arc length u."""
        r = self.radius
        phi = u / r
        c, s = math.cos(phi), math.sin(phi)
        t0, n0, cen = self.t0, self.n0, self.centre
        tx, ty, tz = (c * t0[0] + s * n0[0], c * t0[1] + s * n0[1], c * t0[2] + s * n0[2])
        # dt/ds = (-sin(phi) t0 + cos(phi) n0) / R
        kx, ky, kz = ((c * n0[0] - s * t0[0]) / r, (c * n0[1] - s * t0[1]) / r,
                      (c * n0[2] - s * t0[2]) / r)
        horizontal = math.hypot(tx, ty)          # = cos(theta)
        theta = math.atan2(-tz, horizontal)
        raw_psi = math.atan2(ty, tx)
        psi = unwrapped_azimuth(self._psi_refs, u, self.length, raw_psi)
        # -sin(theta) = t_z  =>  dtheta/ds = -(dt_z/ds) / cos(theta)
        dtheta_ds = -kz / horizontal
        # cos(theta) dpsi/ds = (t_x dt_y/ds - t_y dt_x/ds) / cos(theta)
        cos_theta_dpsi_ds = (tx * ky - ty * kx) / horizontal
        return (cen[0] - r * c * n0[0] + r * s * t0[0],
                cen[1] - r * c * n0[1] + r * s * t0[1],
                cen[2] - r * c * n0[2] + r * s * t0[2],
                theta, psi + self.psi_offset, dtheta_ds, cos_theta_dpsi_ds)


class Helix:
    """Helix with a vertical axis: `radius` R (m), `pitch` h (m of depth gained per turn,
    positive = descending, z increasing), `turns` N, `sense` +1 clockwise seen from above
    (psi increasing, a right turn) or -1 anticlockwise, starting at `start` with
    azimuth `heading` (rad).

    With c = sqrt(R^2 + (h / 2 pi)^2) the phase after arc length u is lambda = u / c; the
    length is 2 pi N c, the elevation theta_F = -atan(h / (2 pi R)) constant, and
    cos(theta_F) dpsi_F/ds = sense R / c^2 (the curvature R / c^2 of the helix).
    """

    kind = 'helix'

    def __init__(self, start, heading, radius, pitch, turns, sense):
        self.start = np.asarray(start, dtype=float)
        self.heading = float(heading)
        self.radius = float(radius)
        self.pitch = float(pitch)
        self.turns = float(turns)
        self.sense = 1.0 if sense > 0 else -1.0
        self.rise = self.pitch / TWO_PI          # depth per radian of phase, m
        self.c = math.hypot(self.radius, self.rise)
        self.length = TWO_PI * self.turns * self.c
        self.theta = -math.atan2(self.rise, self.radius)
        # Angle of the start point seen from the axis, and the axis itself.
        self.a0 = self.heading - self.sense * 0.5 * math.pi
        self.axis = self.start[:2] - self.radius * np.array([math.cos(self.a0),
                                                             math.sin(self.a0)])
        self.psi_offset = 0.0
        self._dpsi = self.sense / self.c
        self._cos_dpsi = self.sense * self.radius / (self.c * self.c)

    def frame(self, u):
        """(x, y, z, theta, psi, dtheta_ds, cos_theta_dpsi_ds) at local arc length u."""
        lam = u / self.c
        a = self.a0 + self.sense * lam
        return (self.axis[0] + self.radius * math.cos(a),
                self.axis[1] + self.radius * math.sin(a),
                self.start[2] + self.rise * lam,
                self.theta, self.heading + self.sense * lam + self.psi_offset,
                0.0, self._cos_dpsi)

    def tangent(self, u):
        x = self.frame(u)
        return tangent_vector(x[3], x[4])

    def point(self, u):
        return np.array(self.frame(u)[:3])


class Path3D:
    """A sequence of segments joined end to end, parametrised by arc length s in [0, L].

    Segments of zero length are dropped. The azimuth psi_F is made continuous across
    segments (multiples of 2 pi are added), so it is not wrapped.
    """

    def __init__(self, segments):
        segments = [seg for seg in segments if seg.length > LENGTH_EPS]
        if not segments:
            raise ValueError('a path needs at least one segment of non-zero length')
        self.segments = segments
        self.starts = []
        total = 0.0
        previous_psi = None
        for seg in segments:
            self.starts.append(total)
            total += seg.length
            raw = seg.frame(0.0)[4]
            if previous_psi is not None:
                seg.psi_offset = TWO_PI * round((previous_psi - raw) / TWO_PI)
            previous_psi = seg.frame(seg.length)[4]
        self.length = total

    def locate(self, s):
        """(segment index, local arc length) of the arc length s, clamped to [0, L]."""
        s = min(max(float(s), 0.0), self.length)
        index = bisect.bisect_right(self.starts, s) - 1
        index = min(max(index, 0), len(self.segments) - 1)
        u = min(s - self.starts[index], self.segments[index].length)
        return index, u

    def evaluate(self, s):
        """The PathPoint at arc length s (m), s clamped to [0, L]."""
        index, u = self.locate(s)
        x, y, z, theta, psi, dtheta, cdpsi = self.segments[index].frame(u)
        return PathPoint(np.array([x, y, z]), theta, psi, dtheta, cdpsi, index)

    def position(self, s):
        return self.evaluate(s).position

    def tangent(self, s):
        p = self.evaluate(s)
        return tangent_vector(p.theta, p.psi)

    def junctions(self):
        """Arc lengths where one segment ends and the next begins."""
        return list(self.starts[1:])

    def sample_arc_lengths(self, spacing):
        """Arc lengths at most `spacing` m apart, including 0, L and every junction."""
        if not spacing > 0.0:
            raise ValueError(f'sample spacing must be > 0 m, got {spacing}')
        values = []
        for start, seg in zip(self.starts, self.segments):
            n = max(1, int(math.ceil(seg.length / spacing)))
            values.extend(start + seg.length * i / n for i in range(n))
        values.append(self.length)
        return values

    def nearest_arc_length(self, point, spacing=0.5):
        """The arc length of the point of the path nearest to `point` (NED, m).

        Global search: the path sampled every `spacing` m, then the best sample refined
        by golden-section search over the neighbouring interval (distance is unimodal
        there for spacing well below the curvature radius).
        """
        point = np.asarray(point, dtype=float)
        samples = self.sample_arc_lengths(spacing)

        def dist2(s):
            d = self.position(s) - point
            return float(d @ d)

        best = min(range(len(samples)), key=lambda i: dist2(samples[i]))
        lo = samples[max(best - 1, 0)]
        hi = samples[min(best + 1, len(samples) - 1)]
        g = 0.5 * (math.sqrt(5.0) - 1.0)
        a, b = lo, hi
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = dist2(c), dist2(d)
        while b - a > 1e-9:
            if fc < fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = dist2(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = dist2(d)
        candidates = [samples[best], 0.5 * (a + b)]
        return min(candidates, key=dist2)


# --- Construction from waypoints -------------------------------------------------------

def format_point(point):
    return '(' + ', '.join(f'{v:g}' for v in point) + ')'


def corner_angle(t1, t2, label, what):
    """(turn angle delta rad, cos delta) of a corner from the unit direction t1 to t2;
    None for a straight corner (no turn); ConfigError naming `label` for a reversal
    (180 deg), which no `what` (fillet, transition) can join."""
    cos_delta = max(-1.0, min(1.0, float(np.dot(t1, t2))))
    delta = math.acos(cos_delta)
    if delta < 1e-12:
        return None
    if math.pi - delta < 1e-9:
        raise ConfigError(f'{label}: the path reverses there (a 180 deg turn): no {what} '
                          'can join the legs')
    return delta, cos_delta
