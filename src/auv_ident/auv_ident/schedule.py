"""The identification manoeuvres as a pure schedule: vehicle state in, actuator command out.

No ROS here: the maneuvers node (auv_ident.maneuvers_node) and the batch driver
(auv_ident.simulate) call the same `Maneuvers.command(t, eta, nu_r)` once per instant.
The schedule is a list of `Segment`s, flown in order:

1. dive: to the working depth with the depth-holding loop;
2. rpm ladder: each rpm of `rpm_ladder.rpm` held for `rpm_ladder.hold` s, fins by the
   depth loop, heading held (thrust map and surge drag from the steady speeds and the
   accelerations between them);
3. turning circles: each rudder angle of `circles.rudder_fraction` (of the fin limit)
   to one side then the other, `circles.hold` s each (yaw damping and rudder
   effectiveness; sway from the drift angle);
4. zig-zags `zigzag.angles_deg` (10/10, 20/20: the rudder angle and the heading change
   that reverses it, the rudder clipped to the fin limit), `zigzag.switches` reversals;
5. pitch steps: the stern plane held at each angle of `pitch_steps.stern_deg` for
   `pitch_steps.hold` s, then `pitch_steps.recover` s of depth holding (pitch damping,
   stern-plane effectiveness, the restoring moment z_g W);
6. depth steps: the depth loop's reference stepped through `depth_steps.depths`.

Before every manoeuvre `settle` s of straight, depth-held running at its rpm. Straight
runs (the dive, the ladder, the settles, the pitch and depth steps) hold the heading
they start on: rudder = sign (k_psi (psi - psi_ref) + k_r r), sign = -sign(N_uudr) (a
heeled vehicle, on its propeller torque, turns otherwise). Safety
(`check`): a depth outside `[depth_min, depth_max]` or more than `time_limit` s since the
start aborts; the caller then commands `SAFE` (propeller stopped, fins neutral), as it
does at the end.

The depth-holding loop (inner loop of the stern plane): a pitch reference
theta_d = clip(-k_z (z_d - z), +-pitch_max) (nose down to go deeper, NED) and
delta_s = sign * (k_theta (theta - theta_d) + k_q q), with sign = -sign(M_uuds) so that
a positive error pitches the nose down whatever the vehicle's fin convention.
Zig-zag reversals are sign-agnostic too: the heading change a rudder angle gives is
learnt on the first leg.
"""

import math
from typing import NamedTuple

from auv_common.angles import wrap_to_pi
from auv_common.schema import ANY, FLOAT, INT, POSITIVE, Schema, Spec


class Command(NamedTuple):
    """Propeller rpm, stern plane and rudder (rad), and the segment flown ('' at the end)."""

    rpm: float
    stern_plane: float
    rudder: float
    segment: str


SAFE = Command(0.0, 0.0, 0.0, '')


class Abort(Exception):
    """The manoeuvres must stop (depth band, time limit): the message says why."""


class Segment(NamedTuple):
    """One manoeuvre: `kind` in ('hold', 'zigzag', 'stern', 'depth'), its rpm, rudder
    and stern angle (rad), depth reference (m), duration (s; a zigzag's time limit),
    the zigzag's heading change (rad) and reversals, and `settle` s of straight running
    before it."""

    name: str
    kind: str
    rpm: float
    duration: float
    rudder: float = 0.0
    stern: float = 0.0
    depth: float = math.nan
    angle: float = 0.0
    switches: int = 0
    settle: float = 0.0


class HeadingLoop(NamedTuple):
    """Gains of the heading-holding loop of the straight runs (module docstring)."""

    k_psi: float        # rad of rudder per rad of heading error
    k_r: float          # rad of rudder per rad/s of yaw rate
    sign: float         # -sign(N_uudr)

    def rudder(self, psi_ref, psi, r, fin_max):
        delta = self.sign * (self.k_psi * wrap_to_pi(float(psi - psi_ref)) + self.k_r * r)
        return max(-fin_max, min(fin_max, delta))


class DepthLoop(NamedTuple):
    """Gains of the depth-holding loop (module docstring)."""

    k_z: float          # rad of pitch reference per m of depth error
    pitch_max: float    # rad
    k_theta: float      # rad of stern plane per rad of pitch error
    k_q: float          # rad of stern plane per rad/s of pitch rate
    sign: float         # -sign(M_uuds)

    def stern_plane(self, depth_ref, z, theta, q, fin_max):
        theta_d = max(-self.pitch_max, min(self.pitch_max, -self.k_z * (depth_ref - z)))
        delta = self.sign * (self.k_theta * (theta - theta_d) + self.k_q * q)
        return max(-fin_max, min(fin_max, delta))


