"""The sensor model: what a REMUS-class navigation gives the autopilot (docs/sensors.md).

No ROS. The plant node and the batch runner both call `SensorModel.measure(out)` once per
control instant with the plant's true output; it returns the `Measurement` that instant's
`odometry` and `water_velocity` carry. With `sensors.enabled: false` (the default, the
paper) no model is made and the messages carry the truth, bit for bit.

Sensors (each its own rate, latency and random stream; `PositionSensor`,
`BiasNoiseSensor` for depth, attitude, heading and gyros, `VelocitySensor`):

* `PositionSensor` (north, east): DVL-aided dead reckoning. Error = a random walk
  (`random_walk`, m/sqrt(s)) + a drift along a direction drawn at the start that grows
  with the distance travelled (`drift_fraction`, e.g. 0.002 = 0.2 % of distance travelled)
  + white noise (`noise`, m). An optional position fix every `fix_period` s resets the
  walk to N(0, `fix_noise`) and the distance to 0.
* depth (down): pressure sensor, bias + white noise (m).
* attitude (roll, pitch) and heading (yaw): AHRS or compass, a bias per axis + white
  noise (deg); the heading is wrapped to [-pi, pi).
* gyro (p, q, r): bias per axis + white noise (deg/s); the same sample goes into both
  messages' angular velocity.
* `VelocitySensor` (DVL): over ground (`dvl`, bottom track: u v w of odometry) and
  relative to the water (`water`, water track: u_r v_r w_r). White noise of standard
  deviation sqrt(noise^2 + (noise_fraction |v|)^2): a floor, growing with the speed;
  a `dropout` probability per sample (the last good sample is held).

A bias is drawn once per run, N(0, bias_sigma) per axis. Timing, on the control grid
(the plant's state exists only at the instants t_k = k T): a sensor samples every
m = max(1, round(1 / (rate T))) instants (at k = 0, m, 2m, ...) and holds; a sample taken
at t_j is delivered from t_j + L T on, L = round(latency / T). At t_k the message carries
the newest sample taken at or before t_k - L T (before the first one is that old: the
sample of t_0, the navigation initialised at launch). The message stays stamped t_k.

Random streams: sensor i draws from numpy default_rng([seed, i]) (i = its index in
SENSORS), so changing one sensor's settings leaves the others' noise unchanged.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from auv_common.angles import wrap_to_pi
from auv_common.schema import BOOL, INT, POSITIVE, Schema, Spec

SENSORS = ('position', 'depth', 'attitude', 'heading', 'gyro', 'dvl', 'water')
# The fields of each sensor (parameters sensors.<sensor>.<field>), beside rate and latency.
FIELDS = {
    'position': ('noise', 'random_walk', 'drift_fraction', 'fix_period', 'fix_noise'),
    'depth': ('noise', 'bias_sigma'),
    'attitude': ('noise_deg', 'bias_sigma_deg'),
    'heading': ('noise_deg', 'bias_sigma_deg'),
    'gyro': ('noise_deg_s', 'bias_sigma_deg_s'),
    'dvl': ('noise', 'noise_fraction', 'dropout'),
    'water': ('noise', 'noise_fraction', 'dropout'),
}
TIMING = ('rate', 'latency')
UNITS = {'noise': 'm', 'random_walk': 'm/sqrt(s)', 'drift_fraction': 'of distance travelled',
         'fix_period': 's, 0 = no fixes', 'fix_noise': 'm', 'bias_sigma': 'm',
         'noise_deg': 'deg', 'bias_sigma_deg': 'deg', 'noise_deg_s': 'deg/s',
         'bias_sigma_deg_s': 'deg/s', 'noise_fraction': 'of the speed',
         'dropout': 'probability per sample', 'rate': 'Hz', 'latency': 's'}
VELOCITY_UNITS = {'noise': 'm/s'}
# The bound of each field: a rate > 0, a dropout a probability below 1, every other >= 0.
BOUNDS = {'rate': POSITIVE, 'dropout': {'low': 0.0, 'high': 1.0, 'high_open': True}}
NON_NEGATIVE = {'low': 0.0}


def parameter_names():
    """The flat plant parameters of the model: sensors.enabled, sensors.seed and
    sensors.<sensor>.<field> for every sensor, timing first."""
    names = ['sensors.enabled', 'sensors.seed']
    for sensor in SENSORS:
        names += [f'sensors.{sensor}.{f}' for f in TIMING + FIELDS[sensor]]
    return names


def parameter_spec(name):
    """The Spec of a parameter of parameter_names(): its description, unit and bound
    (from the tables FIELDS, UNITS and BOUNDS)."""
    if name == 'sensors.enabled':
        return Spec('sensor model on: odometry and water_velocity carry measurements, the '
                    'truth goes to truth/odometry and truth/water_velocity (docs/sensors.md)',
                    kind=BOOL)
    if name == 'sensors.seed':
        return Spec('random seed of the sensor model (Monte Carlo: the run seed)', kind=INT,
                    low=0)
    _, sensor, fld = name.split('.')
    unit = (VELOCITY_UNITS.get(fld) if sensor in ('dvl', 'water') else None) or UNITS[fld]
    return Spec(f'sensor {sensor}: {fld.replace("_", " ")}', unit,
                **BOUNDS.get(fld, NON_NEGATIVE))


# The model's parameters (the plant's sensors.*), generated from the tables.
PARAMETERS = Schema({name: parameter_spec(name) for name in parameter_names()})


@dataclass(frozen=True)
class SensorConfig:
    """The sensor model's settings (config/plant.yaml `sensors.*`, docs/sensors.md)."""

    enabled: bool
    seed: int
    settings: tuple   # ((sensor, {field: value}), ...) in SENSORS order

    def of(self, sensor):
        return dict(self.settings)[sensor]

    @classmethod
    def from_parameters(cls, values):
        """From the plant's flat parameters; ValueError names what is wrong or missing."""
        def get(name):
            if name not in values:
                raise ValueError(f'missing plant parameter {name}')
            return values[name]

        settings = tuple((s, {f: get(f'sensors.{s}.{f}') for f in TIMING + FIELDS[s]})
                         for s in SENSORS)
        config = cls(get('sensors.enabled'), get('sensors.seed'), settings)
        config.check()
        return config

    def check(self):
        """ConfigError (a ValueError) naming the first setting outside its Spec
        (PARAMETERS); the numbers are stored as floats."""
        PARAMETERS['sensors.enabled'].check(self.enabled, 'sensors.enabled')
        PARAMETERS['sensors.seed'].check(self.seed, 'sensors.seed')
        for sensor, settings in self.settings:
            for name, value in settings.items():
                key = f'sensors.{sensor}.{name}'
                settings[name] = PARAMETERS[key].check(value, key)


