"""Ocean current in {I} (NED, m/s): constant, or first-order Gauss-Markov speed, direction
and elevation (seeded, bounded). Samples are taken at the control instants t_k; between
them the current is linear in time, so its acceleration is constant over a period (the
plant's Froude-Krylov term uses it) and the current does not depend on the integration
step.

Its parameters (the plant's current.*) are `PARAMETERS`: a Spec each, the Gauss-Markov
ones generated from the table of channels and fields.
"""

import math

import numpy as np

from auv_common.schema import FLOATS, INT, POSITIVE, STR, Schema, Spec

MODELS = ('constant', 'gauss_markov')
GM_CHANNELS = ('speed', 'direction', 'elevation')
GM_FIELDS = ('mean', 'sigma', 'time_constant', 'min', 'max')
_GM_UNITS = {'speed': 'm/s', 'direction': 'rad from north towards east',
             'elevation': 'rad, positive downwards'}
# The bound of each Gauss-Markov field (min <= mean <= max is GaussMarkovProcess's).
_GM_BOUNDS = {'sigma': {'low': 0.0}, 'time_constant': POSITIVE}


def _gm_spec(channel, field):
    unit = 's' if field == 'time_constant' else _GM_UNITS[channel]
    bounds = {'low': 0.0} if (channel, field) == ('speed', 'min') else _GM_BOUNDS.get(field, {})
    return Spec(f'Gauss-Markov current {channel}: {field.replace("_", " ")}', unit, **bounds)


PARAMETERS = Schema({
    'current.model': Spec('the current: constant or gauss_markov', kind=STR, choices=MODELS),
    'current.velocity': Spec('constant current [north east down] (world_ned)', 'm/s',
                             kind=FLOATS, size=3),
    'current.seed': Spec('random seed of the Gauss-Markov current', kind=INT, low=0),
}) | {f'current.gauss_markov.{ch}.{f}': _gm_spec(ch, f) for ch in GM_CHANNELS
      for f in GM_FIELDS}


class ConstantCurrent:
    """v_c^I constant (the paper's [0.2, 0.2, 0] m/s)."""

    def __init__(self, velocity_ned):
        self.velocity = PARAMETERS['current.velocity'].check(velocity_ned, 'current.velocity')

    def initial(self):
        """v_c^I at t_0."""
        return self.velocity

    def next(self):
        """v_c^I at the next control instant."""
        return self.velocity


class GaussMarkovProcess:
    """x' = -(x - mean)/T + white noise, sampled exactly every `period` s:

        x_{k+1} = mean + a (x_k - mean) + sigma sqrt(1 - a^2) w_k,  a = exp(-period/T),

    w_k ~ N(0, 1), sigma the stationary standard deviation; x is then clipped to
    [lower, upper] (bounded). Starts at the mean.
    """

    def __init__(self, name, mean, sigma, time_constant, lower, upper, period, rng):
        mean, sigma, time_constant, lower, upper = (
            PARAMETERS[key].check(value, key) for key, value in zip(
                (f'current.gauss_markov.{name}.{f}' for f in GM_FIELDS),
                (mean, sigma, time_constant, lower, upper)))
        if not lower <= mean <= upper:
            raise ValueError(f'current.gauss_markov.{name}: need min <= mean <= max, got '
                             f'{lower!r} <= {mean!r} <= {upper!r}')
        self.mean, self.lower, self.upper = float(mean), float(lower), float(upper)
        self.a = math.exp(-period / time_constant)
        self.gain = sigma * math.sqrt(1.0 - self.a * self.a)
        self.rng = rng
        self.value = self.mean

    def next(self):
        """The next sample."""
        x = self.mean + self.a * (self.value - self.mean) + self.gain * self.rng.standard_normal()
        self.value = min(self.upper, max(self.lower, x))
        return self.value


class GaussMarkovCurrent:
    """Current of speed V (m/s), direction chi (rad, the way it flows, from north towards
    east) and elevation gamma (rad, positive flowing downwards), each a bounded
    first-order Gauss-Markov process:

        v_c^I = V [cos(gamma) cos(chi), cos(gamma) sin(chi), sin(gamma)].
    """

    def __init__(self, speed, direction, elevation, seed, period):
        rng = np.random.default_rng(int(seed))
        self.processes = [GaussMarkovProcess(name, *cfg, period=period, rng=rng)
                          for name, cfg in zip(GM_CHANNELS, (speed, direction, elevation))]

    @staticmethod
    def vector(speed, direction, elevation):
        """v_c^I from speed, direction and elevation."""
        ce = math.cos(elevation)
        return (speed * ce * math.cos(direction), speed * ce * math.sin(direction),
                speed * math.sin(elevation))

    def initial(self):
        """v_c^I at t_0 (the means)."""
        return self.vector(*(p.value for p in self.processes))

    def next(self):
        """v_c^I at the next control instant."""
        return self.vector(*(p.next() for p in self.processes))
