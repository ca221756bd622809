"""The time step an integrating law takes at an instant (pure Python, no ROS).

A law stepped at instant t_k integrates its states over dt = t_k - t_{k-1}. In
lockstep dt is one control period, always; on a vehicle's clock (`sync_mode: latest`)
an input that stops for seconds, or comes refused (NaN, bad frame), makes the next
instant's dt the whole gap, and integrating it at once moves the virtual target, or
winds an integral up, by seconds of motion in one instant. So a step integrates at most
one control period: dt up to one period (a relative slack of SLACK absorbs the
nanosecond rounding of the stamps) is integrated as it is, bit for bit; a longer dt is
integrated as one period. The states resume from where they were, at the law's own
rate, as if the gap had not been.

A step longer than GAP_PERIODS periods has at least one instant missing: a gap, named
once (`gap`) at the first such step after a step of at most one period; steps between
one and GAP_PERIODS periods (a late message) are integrated as one period too and
counted (`capped`), not named.
"""

import math

SLACK = 1e-6          # relative: dt <= period (1 + SLACK) is one period, as it came
GAP_PERIODS = 1.5     # a step longer than this many periods is a gap (an instant missed)


def check_period(period, source='control_period'):
    """The control period as a float, s; ValueError naming `source` unless it is a
    finite number > 0."""
    if isinstance(period, bool) or not isinstance(period, (int, float)) \
            or not math.isfinite(period) or period <= 0.0:
        raise ValueError(f'{source}: must be a finite number > 0 s, got {period!r}')
    return float(period)


class StepLimit:
    """`limit(dt) -> the dt to integrate` (s): dt itself up to one `period` (s), else
    one period. After each call `gap` is the dt (s) of a gap that begins at this step
    (to be named once), else None; `capped` counts the steps integrated as one period."""

    def __init__(self, period):
        self.period = check_period(period)
        self.capped = 0
        self.gap = None
        self._in_gap = False

    def __call__(self, dt):
        self.gap = None
        if dt <= self.period * (1.0 + SLACK):
            self._in_gap = False
            return dt
        self.capped += 1
        if dt > GAP_PERIODS * self.period:
            if not self._in_gap:
                self.gap = dt
            self._in_gap = True
        return self.period


def gap_text(source, gap, stepped, period):
    """The log line naming a gap of `gap` s in the input `source` after which `stepped`
    (the law's state) was integrated as one control period of `period` s, e.g.
    `odometry gap of 9.2 s: target stepped as one control period (0.1 s)`."""
    return (f'{source} gap of {gap:.1f} s: {stepped} stepped as one control period '
            f'({period:g} s)')
