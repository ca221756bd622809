"""A filtered differentiator for reference signals whose derivative nobody publishes."""


class FilteredDifferentiator:
    """Estimates the time derivative of a vector signal x(t) sampled at the control
    instants: a first-order low-pass x_f with time constant T and the estimate

        D = clip((x - x_f) / T, -limit, limit),     x_f' = (x - x_f) / T

    (the 'dirty derivative' s / (T s + 1)). For a ramp x = a t it settles to D = a exactly,
    also in discrete time; a step of x gives a transient bounded by `limit` that decays
    with T, so a jump of the reference (a path segment switch) cannot give an impulse.

    Euler order of the protocol: `step(x, dt)` first advances x_f by dt with the
    derivative computed at the previous instant, then computes D from the new x.
    Explicit Euler is stable for dt < 2 T; step() refuses dt >= 2 T.
    """

    def __init__(self, size, time_constant, limit):
        self.size = int(size)
        self.retune(time_constant, limit)
        self.x_f = None                     # tuples of floats (scalar arithmetic)
        self._rate = (0.0,) * self.size

    def retune(self, time_constant, limit):
        """New time constant (s) and clip; the filter state is kept (a gain change at
        run time: the next step uses them)."""
        if not time_constant > 0.0:
            raise ValueError(f'differentiator time constant must be > 0 s, got {time_constant}')
        if not limit > 0.0:
            raise ValueError(f'differentiator limit must be > 0, got {limit}')
        self.time_constant = float(time_constant)
        self.limit = float(limit)

    def step(self, x, dt):
        """The derivative estimate (tuple of `size` floats) of x (`size` numbers) at this
        instant, dt s after the previous one (0 on the first, which starts the filter at x
        and returns 0)."""
        x = tuple(float(v) for v in x)
        if len(x) != self.size:
            raise ValueError(f'differentiator input needs {self.size} values, got {len(x)}')
        check_time_step(dt, self.time_constant)
        started = self.x_f is not None
        x_f = self.x_f if started else x
        out = [dirty_derivative(f, rate, v, dt, self.time_constant, self.limit, started)
               for f, rate, v in zip(x_f, self._rate, x)]
        self.x_f = tuple(o[0] for o in out)
        self._rate = tuple(o[1] for o in out)
        return tuple(o[2] for o in out)


def check_time_step(dt, time_constant):
    """ValueError unless 0 <= dt < 2 time_constant (explicit Euler's stability)."""
    if dt < 0.0:
        raise ValueError(f'time step must be >= 0, got {dt}')
    if dt >= 2.0 * time_constant:
        raise ValueError(f'time step {dt} s too long for the differentiator time constant '
                         f'{time_constant} s (explicit Euler needs dt < 2 T)')


def dirty_derivative(x_f, rate, x, dt, time_constant, limit, started):
    """One channel of the differentiator at one instant, floats in and out (a compiled
    loop can run this source): x_f advanced by dt with the previous instant's rate (set to
    x on the first instant, started false), then the new rate (x - x_f) / T and the
    estimate D, the rate clipped to +-limit. Returns (x_f, rate, D)."""
    if started:
        x_f = x_f + dt * rate
    else:
        x_f = x
    rate = (x - x_f) / time_constant
    return x_f, rate, min(max(rate, -limit), limit)