_PLAN = 'the manoeuvre plan is fixed at start'


def _spec(description, unit='', kind=ANY, **bounds):
    """A manoeuvre parameter's Spec: read-only (the plan is fixed at start)."""
    return Spec(description, unit, kind=kind, read_only=_PLAN, **bounds)


# The manoeuvres' parameters (the maneuvers node declares them with its own): the
# numbers' bounds here, the vehicle's limits (rpm, fin angles) in plan_from_parameters.
PARAMETERS = Schema({
    'depth': _spec('working depth of the manoeuvres (NED, positive down)', 'm', FLOAT),
    'depth_min': _spec('shallowest depth allowed: above it the manoeuvres abort', 'm',
                       FLOAT),
    'depth_max': _spec('deepest depth allowed: below it the manoeuvres abort', 'm', FLOAT),
    'time_limit': _spec('time after the first instant at which the manoeuvres abort', 's',
                        FLOAT, **POSITIVE),
    'settle': _spec('straight, depth-held running before each manoeuvre', 's', FLOAT,
                    low=0.0),
    'dive.rpm': _spec('rpm of the dive to the working depth'),
    'dive.duration': _spec('duration of the dive to the working depth', 's', FLOAT,
                           **POSITIVE),
    'rpm_ladder.rpm': _spec('rpm steps of the ladder (depth and heading held)'),
    'rpm_ladder.hold': _spec('time each rpm step is held', 's', FLOAT, **POSITIVE),
    'circles.rpm': _spec('rpm of the turning circles'),
    'circles.rudder_fraction': _spec('rudder angles of the circles, fractions of the fin '
                                     'limit (each flown to one side, then the other)'),
    'circles.hold': _spec('time each turning circle is held', 's', FLOAT, **POSITIVE),
    'zigzag.rpm': _spec('rpm of the zig-zags'),
    'zigzag.angles_deg': _spec('zig-zags: rudder angle = heading change that reverses it, '
                               'deg (the rudder clipped to the fin limit)'),
    'zigzag.switches': _spec('rudder reversals of each zig-zag', kind=INT, low=1),
    'zigzag.timeout': _spec('longest a zig-zag may take (then the next manoeuvre)', 's',
                            FLOAT, **POSITIVE),
    'pitch_steps.rpm': _spec('rpm of the pitch steps'),
    'pitch_steps.stern_deg': _spec('stern-plane angles held open loop, deg (clipped to the '
                                   'fin limit)'),
    'pitch_steps.hold': _spec('time each stern-plane angle is held', 's', FLOAT,
                              **POSITIVE),
    'pitch_steps.recover': _spec('depth holding after each pitch step', 's', FLOAT,
                                 **POSITIVE),
    'depth_steps.rpm': _spec('rpm of the depth steps'),
    'depth_steps.depths': _spec('depth references stepped through, m'),
    'depth_steps.hold': _spec('time each depth reference is held', 's', FLOAT, **POSITIVE),
    'depth_hold.k_z': _spec('depth loop: pitch reference per depth error', 'rad/m', FLOAT,
                            **POSITIVE),
    'depth_hold.pitch_max_deg': _spec('depth loop: largest pitch reference', 'deg', FLOAT,
                                      **POSITIVE),
    'depth_hold.k_theta': _spec('depth loop: stern plane per pitch error', 'rad/rad', FLOAT,
                                **POSITIVE),
    'depth_hold.k_q': _spec('depth loop: stern plane per pitch rate', 'rad/(rad/s)', FLOAT,
                            low=0.0),
    'heading_hold.k_psi': _spec('heading loop of the straight runs: rudder per heading '
                                'error', 'rad/rad', FLOAT, low=0.0),
    'heading_hold.k_r': _spec('heading loop: rudder per yaw rate', 'rad/(rad/s)', FLOAT,
                              low=0.0),
})


