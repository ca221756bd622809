"""Can the vehicle fly this path? The path against what the vehicle holds at u_rd.

Pure Python (math + numpy), no ROS. `maneuver_limits(vehicle, u_rd)` gives, at the
relative surge speed u_r = u_rd, the steady states of the coupled 6-DOF model of the
plant (auv_common.vehicle_model, docs/method.md (2): Prestero's REMUS-100) with a fin at
its limit:

- turn: level, rudder at +-fin_angle_max, unknowns (X, v, r) solving the surge, sway and
  yaw force balance -> the smallest turn radius sqrt(u^2 + v^2) / |r| (relative to the
  water);
- climb and dive: straight (q = 0), stern plane at -+fin_angle_max: (X, w) solving the
  surge and heave balance at each pitch theta, from level towards where the fin pushes,
  up to the pitch where the pitch moment balances too -> the steepest flight-path
  elevation theta - atan(w / u) the vehicle holds (where the fins overpower the
  restoring moment z_g W sin(theta) at every pitch, the model's THETA_LIMIT, 85 deg);
- pitch: level, stern plane at its limit, unknowns (X, w, q) -> the smallest radius
  sqrt(u^2 + w^2) / |q| in the vertical plane (at theta = 0; the restoring moment helps a
  pull-out of a dive and opposes a push-over, which this level value does not show).
  A vehicle that holds little pitch (weak fins, a strong restoring moment) does not reach
  that pitch rate between its steepest dive and climb: the radius at the level instant
  of that reversal (the stern plane moved at its rate limit, the coupled model
  integrated) counts where it is more than 1 % larger. Fossen's REMUS-100, identified
  (docs/ident.md): 7.90 m level, 8.50 m reversing, 9.39 m flown.

Speed: the limits are at u_rd with the thrust each steady state needs. Where the
propeller cannot give the steepest climb's or dive's thrust at prop_rpm_max, that limit
is the one at the speed the propeller holds there (ManeuverLimits.speed): a fin moment
growing with u^2 against a restoring moment that does not, the climb falls with the
speed. The radii do not depend on the speed.

Why the coupled model and not the decoupled model (3) of the autopilot: (3) has no sway-
yaw or heave-pitch coupling, so it leaves out the body's Munk moment (M_uw u w, N_uv u v)
and lift, which at u_r = 1 m/s add about 1.3 times the stern plane's own moment: (3)
would hold only 14 deg of climb and refuse the paper's helix (17.7 deg), which the vehicle
flies. Roll is not solved: the plant, rudder held at its limit, heels by 4 deg and turns
on the trim's radius to 0.05 % (tests/test_path_feasibility.py).

`check_path(path, limits, current)` compares every segment of a geometry.Path3D with
them: |cos(theta_F) dpsi_F/ds| <= 1 / turn radius, |dtheta_F/ds| <= 1 / pitch radius,
and -dive <= theta_F <= climb, over ground in a current of up to `current` m/s (the
mission's: auv_path.parameters.mission_current, the scenario's current with a margin or
path.feasibility_current as given), and returns a Finding per segment and quantity that
exceeds its limit, naming the segment by its waypoints. The figures are the steady
states with a fin at its limit: the limits of what the vehicle can follow at all, with
no margin left for the model error or for a crab angle that changes in a turn.

`measured(limits, figures, where)` puts in their place what the vehicle was measured to
hold at u_rd (auv_path.measured: an identified vehicle file's table), where the model's
radii, which do not change with the speed, would not say it; ManeuverLimits.source names
which the figures are.
"""

import functools
import math
from typing import NamedTuple

import numpy as np

from auv_common import propeller
from auv_common.params import ConfigError
from auv_common.vehicle_model import (THETA_LIMIT, coupled_coefficients, coupled_rhs,
                                      generalized_force)

MODES = ('warn', 'refuse')      # path.feasibility
_SAMPLE_SPACING = 0.5           # m between the samples of a segment (at least 9 per segment)


