"""Model uncertainty: a piecewise-constant schedule of one multiplier on every
hydrodynamic coefficient (auv_common.vehicle.HYDRODYNAMIC_COEFFICIENTS). The paper's:
x1.2 for 0-120 s, x1.0 for 120-240 s, x0.8 from 240 s (held after the last switch).
Its parameters (the plant's uncertainty.*) are `PARAMETERS`."""

import bisect

from auv_common.schema import FLOATS, POSITIVE, Schema, Spec
from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS

PARAMETERS = Schema({
    'uncertainty.times': Spec('start times of the multiplier intervals (the first 0, '
                              'increasing; the last held)', 's', kind=FLOATS, low=0.0),
    'uncertainty.multipliers': Spec('multiplier on every hydrodynamic coefficient, one per '
                                    'interval', kind=FLOATS, **POSITIVE),
})


class MultiplierSchedule:
    """multiplier(t) = multipliers[i] for times[i] <= t < times[i+1] (last held)."""

    def __init__(self, times, multipliers):
        times = list(PARAMETERS['uncertainty.times'].check(times, 'uncertainty.times'))
        multipliers = list(PARAMETERS['uncertainty.multipliers'].check(
            multipliers, 'uncertainty.multipliers'))
        if len(times) != len(multipliers) or not times:
            raise ValueError('uncertainty.times and uncertainty.multipliers must be non-empty '
                             f'and of equal length, got {len(times)} and {len(multipliers)}')
        if times[0] != 0.0:
            raise ValueError(f'uncertainty.times must start at 0.0 s, got {times[0]}')
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f'uncertainty.times must increase strictly, got {times}')
        self.times, self.multipliers = times, multipliers

    def __call__(self, t):
        """The multiplier in force at time t (s, >= 0)."""
        return self.multipliers[max(0, bisect.bisect_right(self.times, t) - 1)]

    def constant_over(self, t0, t1):
        """Whether the multiplier in force is the same at every time in [t0, t1]."""
        return bisect.bisect_right(self.times, t0) == bisect.bisect_right(self.times, t1)


def scaled_vehicle(vehicle, multiplier):
    """`vehicle` with every hydrodynamic coefficient multiplied by `multiplier`."""
    if multiplier == 1.0:
        return vehicle
    return vehicle.replace(**{name: getattr(vehicle, name) * multiplier
                              for name in HYDRODYNAMIC_COEFFICIENTS})