class Measurement(NamedTuple):
    """What the navigation delivers at one instant (the plant's conventions, SI, rad)."""

    eta: tuple    # [x y z phi theta psi], NED
    nu: tuple     # absolute body velocity [u v w p q r], FRD
    nu_r: tuple   # relative to the water [u_r v_r w_r p q r]


def wrap_angle(a):
    """a wrapped to [-pi, pi) (auv_common.angles.wrap_to_pi), unchanged if already there."""
    return a if -math.pi <= a < math.pi else wrap_to_pi(a)


class _Sensor:
    """Sample-and-hold with latency on the control grid (see the module docstring).
    Subclasses define `read(out)`: the sample of the true output `out` (a tuple), or None
    for a dropout."""

    def __init__(self, settings, period, rng):
        self.s = settings
        self.period = period
        self.interval = max(1, int(round(1.0 / (settings['rate'] * period))))
        self.lag = int(round(settings['latency'] / period))
        self.rng = rng
        self.queue = []        # [(k, sample)], oldest first, not yet superseded
        self.delivered = None

    def value(self, out):
        """The sample delivered at instant out.k."""
        k = out.k
        if k % self.interval == 0:
            # no dropout before the first sample
            sample = self.read(out, keep=not self.queue and self.delivered is None)
            if sample is not None:
                self.queue.append((k, sample))
        while self.queue and self.queue[0][0] <= k - self.lag:
            self.delivered = self.queue.pop(0)[1]
        if self.delivered is None:       # nothing old enough yet: the sample of t_0
            self.delivered = self.queue[0][1]
        return self.delivered

    def normal(self, n):
        return self.rng.standard_normal(n)

    def bias(self, sigma, n):
        return tuple(float(b) for b in sigma * self.rng.standard_normal(n))


class PositionSensor(_Sensor):
    """North, east from DVL-aided dead reckoning: random walk + distance drift + white."""

    def __init__(self, settings, period, rng):
        super().__init__(settings, period, rng)
        a = rng.uniform(-math.pi, math.pi)
        self.drift_dir = (math.cos(a), math.sin(a))
        self.walk = [0.0, 0.0]
        self.distance = 0.0
        self.last = None
        self.fix_every = max(1, int(round(settings['fix_period'] / period))) \
            if settings['fix_period'] > 0.0 else 0
        self.next_fix = self.fix_every

    def read(self, out, keep=False):
        x, y = out.eta[0], out.eta[1]
        s = self.s
        w = self.normal(4)
        if self.last is not None:
            self.distance += math.hypot(x - self.last[0], y - self.last[1])
            step = s['random_walk'] * math.sqrt(self.interval * self.period)
            self.walk[0] += step * w[0]
            self.walk[1] += step * w[1]
        self.last = (x, y)
        if self.fix_every and out.k >= self.next_fix:
            while self.next_fix <= out.k:
                self.next_fix += self.fix_every
            self.walk = [s['fix_noise'] * w[0], s['fix_noise'] * w[1]]
            self.distance = 0.0
        drift = s['drift_fraction'] * self.distance
        return (x + self.walk[0] + drift * self.drift_dir[0] + s['noise'] * w[2],
                y + self.walk[1] + drift * self.drift_dir[1] + s['noise'] * w[3])