class ManeuverLimits(NamedTuple):
    """What the vehicle holds at u_rd (m/s) with a fin at fin_angle_max (rad):
    turn_radius and pitch_radius (m), climb and dive (rad, flight-path elevation);
    speed (m/s): the speed the propeller holds in the steepest climb or dive, the lower
    (u_rd if it holds u_rd; below, climb and dive are those at that speed)."""

    u_rd: float
    fin_angle_max: float
    turn_radius: float
    pitch_radius: float
    climb: float
    dive: float
    speed: float
    source: str = "the model's steady states (vehicle.*)"

    def speed_note(self):
        """'' or ' (at full rpm the propeller holds only ... m/s in the climb)'."""
        return ('' if self.speed >= self.u_rd else
                f' (at full rpm the propeller holds only {self.speed:.2f} m/s in the climb)')

    def describe(self):
        return (f'at u_rd = {self.u_rd:g} m/s with a fin at {math.degrees(self.fin_angle_max):g} '
                f'deg: turn radius >= {self.turn_radius:.2f} m, vertical radius >= '
                f'{self.pitch_radius:.2f} m, climb <= {math.degrees(self.climb):.1f} deg, '
                f'dive <= {math.degrees(self.dive):.1f} deg' + self.speed_note()
                + f' ({self.source})')


class Finding(NamedTuple):
    """One segment asking for more than the vehicle holds: `what` is 'turn radius',
    'vertical radius', 'climb' or 'dive'; needed and possible in m or rad; s (m) where
    the segment asks the most."""

    segment: int
    label: str
    what: str
    needed: float
    possible: float
    s: float

    def message(self, limits, current=0.0, current_source=''):
        """The finding in one sentence: the segment, what it asks, what the vehicle
        holds (over ground in `current` m/s, said to come from `current_source`) and
        where the limits come from (limits.source)."""
        where = f'{self.label} (s = {self.s:.1f} m)'
        water = (f' in a {current:.3g} m/s current' if current > 0.0 else ' in still water')
        tail = (f'at u_rd = {limits.u_rd:g} m/s'
                + (water + (f' ({current_source})' if current_source else '')
                   if current > 0.0 or current_source else '')
                + f' (a fin at its limit, {math.degrees(limits.fin_angle_max):g} deg; '
                + f'{limits.source})' + limits.speed_note())
        if self.what in ('climb', 'dive'):
            return (f'{where} {"climbs" if self.what == "climb" else "dives"} at '
                    f'{math.degrees(self.needed):.1f} deg; the vehicle holds at most '
                    f'{math.degrees(self.possible):.1f} deg {tail}')
        return (f'{where} needs a {self.what} of {self.needed:.2f} m; the smallest the '
                f'vehicle holds is {self.possible:.2f} m {tail}')


def _newton(residual, x0, tol=1e-12, iterations=60):
    """A root of residual (R^n -> R^n) from x0, finite-difference Jacobian; None if it
    does not converge or leaves the finite numbers."""
    x = np.array(x0, dtype=float)
    for _ in range(iterations):
        r = residual(x)
        if not np.all(np.isfinite(r)):
            return None
        if np.max(np.abs(r)) < tol:
            return x
        jac = np.empty((x.size, x.size))
        for j in range(x.size):
            h = 1e-7 * max(1.0, abs(x[j]))
            step = np.zeros(x.size)
            step[j] = h
            jac[:, j] = (residual(x + step) - r) / h
        try:
            x = x - np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            return None
    return x if np.max(np.abs(residual(x))) < 1e-9 else None


