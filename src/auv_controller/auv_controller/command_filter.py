"""The command filter of command-filtered backstepping (Farrell, Polycarpou, Sharma, Dong,
"Command filtered backstepping", IEEE Trans. Automatic Control 54(6):1391-1395, 2009,
Fig. 1): a second-order low-pass with magnitude and rate limits,

    x1' = x2
    x2' = 2 zeta omega (S_R(omega / (2 zeta) (S_M(x0) - x1)) - x2)

x_c = x1 is the filtered command, x_c' = x2 its exact derivative (no differentiator);
S_M clips the raw command x0 to [lower, upper], S_R the rate to [rate_lower, rate_upper].
Without the limits it is omega^2 / (s^2 + 2 zeta omega s + omega^2).

Explicit Euler in the protocol order: step() first advances the state by dt with the
rates of the previous instant, then returns (x_c, x_c') and computes the next rates with
this instant's x0 and limits. The linear part is stable and does not oscillate in
discrete time for omega dt < 1 (zeta = 1: the Euler map's double eigenvalue 1 - omega dt).
"""

import math


def clip(value, lower, upper):
    """value limited to [lower, upper]."""
    return lower if value < lower else (upper if value > upper else value)


class CommandFilter:
    """Filters one command; `frequency` omega (rad/s), `damping` zeta."""

    def __init__(self, frequency, damping=1.0):
        if not (math.isfinite(frequency) and frequency > 0.0):
            raise ValueError(f'command filter frequency must be > 0 rad/s, got {frequency!r}')
        if not (math.isfinite(damping) and damping > 0.0):
            raise ValueError(f'command filter damping must be > 0, got {damping!r}')
        self.frequency = float(frequency)
        self.damping = float(damping)
        self.x = None                 # (x1, x2), None until the first step
        self._rate = (0.0, 0.0)

    def retune(self, frequency):
        """A new omega from the next step on; the state is kept."""
        if not (math.isfinite(frequency) and frequency > 0.0):
            raise ValueError(f'command filter frequency must be > 0 rad/s, got {frequency!r}')
        self.frequency = float(frequency)

    def step(self, x0, dt, limits, rate_limits, start=None):
        """(x_c, x_c') at this instant, dt s after the previous one, for the raw command x0
        with limits = (lower, upper) and rate_limits = (rate_lower, rate_upper). On the
        first step the filter starts at rest at `start` (clipped to the limits; None: at
        S_M(x0)), so that it can lead from the vehicle's present state to the command."""
        lower, upper = limits
        rate_lower, rate_upper = rate_limits
        if not (lower <= upper and rate_lower <= rate_upper):
            raise ValueError(f'command filter limits must be ordered, got {limits}, '
                             f'{rate_limits}')
        started = self.x is not None
        x1, x2, rate1, rate2 = command_filter_step(
            self.x if started else (0.0, 0.0), self._rate, started, x0, dt, lower, upper,
            rate_lower, rate_upper, self.frequency, self.damping,
            x0 if start is None else start)
        self.x, self._rate = (x1, x2), (rate1, rate2)
        return x1, x2


def command_filter_step(x, rate, started, x0, dt, lower, upper, rate_lower, rate_upper,
                        frequency, damping, start):
    """One instant of the filter, floats and pairs in and out (a compiled loop can run
    this source): the state x = (x1, x2) advanced by dt with the previous instant's
    `rate` (on the first instant, started false, the state is (clip(start), 0)), then the
    rates of this instant's raw command x0 and limits. Returns (x1, x2, x1', x2'): the
    filtered command x_c = x1, its derivative x2 and the rates for the next instant."""
    if started:
        x1, x2 = x[0] + dt * rate[0], x[1] + dt * rate[1]
    else:
        x1, x2 = clip(start, lower, upper), 0.0
    w, z = frequency, damping
    wanted = clip(0.5 * w / z * (clip(x0, lower, upper) - x1), rate_lower, rate_upper)
    return x1, x2, x2, 2.0 * z * w * (wanted - x2)
