"""The vehicle's envelope (pure Python, no ROS): where a run that happened as configured
keeps the vehicle. The path node watches it at every instant and reports a breach on
/diagnostics (docs/faults.md, "The verdict"); the runner's verdict reads that.

Two bounds (config/path.yaml, `envelope.*`):
- off the path: the distance from the path in the virtual target's normal plane,
  hypot(y_e, z_e) of the Serret-Frenet errors, at most `max_path_distance` m;
- above the surface: the vehicle's depth z (world_ned) at least `min_depth` m (0: the
  surface; z < 0 is out of the water).

The node judges what the vehicle knows: its (conditioned) navigation depth. A measured
depth scatters around the truth, so near the bound (the paper starts at z = 0) noise alone
would read the vehicle above it. The surface bound is therefore widened by
DEPTH_SIGMAS times the depth's declared standard deviation (the odometry's pose
covariance (z, z); 0 without a declaration, e.g. with the sensor model off: then the
check is exactly z < min_depth). docs/sensors.md, "The envelope on measured depth".

A declared standard deviation beyond `max_depth_sigma` (a variance of 1e12 m², say) is
no depth sensor's: it would widen the bound past any depth and so switch the check off.
It is named once per spell (`declared depth sigma 1e+06 m is beyond
envelope.max_depth_sigma 1 m ...`) and the check uses max_depth_sigma meanwhile, never
nothing.
"""

import math
from dataclasses import dataclass

from auv_common.params import ConfigError

# A breach of the surface bound needs z < min_depth - DEPTH_SIGMAS sigma_z: a vehicle
# exactly at the bound reads below that with probability 2.9e-7 per instant (normal
# errors), under 0.3 % over 10^4 instants (a 1000 s run at 10 Hz).
DEPTH_SIGMAS = 5.0


@dataclass(frozen=True)
class Envelope:
    max_path_distance: float   # m
    min_depth: float           # m, world_ned z
    max_depth_sigma: float     # m, the largest declared depth sigma taken as declared

    @classmethod
    def from_parameters(cls, values, source='path'):
        """From envelope.max_path_distance (> 0), envelope.min_depth (finite) and
        envelope.max_depth_sigma (> 0)."""
        distance = values['envelope.max_path_distance']
        depth = values['envelope.min_depth']
        sigma = values['envelope.max_depth_sigma']
        for name, value in (('max_path_distance', distance), ('max_depth_sigma', sigma)):
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{source}: envelope.{name}: must be a finite number '
                                  f'> 0 m, got {value!r}')
        if not math.isfinite(depth):
            raise ConfigError(f'{source}: envelope.min_depth: must be a finite number, got '
                              f'{depth!r}')
        return cls(float(distance), float(depth), float(sigma))

    def breaches(self, y_e, z_e, z, depth_sigma=0.0):
        """The bounds the vehicle is outside of, as {kind: text} ('path', 'surface'); z is
        judged with the tolerance DEPTH_SIGMAS depth_sigma (m, the declared standard
        deviation of z; 0: none)."""
        found = {}
        distance = math.hypot(y_e, z_e)
        if distance > self.max_path_distance:
            found['path'] = (f'off the path by {distance:.1f} m (bound '
                             f'envelope.max_path_distance {self.max_path_distance:g} m)')
        tolerance = DEPTH_SIGMAS * depth_sigma
        if z < self.min_depth - tolerance:
            within = (f' - {DEPTH_SIGMAS:g} x the declared depth sigma {depth_sigma:.3g} m'
                      if tolerance > 0.0 else '')
            found['surface'] = (f'above the surface: z = {z:.2f} m (bound envelope.min_depth '
                                f'{self.min_depth:g} m{within}, world_ned)')
        return found


class EnvelopeWatch:
    """The envelope over a run: instants outside, the worst distance and the shallowest
    z so far, and the first breach of each kind (`update` returns those texts)."""

    def __init__(self, envelope):
        self.envelope = envelope
        self.instants_outside = 0
        self.max_path_distance = 0.0
        self.min_z = math.inf
        self.first = {}   # kind -> text, with the instant
        self.sigma_beyond = False   # in a spell of declared depth sigmas beyond the bound
        self.sigmas_beyond = 0      # instants with one

    def update(self, t, y_e, z_e, z, depth_sigma=0.0):
        """Take the instant t (s); returns the texts of the kinds breached for the first
        time now (empty almost always), and the first of a spell of declared depth sigmas
        beyond envelope.max_depth_sigma. depth_sigma: as Envelope.breaches."""
        self.max_path_distance = max(self.max_path_distance, math.hypot(y_e, z_e))
        self.min_z = min(self.min_z, z)
        new = []
        bound = self.envelope.max_depth_sigma
        if depth_sigma > bound:
            self.sigmas_beyond += 1
            if not self.sigma_beyond:
                new.append(f'declared depth sigma {depth_sigma:.3g} m at t = {t:.3f} s is '
                           f'beyond envelope.max_depth_sigma {bound:g} m: not a depth '
                           f'sensor\'s; the surface check uses {bound:g} m')
            self.sigma_beyond = True
            depth_sigma = bound
        else:
            self.sigma_beyond = False
        found = self.envelope.breaches(y_e, z_e, z, depth_sigma)
        if not found:
            return new
        self.instants_outside += 1
        for kind, text in found.items():
            if kind not in self.first:
                self.first[kind] = f'envelope left at t = {t:.3f} s: {text}'
                new.append(self.first[kind])
        return new

    def values(self):
        """Status values (strings) for /diagnostics."""
        return {'envelope_breaches': self.instants_outside,
                'max_path_distance_m': f'{self.max_path_distance:.3f}',
                'min_z_m': 'none' if self.min_z == math.inf else f'{self.min_z:.3f}',
                'depth_sigmas_beyond_bound': self.sigmas_beyond,
                'envelope': '; '.join(self.first.values()) or 'inside'}