@functools.lru_cache(maxsize=32)
def maneuver_limits(vehicle, u_rd):
    """ManeuverLimits of a VehicleParams at u_r = u_rd (m/s, > 0); see the module
    docstring. Where the propeller cannot give the thrust the steepest climb or dive
    needs at u_rd (at prop_rpm_max), that limit is the one at the speed it holds there
    (bisection: the thrust grows with the speed), and `speed` is the lower such speed
    (u_rd where the propeller holds u_rd). ConfigError if u_rd is not a finite number
    > 0."""
    if isinstance(u_rd, bool) or not (isinstance(u_rd, (int, float)) and math.isfinite(u_rd)
                                      and u_rd > 0.0):
        raise ConfigError(f'u_rd: must be a finite number > 0 m/s, got {u_rd!r}')
    u = float(u_rd)
    x_max = propeller.max_thrust(vehicle)                    # N, at prop_rpm_max
    states = _steady_states(vehicle, u)
    limits, speed = {}, u
    for name, (value, thrust) in states.items():
        # The radii do not depend on the speed (every term of the level trims grows with
        # u^2), and the level turn's thrust is the trim's, which leaves out the heave and
        # pitch the turning plant finds (30 % off): only the climb and dive are slowed.
        if name in ('turn', 'pitch', 'pitch_level') or not thrust > x_max:
            limits[name] = value
            continue
        lo, hi = 0.0, u
        for _ in range(20):                     # to u_rd / 1e6
            mid = 0.5 * (lo + hi)
            if _steady_states(vehicle, mid)[name][1] > x_max:
                hi = mid
            else:
                lo = mid
        limits[name] = _steady_states(vehicle, lo)[name][0] if lo > 0.0 else (
            math.inf if name in ('turn', 'pitch') else 0.0)
        speed = min(speed, lo)
    return ManeuverLimits(u, vehicle.fin_angle_max, limits['turn'], limits['pitch'],
                          climb=limits['climb'], dive=limits['dive'], speed=speed)


@functools.lru_cache(maxsize=256)
def _steady_states(vehicle, u):
    """{turn, pitch, climb, dive: (radius m or elevation rad, thrust X N)} of the steady
    states at u_r = u with a fin at its limit (the module docstring), the thrust each
    needs (the larger of both fin directions' for the radii); pitch_level: the level
    steady radius alone (pitch may be the reversal's)."""
    flight = _SteadyFlight(vehicle, u)
    delta = vehicle.fin_angle_max
    turn = [flight.radius(_newton(
        lambda z: flight.forces(0.0, (u, z[1], 0, 0, 0, z[2]), z[0], 0.0, d)[[0, 1, 5]],
        [1.0, 0.0, -0.1 * math.copysign(1.0, d)])) for d in (delta, -delta)]
    pitch = [flight.radius(_newton(
        lambda z: flight.forces(0.0, (u, 0, z[1], 0, z[2], 0), z[0], d, 0.0)[[0, 2, 4]],
        [1.0, 0.0, -0.1 * math.copysign(1.0, d)])) for d in (delta, -delta)]
    climb, dive = flight.elevation(-delta), flight.elevation(delta)
    # The level steady pitch rate is the tightest bend; a vehicle that holds little
    # pitch does not reach it between its dive and its climb: the reversal's radius
    # where it is more than 1 % larger (within that the two agree: the REMUS-100's
    # 6.593 m level, 6.595 m reversing).
    level = max(r for r, _ in pitch)
    reversing = (max(flight.reversal(delta), flight.reversal(-delta))
                 if math.isfinite(level) else 0.0)
    return {'turn': (max(r for r, _ in turn), max(x for _, x in turn)),
            'pitch': (reversing if reversing > 1.01 * level else level,
                      max(x for _, x in pitch)),
            'pitch_level': (level, max(x for _, x in pitch)),
            'climb': climb, 'dive': dive}


