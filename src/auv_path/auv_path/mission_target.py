"""The virtual target of the whole mission (pure Python, no ROS): the path's target (7)
until the vehicle reaches the path's end, then what the mission's end behaviour asks for
(auv_common.mission). The path node and the batch runner step it alike.

The path's end. When the target reaches the end it holds there (u_F = 0,
auv_path.virtual_target) and the path is complete at the first instant the vehicle is
within `end_band` (m) of the end point: at once when it already is. A vehicle that does
not get there within `end_timeout` (s, time since the target reached the end) is named
`end not reached` and the path is complete anyway, so that the end behaviour starts.
`end` says which, with the vehicle's distance to the end then.

The end behaviour, from the instant after completion: with ``stop`` the target stays at
the end; with ``loiter`` a target of the same gains (and d_x_hat) goes round the loiter
circle about the end (auv_path.loiter).

Time steps: every step integrates at most one control period (auv_path.time_step), so
after an odometry gap the target goes on from where it was at its law's speed; the end
wait counts the time that passed (the steps' dt as given).
"""

import math
from typing import NamedTuple

from auv_path.loiter import loiter_path
from auv_path.time_step import StepLimit
from auv_path.virtual_target import VirtualTarget, end_distance, end_report

TIME_SLACK = 1e-6     # s: the end wait, a sum of steps, compared with end_timeout


class EndState(NamedTuple):
    """How the path ended: the vehicle's distance to the end point (m) at completion,
    whether it was within the band, the time (s) from the target's arrival at the end to
    completion, and the sentence of auv_path.virtual_target.end_report."""

    distance: float
    within: bool
    waited: float
    text: str


def check_end_timeout(value, source='target.end_timeout'):
    """target.end_timeout as a float, s; ValueError unless a finite number >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0.0:
        raise ValueError(f'{source}: must be a finite number >= 0 s, got {value!r}')
    return float(value)


class MissionTarget:
    """`step(eta, nu_r, dt) -> TargetOutput` as VirtualTarget's, with `complete` true
    from the instant the path is complete (the vehicle within `end_band` m of the end, or
    `end_timeout` s after the target got there), for good.

    `period`: the control period (s), the longest step integrated (None: no limit, the
    core stepped by a caller that never gives more). After a step: `waiting` is the
    time (s) the target has held at the end for a vehicle outside the band (0.0 at the
    instant it got there; None otherwise), `end` the EndState once complete, `steps`
    the StepLimit (its `gap`: a gap that begins at this step)."""

    def __init__(self, target, mission_end, period=None, end_band=math.inf, end_timeout=0.0):
        self.path_target = target
        self.mission_end = mission_end
        self.steps = None if period is None else StepLimit(period)
        self.set_end(end_band, end_timeout)
        self.loiter = None          # the VirtualTarget on the loiter circle, once there
        self.complete = False
        self.waiting = None
        self.end = None

    @property
    def active(self):
        """The VirtualTarget being stepped."""
        return self.loiter if self.loiter is not None else self.path_target

    def retune(self, k1, k2):
        """New gains of (7) for the target being stepped (and the loiter one to come)."""
        self.path_target.retune(k1, k2)
        if self.loiter is not None:
            self.loiter.retune(k1, k2)

    def set_end(self, end_band, end_timeout):
        """A new band (m, > 0; inf: any distance is within) and wait (s, >= 0) for an
        end not yet reached. ValueError naming the bad one."""
        if not end_band > 0.0:
            raise ValueError(f'target.end_band: must be > 0 m, got {end_band!r}')
        self.end_band = float(end_band)
        self.end_timeout = check_end_timeout(end_timeout)

    def step(self, eta, nu_r, dt):
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f'time step must be finite and >= 0 s, got {dt}')
        step_dt = dt if self.steps is None else self.steps(dt)
        if self.complete and self.loiter is None and self.mission_end.behaviour == 'loiter':
            end = self.path_target.path.evaluate(self.path_target.path.length)
            path, loop_from = loiter_path(end.position, end.psi,
                                          self.mission_end.loiter_radius)
            self.loiter = VirtualTarget(path, self.path_target.k1, self.path_target.k2,
                                        d_x_hat0=self.path_target.d_x_hat,
                                        loop_from=loop_from)
        out = self.active.step(eta, nu_r, step_dt)
        if self.loiter is not None:
            return out._replace(complete=True)
        if out.complete and not self.complete:
            self._watch_end(out, dt)
        return out._replace(complete=self.complete)

    def _watch_end(self, out, dt):
        """The target is at the end (it holds there): complete once the vehicle is in
        the band, or the wait is over."""
        waited = 0.0 if self.waiting is None else self.waiting + dt
        distance, within, text = end_report(end_distance(out.errors), self.end_band)
        if within or waited >= self.end_timeout - TIME_SLACK:
            self.complete = True
            self.waiting = None
            self.end = EndState(distance, within, waited, text)
        else:
            self.waiting = waited