class _Values:
    """The node's flat parameters read with their checks: ValueError naming the parameter."""

    def __init__(self, values, rpm_max, source):
        self.values, self.rpm_max, self.source = values, rpm_max, source

    def number(self, key):
        """The value of `key` checked against its Spec (the project's number check)."""
        return PARAMETERS.check_one(key, self.values[key], self.source)

    def rpms(self, key):
        """The rpm (or list of rpm) of `key`, each in (0, prop_rpm_max]."""
        value = self.values[key]
        items = [float(v) for v in value] if isinstance(value, list) else [float(value)]
        if not items or not all(math.isfinite(v) and 0.0 < v <= self.rpm_max for v in items):
            raise ValueError(f'{self.source}: {key}: rpm must be in (0, prop_rpm_max = '
                             f'{self.rpm_max:g}], got {value!r}')
        return items

    def angles(self, key, limit=math.inf):
        """The list of `key`, each non-zero and at most `limit` in size."""
        items = [float(v) for v in self.values[key]]
        if not all(math.isfinite(v) and 0.0 < abs(v) <= limit for v in items):
            raise ValueError(f'{self.source}: {key}: must be non-zero and at most {limit:g} '
                             f'in size, got {self.values[key]!r}')
        return items


def _circles(read, depth, settle, fin_max):
    """Turning circles: each rudder fraction to one side then the other."""
    rpm, hold = read.rpms('circles.rpm')[0], read.number('circles.hold')
    segments = []
    for fraction in read.angles('circles.rudder_fraction', 1.0):
        for side in (1.0, -1.0):
            rudder = side * abs(fraction) * fin_max
            segments.append(Segment(f'circle {math.degrees(rudder):+.1f} deg', 'hold', rpm,
                                    hold, rudder=rudder, depth=depth, settle=settle))
    return segments


def _zigzags(read, depth, settle, fin_max):
    """Zig-zags: the rudder angle (clipped to the fin limit) and the heading change that
    reverses it."""
    rpm, timeout = read.rpms('zigzag.rpm')[0], read.number('zigzag.timeout')
    switches = read.number('zigzag.switches')
    segments = []
    for angle in read.angles('zigzag.angles_deg', 90.0):
        a = math.radians(abs(angle))
        segments.append(Segment(f'zigzag {abs(angle):g}/{abs(angle):g}', 'zigzag', rpm,
                                timeout, rudder=min(a, fin_max), depth=depth, angle=a,
                                switches=switches, settle=settle))
    return segments


def _pitch_steps(read, depth, settle, fin_max):
    """Pitch steps: each stern-plane angle held open loop, then depth holding."""
    rpm, hold = read.rpms('pitch_steps.rpm')[0], read.number('pitch_steps.hold')
    recover = read.number('pitch_steps.recover')
    segments = []
    for stern in read.angles('pitch_steps.stern_deg'):
        delta = max(-fin_max, min(fin_max, math.radians(stern)))
        segments.append(Segment(f'stern {math.degrees(delta):+.1f} deg', 'stern', rpm, hold,
                                stern=delta, depth=depth, settle=settle))
        segments.append(Segment('recover', 'hold', rpm, recover, depth=depth))
    return segments


def _depth_steps(read, lo, hi):
    """Depth steps: each depth reference, inside (depth_min, depth_max), held."""
    rpm, hold = read.rpms('depth_steps.rpm')[0], read.number('depth_steps.hold')
    segments = []
    for target in (float(v) for v in read.values['depth_steps.depths']):
        if not lo < target < hi:
            raise ValueError(f'{read.source}: depth_steps.depths: {target!r} is outside '
                             f'(depth_min, depth_max) = ({lo!r}, {hi!r})')
        segments.append(Segment(f'depth {target:g} m', 'depth', rpm, hold, depth=target))
    return segments


def plan_from_parameters(values, vehicle, source='maneuvers parameters'):
    """(segments, (DepthLoop, HeadingLoop), settings) from the node's flat parameters and
    the vehicle's limits (fin_angle_max, prop_rpm_max, the signs of M_uuds and N_uudr).
    ValueError naming the parameter for a value out of its range."""
    fin_max = vehicle.fin_angle_max
    read = _Values(values, vehicle.prop_rpm_max, source)
    number = read.number
    depth, lo, hi = number('depth'), number('depth_min'), number('depth_max')
    if not lo < depth < hi:
        raise ValueError(f'{source}: depth_min < depth < depth_max must hold, got '
                         f'{lo!r} < {depth!r} < {hi!r}')
    settle = number('settle')
    segments = [Segment('dive', 'hold', read.rpms('dive.rpm')[0], number('dive.duration'),
                        depth=depth)]
    hold = number('rpm_ladder.hold')
    for rpm in read.rpms('rpm_ladder.rpm'):
        segments.append(Segment(f'rpm {rpm:g}', 'hold', rpm, hold, depth=depth))
    segments += _circles(read, depth, settle, fin_max)
    segments += _zigzags(read, depth, settle, fin_max)
    segments += _pitch_steps(read, depth, settle, fin_max)
    segments += _depth_steps(read, lo, hi)
    heading = HeadingLoop(number('heading_hold.k_psi'),
                          number('heading_hold.k_r'),
                          -math.copysign(1.0, vehicle.N_uudr))
    loop = DepthLoop(number('depth_hold.k_z'), math.radians(number('depth_hold.pitch_max_deg')),
                     number('depth_hold.k_theta'), number('depth_hold.k_q'),
                     -math.copysign(1.0, vehicle.M_uuds))
    return segments, (loop, heading), {'depth_min': lo, 'depth_max': hi,
                            'time_limit': number('time_limit'), 'fin_max': fin_max}