class _SteadyFlight:
    """The coupled model of `vehicle` at u_r = u: the forces left over in a trim, and the
    steady climbs, dives and pitch reversals found from them."""

    def __init__(self, vehicle, u):
        self.vehicle, self.u = vehicle, u
        self.coefficients = coupled_coefficients(vehicle)
        self.trims = {}   # stern plane -> (theta, w, X) of its steepest steady climb or dive

    def forces(self, theta, nu_r, X, delta_s, delta_r):
        """Generalized force left over (F = M nu_r' of (2)), N and N m: zero in a steady
        state."""
        state = (0.0, 0.0, 0.0, 0.0, theta, 0.0) + tuple(nu_r)
        return np.array(generalized_force(state, self.coefficients, X, 0.0, 0.0, 0.0, delta_s,
                                          delta_r, 0.0, 0.0, 0.0))

    def radius(self, x):
        """(radius, thrust) of a steady turn or pitch solution x = (X, v or w, r or q)."""
        if x is None:
            return math.inf, 0.0
        return math.hypot(self.u, x[1]) / abs(x[2]), x[0]

    def elevation(self, delta_s):
        """The steepest steady flight-path elevation theta - atan(w/u) with the stern
        plane at delta_s (rad): the first pitch, from level towards where the fin
        pushes, at which the pitch moment balances once surge and heave do; and X."""
        u = self.u
        guess = [np.array([1.0, 0.0])]

        def moment(theta):
            x = _newton(lambda z: self.forces(theta, (u, 0, z[1], 0, 0, 0), z[0], delta_s,
                                              0.0)[[0, 2]], guess[0])
            if x is None:
                return math.nan, None
            guess[0] = x
            return float(self.forces(theta, (u, 0, x[1], 0, 0, 0), x[0], delta_s, 0.0)[4]), x

        direction = -math.copysign(1.0, delta_s)      # M_uuds < 0: + stern plane dives
        previous = moment(0.0)[0]
        for k in range(1, 86):
            theta = direction * min(math.radians(k), THETA_LIMIT)
            current = moment(theta)[0]
            if not math.isfinite(current):
                break
            if (current > 0.0) != (previous > 0.0):
                lo, hi = theta - direction * math.radians(1.0), theta
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if (moment(mid)[0] > 0.0) == (previous > 0.0):
                        lo = mid
                    else:
                        hi = mid
                root = 0.5 * (lo + hi)
                x = moment(root)[1]
                self.trims[delta_s] = (root, float(x[1]), float(x[0]))
                return abs(root - math.atan2(x[1], u)), float(x[0])
            previous = current
        return THETA_LIMIT, float(guess[0][0])

    def reversal(self, delta_s):
        """The radius sqrt(u^2 + w^2) / |q| at the level instant of a reversal: from the
        steady climb or dive of the stern plane at -delta_s (its trim), the stern plane
        moved to delta_s at its rate limit, thrust held (the coupled model, RK4 at
        0.02 s, at most 120 s). 0 where that trim is not found (the fins overpower the
        restoring moment) or the pitch does not pass level."""
        if -delta_s not in self.trims:
            return 0.0
        theta, w, thrust = self.trims[-delta_s]
        x = np.array([0.0, 0.0, 0.0, 0.0, theta, 0.0, self.u, 0.0, w, 0.0, 0.0, 0.0])
        fin, step = -delta_s, 0.02
        rate = self.vehicle.fin_rate_max * step

        def rhs(state, fin):
            return np.array(coupled_rhs(tuple(state), self.coefficients, thrust, 0.0, 0.0,
                                        0.0, fin, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        for _ in range(int(120.0 / step)):
            fin = fin + max(-rate, min(rate, delta_s - fin))
            k1 = rhs(x, fin)
            k2 = rhs(x + 0.5 * step * k1, fin)
            k3 = rhs(x + 0.5 * step * k2, fin)
            k4 = rhs(x + step * k3, fin)
            after = x + step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not np.all(np.isfinite(after)):
                return 0.0
            if (after[4] > 0.0) != (x[4] > 0.0):
                level = x + (after - x) * (x[4] / (x[4] - after[4]))
                return math.hypot(level[6], level[8]) / max(abs(level[10]), 1e-12)
            x = after
        return 0.0


def measured(limits, figures, where):
    """The ManeuverLimits `limits` (the model's, at u_rd) with the radii, climb and dive
    the vehicle was measured to hold at u_rd instead: `figures` an
    auv_path.measured.MeasuredLimits, `where` the words naming the table (its file).
    The propeller's speed note is the model's and goes (the figures are what the vehicle
    flew at that speed). ConfigError for a figure that is not a finite number > 0 (a
    manoeuvre that did not settle at a speed next to u_rd)."""
    values = {'turn_radius': figures.turn_radius, 'vertical_radius': figures.vertical_radius,
              'climb_deg': math.degrees(figures.climb), 'dive_deg': math.degrees(figures.dive)}
    for key, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise ConfigError(f'{where}: maneuvering.{key} at u_rd = {limits.u_rd:g} m/s is '
                              f'{value!r} (not measured: its manoeuvre did not settle at a '
                              'speed next to u_rd); fly the manoeuvres again or leave '
                              'path.maneuvering_table empty (the model\'s figures)')
    return limits._replace(turn_radius=figures.turn_radius,
                           pitch_radius=figures.vertical_radius, climb=figures.climb,
                           dive=figures.dive, speed=limits.u_rd,
                           source=f'measured at {limits.u_rd:g} m/s, {where}')


def over_ground(limits, current=0.0):
    """The ManeuverLimits over ground in a current of up to `current` m/s (0 <= current
    < u_rd) from the worst direction, from behind: the radii grow with the speed over
    ground, R (u_rd + V) / u_rd, and the elevation over ground of a water-relative
    elevation g is atan2(u_rd sin g, u_rd cos g + V). ConfigError for a bad current."""
    u, v = limits.u_rd, float(current)
    if not (math.isfinite(v) and 0.0 <= v < u):
        raise ConfigError(f'path.feasibility_current: must be in [0, u_rd = {u:g}) m/s, '
                          f'got {current!r}')
    climb, dive = (math.atan2(u * math.sin(g), u * math.cos(g) + v)
                   for g in (limits.climb, limits.dive))
    return limits._replace(turn_radius=limits.turn_radius * (u + v) / u,
                           pitch_radius=limits.pitch_radius * (u + v) / u,
                           climb=climb, dive=dive)


def segment_demands(path):
    """Per segment of a Path3D: (index, label, {what: (value, s)}), the largest
    horizontal and vertical curvature (|cos theta_F dpsi_F/ds|, |dtheta_F/ds|, 1/m) and
    the steepest climb and dive (rad) over samples every 0.5 m (at least 9), with the
    arc length s (m) where each is reached."""
    for index, (start, segment) in enumerate(zip(path.starts, path.segments)):
        count = max(9, int(math.ceil(segment.length / _SAMPLE_SPACING)) + 1)
        worst = {}
        for w in np.linspace(0.0, segment.length, count):
            frame = segment.frame(float(w))
            theta = frame[3]
            for what, value in (('turn radius', abs(frame[6])), ('vertical radius',
                                                                 abs(frame[5])),
                                ('climb', theta), ('dive', -theta)):
                if what not in worst or value > worst[what][0]:
                    worst[what] = (value, start + float(w))
        yield index, getattr(segment, 'label', f'segment {index}'), worst


def check_path(path, limits, current=0.0):
    """Findings (a list, empty if the path is feasible) of a Path3D against
    ManeuverLimits: per segment, the largest horizontal and vertical curvature and the
    steepest climb and dive, where they exceed what the vehicle holds over ground in a
    current of up to `current` m/s (`over_ground`)."""
    ground = over_ground(limits, current)
    findings = []
    for index, label, worst in segment_demands(path):
        for what, possible in (('turn radius', ground.turn_radius),
                               ('vertical radius', ground.pitch_radius)):
            curvature, s = worst[what]
            # possible = inf (the vehicle holds no such radius): any curvature > 0 is
            # too much, a straight segment (curvature 0) is not (0 * inf is no number).
            if curvature > 0.0 and curvature * possible > 1.0 + 1e-9:
                findings.append(Finding(index, label, what, 1.0 / curvature, possible, s))
        for what, possible in (('climb', ground.climb), ('dive', ground.dive)):
            angle, s = worst[what]
            if angle > possible + 1e-9:
                findings.append(Finding(index, label, what, angle, possible, s))
    return findings


def check_mode(mode):
    """ConfigError unless path.feasibility is one of MODES."""
    if mode not in MODES:
        raise ConfigError(f'path.feasibility: {mode!r}, expected one of {MODES}')
    return mode