class BiasNoiseSensor(_Sensor):
    """Components of the truth plus a bias per axis (drawn once) and white noise: the
    pressure sensor (z), the AHRS's attitude (phi, theta) and heading (psi, wrapped) and
    the gyros (p, q, r). `source`: 'eta' or 'nu'; `axes`: its indices; `key`: the
    settings' suffix ('' in m, '_deg', '_deg_s' in degrees)."""

    def __init__(self, settings, period, rng, source, axes, key='', wrap=False):
        super().__init__(settings, period, rng)
        si = math.radians if key else float     # the settings' unit to SI
        self.source, self.axes, self.wrap = source, axes, wrap
        self.b = self.bias(si(settings[f'bias_sigma{key}']), len(axes))
        self.sigma = si(settings[f'noise{key}'])

    def read(self, out, keep=False):
        truth = getattr(out, self.source)
        w = self.normal(len(self.axes))
        values = tuple(truth[j] + self.b[i] + self.sigma * w[i]
                       for i, j in enumerate(self.axes))
        return tuple(wrap_angle(v) for v in values) if self.wrap else values


class VelocitySensor(_Sensor):
    """A DVL's velocity, over ground (source 'nu') or relative to the water ('nu_r'):
    white noise of std sqrt(noise^2 + (noise_fraction |v|)^2), dropouts."""

    def __init__(self, settings, period, rng, source):
        super().__init__(settings, period, rng)
        self.source = source

    def read(self, out, keep=False):
        v = getattr(out, self.source)[:3]
        dropped = self.rng.uniform() < self.s['dropout']
        w = self.normal(3)
        if dropped and not keep:
            return None
        sigma = math.hypot(self.s['noise'], self.s['noise_fraction'] * math.sqrt(
            v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        return tuple(v[i] + sigma * w[i] for i in range(3))


class SensorModel:
    """All sensors of a SensorConfig; `measure(out)` once per instant (repeated calls for
    the same instant return the same Measurement)."""

    def __init__(self, config, control_period):
        config.check()
        self.config = config
        rngs = {s: np.random.default_rng([config.seed, i]) for i, s in enumerate(SENSORS)}
        T = control_period
        self.position = PositionSensor(config.of('position'), T, rngs['position'])
        self.depth = BiasNoiseSensor(config.of('depth'), T, rngs['depth'], 'eta', (2,))
        self.attitude = BiasNoiseSensor(config.of('attitude'), T, rngs['attitude'], 'eta',
                                        (3, 4), '_deg')
        self.heading = BiasNoiseSensor(config.of('heading'), T, rngs['heading'], 'eta', (5,),
                                       '_deg', wrap=True)
        self.gyro = BiasNoiseSensor(config.of('gyro'), T, rngs['gyro'], 'nu', (3, 4, 5),
                                    '_deg_s')
        self.dvl = VelocitySensor(config.of('dvl'), T, rngs['dvl'], 'nu')
        self.water = VelocitySensor(config.of('water'), T, rngs['water'], 'nu_r')
        self.last = None   # (k, Measurement)

    def measure(self, out):
        """The Measurement delivered at instant out.k (a PlantOutput: k, eta, nu, nu_r).
        Instants must come in order, each once or repeated (a re-published t_0)."""
        if self.last is not None:
            if out.k == self.last[0]:
                return self.last[1]
            if out.k < self.last[0]:
                raise ValueError(f'sensor model: instant {out.k} after {self.last[0]}')
        x, y = self.position.value(out)
        (z,) = self.depth.value(out)
        phi, theta = self.attitude.value(out)
        (psi,) = self.heading.value(out)
        rates = self.gyro.value(out)
        m = Measurement((x, y, z, phi, theta, psi), tuple(self.dvl.value(out)) + rates,
                        tuple(self.water.value(out)) + rates)
        self.last = (out.k, m)
        return m

    def depth_variance(self):
        """The declared variance of the depth error, m^2: bias_sigma^2 + noise^2 of the
        pressure sensor. The plant puts it in its odometry's pose covariance (z, z), as a
        navigation driver declares its uncertainty; the path node widens its surface bound
        by it (auv_path.envelope, docs/sensors.md "The envelope on measured depth")."""
        depth = self.config.of('depth')
        return depth['bias_sigma'] ** 2 + depth['noise'] ** 2


def make_sensors(values, control_period):
    """The SensorModel of the plant's flat parameters, or None when sensors.enabled is
    false (the plant then reports the truth)."""
    config = SensorConfig.from_parameters(values)
    return SensorModel(config, control_period) if config.enabled else None
