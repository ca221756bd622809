"""Ocean current in {I} (NED, m/s): constant, or first-order Gauss-Markov speed, direction
and elevation (seeded, bounded). Samples are taken at the control instants t_k; between
them the current is linear in time, so its acceleration is constant over a period (the
plant's Froude-Krylov term uses it) and the current does not depend on the integration
step."""

import math

import numpy as np


class ConstantCurrent:
    """v_c^I constant (the paper's [0.2, 0.2, 0] m/s)."""

    def __init__(self, velocity_ned):
        velocity = tuple(float(v) for v in velocity_ned)
        if len(velocity) != 3 or not all(math.isfinite(v) for v in velocity):
            raise ValueError('current.velocity must be 3 finite numbers (m/s), '
                             f'got {velocity_ned!r}')
        self.velocity = velocity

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
        if not (math.isfinite(mean) and math.isfinite(sigma) and sigma >= 0.0):
            raise ValueError(f'current.gauss_markov.{name}: mean must be finite and sigma >= 0, '
                             f'got mean={mean!r}, sigma={sigma!r}')
        if not time_constant > 0.0:
            raise ValueError(f'current.gauss_markov.{name}.time_constant must be > 0 s, '
                             f'got {time_constant!r}')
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
                          for name, cfg in (('speed', speed), ('direction', direction),
                                            ('elevation', elevation))]
        if self.processes[0].lower < 0.0:
            raise ValueError('current.gauss_markov.speed.min must be >= 0 m/s')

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