class Maneuvers:
    """Flies `segments` in order; `command(t, eta, nu_r)` once per instant (t in s,
    increasing; eta = [x y z phi theta psi], nu_r = [u_r v_r w_r p q r])."""

    def __init__(self, segments, loops, depth_min, depth_max, time_limit, fin_max):
        self.segments = list(segments)
        self.loop, self.heading = loops
        self.psi_ref = None      # straight runs: the heading held (that of their start)
        self.depth_min, self.depth_max = depth_min, depth_max
        self.time_limit = time_limit
        self.fin_max = fin_max
        self.index = 0
        self.t0 = None           # first instant
        self.seg_t0 = None       # start of the current segment (its settle included)
        self.psi0 = None         # zig-zag: heading at its start
        self.rudder_sign = 1.0   # zig-zag: the rudder's side now
        self.response = 0.0      # zig-zag: sign of the heading change of a + rudder
        self.reversals = 0
        self.done = False

    @property
    def duration(self):
        """The planned time, s (zig-zags at their time limit)."""
        return sum(s.duration + s.settle for s in self.segments)

    def check(self, t, eta):
        """Abort unless the vehicle is in its depth band and within the time limit."""
        z = float(eta[2])
        if not self.depth_min <= z <= self.depth_max:
            raise Abort(f'depth {z:.2f} m at t = {t:.2f} s is outside the band '
                        f'[{self.depth_min:g}, {self.depth_max:g}] m')
        if self.t0 is not None and t - self.t0 > self.time_limit:
            raise Abort(f'time limit {self.time_limit:g} s reached at t = {t:.2f} s')

    def _next(self, t):
        self.index += 1
        self.seg_t0 = t
        self.psi0 = None
        self.psi_ref = None
        self.reversals = 0
        self.rudder_sign = 1.0
        self.response = 0.0
        if self.index >= len(self.segments):
            self.done = True

    def command(self, t, eta, nu_r):
        """The Command of instant t (SAFE once done); raises Abort (the caller commands
        SAFE)."""
        t = float(t)
        if self.t0 is None:
            self.t0 = self.seg_t0 = t
        self.check(t, eta)
        while not self.done:
            seg = self.segments[self.index]
            elapsed = t - self.seg_t0 - seg.settle
            if elapsed >= seg.duration or (seg.kind == 'zigzag'
                                           and self.reversals > seg.switches):
                self._next(t)
                continue
            break
        if self.done:
            return SAFE
        z, theta, psi = float(eta[2]), float(eta[4]), float(eta[5])
        q, r = float(nu_r[4]), float(nu_r[5])
        stern = self.loop.stern_plane(seg.depth, z, theta, q, self.fin_max)
        straight = elapsed < 0.0 or (seg.kind != 'zigzag' and seg.rudder == 0.0)
        if straight:
            if self.psi_ref is None:
                self.psi_ref = psi
            rudder = self.heading.rudder(self.psi_ref, psi, r, self.fin_max)
        else:
            rudder = seg.rudder
        if elapsed < 0.0:        # settling: straight and level at the segment's rpm
            return Command(seg.rpm, stern, rudder, f'{seg.name} (settle)')
        if seg.kind == 'stern':
            stern = seg.stern
        elif seg.kind == 'zigzag':
            rudder = self._zigzag(seg, psi)
        return Command(seg.rpm, stern, rudder, seg.name)

    def _zigzag(self, seg, psi):
        """The rudder of a zig-zag: +rudder until the heading has changed by `angle`
        the way a + rudder turns the vehicle, then -rudder until it has changed as far
        the other way, and so on."""
        if self.psi0 is None:
            self.psi0 = psi
        change = wrap_to_pi(float(psi - self.psi0))
        if self.response == 0.0:
            if abs(change) > math.radians(1.0):
                self.response = math.copysign(1.0, change)
        elif self.rudder_sign * self.response * change >= seg.angle:
            self.rudder_sign = -self.rudder_sign
            self.reversals += 1
        return self.rudder_sign * seg.rudder
