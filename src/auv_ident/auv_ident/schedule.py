"""The identification manoeuvres as a pure schedule: vehicle state in, actuator command out.

No ROS here: the maneuvers node (auv_ident.maneuvers_node) and the batch driver
(auv_ident.simulate) call the same `Maneuvers.command(t, eta, nu_r)` once per instant.
The schedule is a list of `Segment`s, flown in order:

1. dive: to the working depth with the depth-holding loop, until steady;
2. rpm ladder, the trim pass: each rpm of `rpm_ladder.rpm` until its speed is steady,
   depth and heading held (thrust map and surge drag; the steady speed of each rpm);
3. at each of the mission's speeds (u_rd and mission.loiter.speed), at the rpm the
   ladder gives it (`trim_rpm`: interpolated between the steps): turning circles, each
   rudder angle of `circles.rudder_fraction` (of the fin limit) to one side then the
   other, until the yaw rate is steady and the heading has turned fraction *
   `circles.turn_deg` (yaw damping and rudder effectiveness; sway from the drift angle;
   the full-rudder ones give the measured turn radius, auv_ident.measure);
4. zig-zags `zigzag.angles_deg` (10/10, 20/20: the rudder angle and the heading change
   that reverses it, the rudder clipped to the fin limit), `zigzag.switches` reversals;
5. at each speed, pitch steps: the stern plane held at each angle of
   `pitch_steps.stern_deg` for `pitch_steps.hold` s, then `pitch_steps.recover` s of
   depth holding (pitch damping, stern-plane effectiveness, the restoring moment z_g W);
   then the stern plane at its limit, nose down then nose up, until the flight-path
   elevation is steady (the measured dive and climb, and vertical radius), each
   followed by a return to the working depth until steady (as the dive);
6. depth steps: the depth loop's reference stepped through `depth_steps.depths`.

Before every manoeuvre `settle` s of straight, depth-held running at its rpm.

The plan adapts to the vehicle: a manoeuvre of ADAPTIVE kind ends when its response
has stayed within its tolerance over the last `steady_time` s (dive: depth, pitch and
speed, within `dive.band` of the working depth; ladder: the surge speed; circle: the yaw rate,
and the heading turned; full stern plane: the elevation of the track over 3
`steady_time` s), or at its bound (its duration parameter), and is then recorded as not
settled, with why (`Maneuvers.flown`, `Maneuvers.unsettled`; the node logs it, identify
reports it). A zig-zag's first leg is bounded by `zigzag.timeout`, each later one by
`zigzag.leg_factor` times the first leg's time. A full stern-plane step also ends, not
settled, `pitch_steps.margin` m from the depth band. FIXED kinds (pitch steps,
recoveries, depth steps) last their duration.

Straight runs (the dive, the ladder, the settles, the pitch and depth steps) hold the
heading they start on: rudder = sign (k_psi (psi - psi_ref) + k_r r), sign =
-sign(N_uudr) (a heeled vehicle, on its propeller torque, turns otherwise). Safety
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
    """One manoeuvre: `kind` in ADAPTIVE (it ends when steady, `duration` its bound) or
    FIXED (`duration` s), its rpm, rudder and stern angle (rad), depth reference (m),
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
    speed: float = math.nan     # m/s: the rpm is the trim pass's for it (rpm nan)
    turn: float = 0.0           # circle: heading change it needs, rad
    measure: str = ''           # '', 'trim', 'turn', 'climb', 'dive': what it measures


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
# A manoeuvre "settles" when its response has stayed within its tolerance over the last
# `steady_time` s; its duration parameter is then a bound (module docstring).
PARAMETERS = Schema({
    'u_rd': _spec("the mission's speed (config/run.yaml): the circles and the pitch and "
                  'steady climb and dive steps are flown at it', 'm/s', FLOAT, **POSITIVE),
    'mission.loiter.speed': _spec("the loiter speed (config/run.yaml): the circles and "
                                  'steps are flown at it too', 'm/s', FLOAT, **POSITIVE),
    'depth': _spec('working depth of the manoeuvres (NED, positive down)', 'm', FLOAT),
    'depth_min': _spec('shallowest depth allowed: above it the manoeuvres abort', 'm',
                       FLOAT),
    'depth_max': _spec('deepest depth allowed: below it the manoeuvres abort', 'm', FLOAT),
    'time_limit': _spec('time after the first instant at which the manoeuvres abort', 's',
                        FLOAT, **POSITIVE),
    'settle': _spec('straight, depth-held running before each manoeuvre', 's', FLOAT,
                    low=0.0),
    'steady_time': _spec('a response is steady when it stays within its tolerance this '
                         'long', 's', FLOAT, **POSITIVE),
    'dive.rpm': _spec('rpm of the dive to the working depth'),
    'dive.duration': _spec('longest the dive may take (then: not settled)', 's', FLOAT,
                           **POSITIVE),
    'dive.band': _spec('the dive is steady within this of the working depth, its depth '
                       'varying less than this', 'm', FLOAT, **POSITIVE),
    'dive.pitch_tol_deg': _spec('the dive is steady when its pitch varies less than this',
                                'deg', FLOAT, **POSITIVE),
    'rpm_ladder.rpm': _spec('rpm steps of the ladder (depth and heading held): the trim '
                            'pass, steady speed per rpm'),
    'rpm_ladder.hold': _spec('longest each rpm step may take (then: not settled)', 's',
                             FLOAT, **POSITIVE),
    'rpm_ladder.speed_tol': _spec('an rpm step is steady when its speed varies less than '
                                  'this', 'm/s', FLOAT, **POSITIVE),
    'circles.rudder_fraction': _spec('rudder angles of the circles, fractions of the fin '
                                     'limit (each flown to one side, then the other)'),
    'circles.hold': _spec('longest each turning circle may take (then: not settled)', 's',
                          FLOAT, **POSITIVE),
    'circles.turn_deg': _spec('heading change of a full-rudder circle (a fraction f of the '
                              'rudder: f times it)', 'deg', FLOAT, **POSITIVE),
    'circles.rate_tol_deg': _spec('a circle is steady when its yaw rate varies less than '
                                  'this', 'deg/s', FLOAT, **POSITIVE),
    'zigzag.rpm': _spec('rpm of the zig-zags'),
    'zigzag.angles_deg': _spec('zig-zags: rudder angle = heading change that reverses it, '
                               'deg (the rudder clipped to the fin limit)'),
    'zigzag.switches': _spec('rudder reversals of each zig-zag', kind=INT, low=1),
    'zigzag.timeout': _spec('longest the first leg of a zig-zag may take (then: not '
                            'settled, the next manoeuvre)', 's', FLOAT, **POSITIVE),
    'zigzag.leg_factor': _spec('longest each later leg may take, times the first leg',
                               '', FLOAT, **POSITIVE),
    'pitch_steps.stern_deg': _spec('stern-plane angles held open loop, deg (clipped to the '
                                   'fin limit)'),
    'pitch_steps.hold': _spec('time each stern-plane angle is held', 's', FLOAT,
                              **POSITIVE),
    'pitch_steps.recover': _spec('depth holding after each pitch step', 's', FLOAT,
                                 **POSITIVE),
    'pitch_steps.steady_max': _spec('longest a full stern-plane climb or dive may take '
                                    '(then: not settled)', 's', FLOAT, **POSITIVE),
    'pitch_steps.pitch_tol_deg': _spec('a full stern-plane climb or dive is steady when its '
                                       'flight-path elevation (over 3 steady_time) varies '
                                       'less than this', 'deg', FLOAT, **POSITIVE),
    'pitch_steps.margin': _spec('a climb or dive ends (not settled) this close to the '
                                'depth band', 'm', FLOAT, **POSITIVE),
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

    def __init__(self, values, rpm_max, source, sign_s=1.0):
        self.values, self.rpm_max, self.source = values, rpm_max, source
        self.sign_s = sign_s     # -sign(M_uuds): the depth loop's stern-plane sign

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


def _speeds(read):
    """The mission's speeds (u_rd, the loiter speed), each once, in increasing order."""
    return sorted({read.number('u_rd'), read.number('mission.loiter.speed')})


def _circles(read, speed, depth, settle, fin_max):
    """Turning circles at `speed`: each rudder fraction to one side then the other, until
    the yaw rate is steady and the heading has turned fraction * circles.turn_deg."""
    hold, turn = read.number('circles.hold'), math.radians(read.number('circles.turn_deg'))
    segments = []
    for fraction in read.angles('circles.rudder_fraction', 1.0):
        for side in (1.0, -1.0):
            rudder = side * abs(fraction) * fin_max
            segments.append(Segment(
                f'circle {math.degrees(rudder):+.1f} deg at {speed:g} m/s', 'circle',
                math.nan, hold, rudder=rudder, depth=depth, settle=settle, speed=speed,
                turn=abs(fraction) * turn, measure='turn' if abs(fraction) == 1.0 else ''))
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


def _pitch_steps(read, speed, depth, settle, fin_max):
    """Pitch steps at `speed`: each stern-plane angle held open loop, then depth holding;
    then the stern plane at its limit each way until the pitch is steady (the climb and
    the dive)."""
    hold, recover = read.number('pitch_steps.hold'), read.number('pitch_steps.recover')
    steady_max, sign = read.number('pitch_steps.steady_max'), read.sign_s
    back = read.number('dive.duration')
    at = f' at {speed:g} m/s'
    segments = []
    for stern in read.angles('pitch_steps.stern_deg'):
        delta = max(-fin_max, min(fin_max, math.radians(stern)))
        segments.append(Segment(f'stern {math.degrees(delta):+.1f} deg{at}', 'stern',
                                math.nan, hold, stern=delta, depth=depth, settle=settle,
                                speed=speed))
        segments.append(Segment('recover' + at, 'hold', math.nan, recover, depth=depth,
                                speed=speed))
    for what, nose_up in (('dive', -1.0), ('climb', 1.0)):
        # nose up: the stern plane that the depth loop gives a pitch error of -1 rad
        delta = -nose_up * sign * fin_max
        segments.append(Segment(f'{what} at full stern plane{at}', 'steady_stern', math.nan,
                                steady_max, stern=delta, depth=depth, settle=settle,
                                speed=speed, measure=what))
        segments.append(Segment('back to depth' + at, 'dive', math.nan, back, depth=depth,
                                speed=speed))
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


class Steadiness(NamedTuple):
    """When a response is steady (module docstring): the window (s) and tolerances."""

    time: float          # s
    band: float          # m: dive, about the working depth and depth range
    pitch: float         # rad: range of the pitch (dive)
    speed: float         # m/s: range of the surge speed (rpm ladder)
    rate: float          # rad/s: range of the yaw rate (circles)
    leg_factor: float    # zig-zag: a later leg's limit, times the first leg
    margin: float        # m: a full stern-plane step ends this close to the depth band
    elevation: float     # rad: range of the flight-path elevation (full stern plane)


def _steadiness(read):
    number = read.number
    return Steadiness(number('steady_time'), number('dive.band'),
                      math.radians(number('dive.pitch_tol_deg')),
                      number('rpm_ladder.speed_tol'),
                      math.radians(number('circles.rate_tol_deg')),
                      number('zigzag.leg_factor'), number('pitch_steps.margin'),
                      math.radians(number('pitch_steps.pitch_tol_deg')))


def _loops(read, vehicle):
    number = read.number
    heading = HeadingLoop(number('heading_hold.k_psi'), number('heading_hold.k_r'),
                          -math.copysign(1.0, vehicle.N_uudr))
    loop = DepthLoop(number('depth_hold.k_z'), math.radians(number('depth_hold.pitch_max_deg')),
                     number('depth_hold.k_theta'), number('depth_hold.k_q'), read.sign_s)
    return loop, heading


def plan_from_parameters(values, vehicle, source='maneuvers parameters'):
    """(segments, (DepthLoop, HeadingLoop), settings) from the node's flat parameters and
    the vehicle's limits (fin_angle_max, prop_rpm_max, the signs of M_uuds and N_uudr).
    ValueError naming the parameter for a value out of its range."""
    fin_max = vehicle.fin_angle_max
    read = _Values(values, vehicle.prop_rpm_max, source, -math.copysign(1.0, vehicle.M_uuds))
    number = read.number
    depth, lo, hi = number('depth'), number('depth_min'), number('depth_max')
    if not lo < depth < hi:
        raise ValueError(f'{source}: depth_min < depth < depth_max must hold, got '
                         f'{lo!r} < {depth!r} < {hi!r}')
    settle = number('settle')
    segments = [Segment('dive', 'dive', read.rpms('dive.rpm')[0], number('dive.duration'),
                        depth=depth)]
    hold = number('rpm_ladder.hold')
    for rpm in read.rpms('rpm_ladder.rpm'):
        segments.append(Segment(f'rpm {rpm:g}', 'ladder', rpm, hold, depth=depth,
                                measure='trim'))
    speeds = _speeds(read)
    for speed in speeds:
        segments += _circles(read, speed, depth, settle, fin_max)
    segments += _zigzags(read, depth, settle, fin_max)
    for speed in speeds:
        segments += _pitch_steps(read, speed, depth, settle, fin_max)
    segments += _depth_steps(read, lo, hi)
    return segments, _loops(read, vehicle), {
        'depth_min': lo, 'depth_max': hi, 'time_limit': number('time_limit'),
        'fin_max': fin_max, 'rpm_max': vehicle.prop_rpm_max, 'steady': _steadiness(read)}


ADAPTIVE = ('dive', 'ladder', 'circle', 'zigzag', 'steady_stern')   # end when steady
FIXED = ('hold', 'stern', 'depth')                                   # end after duration


class Flown(NamedTuple):
    """A manoeuvre as flown: its segment's name, kind, speed and measure, the rpm flown,
    its start (after its settle) and end (s), whether its response settled (FIXED ones:
    always) and, if not, why; `trim` the steady speed of an rpm step (m/s, else nan)."""

    name: str
    kind: str
    speed: float
    measure: str
    rpm: float
    start: float
    end: float
    settled: bool
    note: str = ''
    trim: float = math.nan


def trim_rpm(trim, speed, rpm_max):
    """The rpm of `speed` (m/s) from the trim pass [(rpm, steady speed)]: interpolated
    between the steps, beyond them proportional to the nearest one (the speed grows
    about linearly with the rpm), at most rpm_max. ValueError without any step."""
    steps = sorted((u, rpm) for rpm, u in trim if math.isfinite(u) and u > 0.0)
    if not steps:
        raise ValueError('no steady speed on the rpm ladder: the rpm of a speed is unknown')
    speeds, rpms = [u for u, _ in steps], [r for _, r in steps]
    if speed <= speeds[0]:
        rpm = rpms[0] * speed / speeds[0]
    elif speed >= speeds[-1]:
        rpm = rpms[-1] * speed / speeds[-1]
    else:
        k = next(i for i in range(1, len(speeds)) if speeds[i] >= speed)
        w = (speed - speeds[k - 1]) / (speeds[k] - speeds[k - 1])
        rpm = rpms[k - 1] + w * (rpms[k] - rpms[k - 1])
    return min(rpm, rpm_max)


class _Window:
    """The last `length` s of a response: steady when it spans `length` s and each
    quantity's range is within its tolerance."""

    def __init__(self, length):
        self.length, self.items = length, []

    def steady(self, t, values, tolerances):
        self.items.append((t, values))
        while t - self.items[0][0] > self.length:
            self.items.pop(0)
        if t - self.items[0][0] < self.length - 1e-9:
            return False
        columns = list(zip(*(v for _, v in self.items)))
        return all(max(c) - min(c) <= tol for c, tol in zip(columns, tolerances))

    def mean(self, index):
        return sum(v[index] for _, v in self.items) / len(self.items)


class Maneuvers:
    """Flies `segments` in order; `command(t, eta, nu_r)` once per instant (t in s,
    increasing; eta = [x y z phi theta psi], nu_r = [u_r v_r w_r p q r]). `flown`: the
    manoeuvres ended so far (Flown), `unsettled` those whose response did not settle."""

    def __init__(self, segments, loops, depth_min, depth_max, time_limit, fin_max,
                 rpm_max, steady):
        self.segments = list(segments)
        self.loop, self.heading = loops
        self.depth_min, self.depth_max = depth_min, depth_max
        self.time_limit, self.fin_max, self.rpm_max = time_limit, fin_max, rpm_max
        self.steady = steady
        self.index = 0
        self.t0 = None           # first instant
        self.flown = []
        self.trim = []           # [(rpm, steady speed m/s)] of the rpm ladder
        self.done = False
        self._reset(None)

    def _reset(self, t):
        """The state of a segment starting at t (its settle included)."""
        self.seg_t0 = t
        self.psi_ref = None      # straight runs: the heading held (that of their start)
        self.psi0 = None         # zig-zag: heading at its start
        self.psi_last = None     # circle: the previous heading, and the change since
        self.turned = 0.0
        self.rudder_sign = 1.0   # zig-zag: the rudder's side now
        self.response = 0.0      # zig-zag: sign of the heading change of a + rudder
        self.reversals = 0
        self.legs = []           # zig-zag: the instants of its reversals
        self.window = _Window(self.steady.time)
        self.track = []          # full stern-plane steps: [(t, x, y, z)]
        self.rpm = None          # the segment's rpm (a speed's: from the trim pass)

    @property
    def duration(self):
        """The planned time at most, s (each manoeuvre at its bound; a zig-zag's legs at
        the first leg's)."""
        return sum(s.settle + s.duration * (1.0 + (s.switches * self.steady.leg_factor
                                                   if s.kind == 'zigzag' else 0.0))
                   for s in self.segments)

    @property
    def unsettled(self):
        return [f for f in self.flown if not f.settled]

    def check(self, t, eta):
        """Abort unless the vehicle is in its depth band and within the time limit."""
        z = float(eta[2])
        if not self.depth_min <= z <= self.depth_max:
            raise Abort(f'depth {z:.2f} m at t = {t:.2f} s is outside the band '
                        f'[{self.depth_min:g}, {self.depth_max:g}] m')
        if self.t0 is not None and t - self.t0 > self.time_limit:
            raise Abort(f'time limit {self.time_limit:g} s reached at t = {t:.2f} s')

    def _segment_rpm(self, seg):
        if math.isfinite(seg.rpm):
            return seg.rpm
        try:
            return trim_rpm(self.trim, seg.speed, self.rpm_max)
        except ValueError as error:
            raise Abort(f'{seg.name}: {error}') from None

    def _next(self, t, settled, note=''):
        seg = self.segments[self.index]
        trim = self.window.mean(0) if seg.kind == 'ladder' and self.window.items else math.nan
        if seg.kind == 'ladder':
            self.trim.append((seg.rpm, trim))
        self.flown.append(Flown(seg.name, seg.kind, seg.speed, seg.measure, self.rpm,
                                self.seg_t0 + seg.settle, t, settled, note, trim))
        self.index += 1
        self._reset(t)
        if self.index >= len(self.segments):
            self.done = True

    def command(self, t, eta, nu_r):
        """The Command of instant t (SAFE once done); raises Abort (the caller commands
        SAFE)."""
        t = self.now = float(t)
        if self.t0 is None:
            self.t0 = self.seg_t0 = t
        self.check(t, eta)
        while not self.done:
            seg = self.segments[self.index]
            if self.rpm is None:
                self.rpm = self._segment_rpm(seg)
            elapsed = t - self.seg_t0 - seg.settle
            ended = None if elapsed < 0.0 else self._ended(seg, t, elapsed, eta, nu_r)
            if ended is None:
                break
            self._next(t, *ended)
        if self.done:
            return SAFE
        return self._command(seg, elapsed, eta, nu_r)

    def _command(self, seg, elapsed, eta, nu_r):
        z, theta, psi = float(eta[2]), float(eta[4]), float(eta[5])
        q, r = float(nu_r[4]), float(nu_r[5])
        stern = self.loop.stern_plane(seg.depth, z, theta, q, self.fin_max)
        if elapsed < 0.0 or (seg.kind != 'zigzag' and seg.rudder == 0.0):
            if self.psi_ref is None:
                self.psi_ref = psi
            rudder = self.heading.rudder(self.psi_ref, psi, r, self.fin_max)
        else:
            rudder = seg.rudder
        if elapsed < 0.0:        # settling: straight and level at the segment's rpm
            return Command(self.rpm, stern, rudder, f'{seg.name} (settle)')
        if seg.kind in ('stern', 'steady_stern'):
            stern = seg.stern
        elif seg.kind == 'zigzag':
            rudder = self._zigzag(seg, psi)
        return Command(self.rpm, stern, rudder, seg.name)

    def _ended(self, seg, t, elapsed, eta, nu_r):
        """None while `seg` goes on, else (settled, why not)."""
        if seg.kind == 'zigzag':
            return self._zigzag_ended(seg, t, elapsed)
        steady = self._steady(seg, t, eta, nu_r)
        if steady is True:
            return True, ''
        if steady:                  # a reason to stop before it settled
            return False, steady
        if elapsed >= seg.duration:
            return (True, '') if seg.kind in FIXED else (
                False, f'not steady after {seg.duration:g} s (its bound)')
        return None

    def _steady(self, seg, t, eta, nu_r):
        """True once the response of `seg` is steady; a str to stop it unsettled; else
        False."""
        s, z, theta = self.steady, float(eta[2]), float(eta[4])
        if seg.kind == 'dive':
            return self.window.steady(t, (z, theta, float(nu_r[0])),
                                      (s.band, s.pitch, s.speed)) \
                and abs(z - seg.depth) <= s.band
        if seg.kind == 'ladder':
            return self.window.steady(t, (float(nu_r[0]),), (s.speed,))
        if seg.kind == 'circle':
            psi = float(eta[5])
            if self.psi_last is not None:
                self.turned += wrap_to_pi(psi - self.psi_last)
            self.psi_last = psi
            return self.window.steady(t, (float(nu_r[5]),), (s.rate,)) \
                and abs(self.turned) >= seg.turn
        if seg.kind == 'steady_stern':
            if not self.depth_min + s.margin < z < self.depth_max - s.margin:
                return (f'within {s.margin:g} m of the depth band at {z:.1f} m before its '
                        'pitch was steady')
            return self.window.steady(t, (self._elevation(t, eta),), (s.elevation,))
        return False

    def _elevation(self, t, eta):
        """Flight-path elevation (rad, up > 0) of the track over the last 3 steady_time s
        (the mean over a pitch oscillation of the vehicle)."""
        self.track.append((t, float(eta[0]), float(eta[1]), float(eta[2])))
        while t - self.track[0][0] > 3.0 * self.steady.time:
            self.track.pop(0)
        t0, x0, y0, z0 = self.track[0]
        return math.atan2(-(float(eta[2]) - z0), math.hypot(float(eta[0]) - x0,
                                                           float(eta[1]) - y0))

    def _zigzag_ended(self, seg, t, elapsed):
        """A zig-zag ends after its reversals, or unsettled when a leg outlasts its limit
        (the first: the segment's duration; a later one: leg_factor times the first)."""
        if self.reversals > seg.switches:
            return True, ''
        start = self.legs[-1] if self.legs else t - elapsed
        if not self.legs:
            limit = seg.duration
        else:
            first = self.legs[0] - (t - elapsed)
            limit = self.steady.leg_factor * first
        if t - start > limit:
            return False, (f'leg {len(self.legs) + 1} not reversed within {limit:.0f} s '
                           f'after {self.reversals} reversals')
        return None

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
            self.legs.append(self.now)
        return self.rudder_sign * seg.rudder
