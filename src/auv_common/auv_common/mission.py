"""The end of the mission: what the graph does once the path is complete (pure Python, no
ROS; the path, guidance and autopilot nodes and the batch runner share it).

The path node reports the instant t_c at which the path is complete (path/complete,
stamped t_c): the vehicle within target.end_band of the end, or target.end_timeout after
the virtual target got there (auv_path.mission_target). From the first instant after t_c
on, for good:

- ``stop`` (the default): the autopilot commands `STOP` (propeller stopped, fins neutral);
  the vehicle coasts to rest on its drag and then drifts with the current.
- ``loiter``: the path node moves the target onto a circle of `loiter_radius` about the
  path's end, at its depth (auv_path.loiter), the guidance tracks it at `loiter_speed`, the
  autopilot keeps its law.

Parameters `mission.*` (config/run.yaml, shared by the nodes, read-only at run time).
"""

import math
from dataclasses import dataclass

from auv_common.params import ConfigError

END_BEHAVIOURS = ('stop', 'loiter')
FOLLOWING = 'following'   # the mission state before the end (mission/state)


@dataclass(frozen=True)
class MissionEnd:
    """The configured end behaviour: `behaviour` in END_BEHAVIOURS, the loiter circle's
    radius (m) and the speed u_rd on it (m/s)."""

    behaviour: str
    loiter_radius: float
    loiter_speed: float

    @classmethod
    def from_parameters(cls, values, source='mission parameters'):
        """From the flat parameters mission.end_behaviour, mission.loiter.radius,
        mission.loiter.speed; ConfigError naming a bad one."""
        behaviour = values['mission.end_behaviour']
        if behaviour not in END_BEHAVIOURS:
            raise ConfigError(f'{source}: mission.end_behaviour must be one of '
                              f'{END_BEHAVIOURS}, got {behaviour!r}')
        numbers = {}
        for key in ('mission.loiter.radius', 'mission.loiter.speed'):
            value = values[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value <= 0.0:
                raise ConfigError(f'{source}: {key} must be a number > 0, got {value!r}')
            numbers[key] = float(value)
        return cls(behaviour, numbers['mission.loiter.radius'], numbers['mission.loiter.speed'])

    def state(self, ended):
        """The mission state announced on mission/state: FOLLOWING before the end, then
        the end behaviour."""
        return self.behaviour if ended else FOLLOWING


class EndSwitch:
    """When a node switches to the end behaviour: at the first instant it computes after
    the completion instant t_c (`complete_at`), and for good."""

    def __init__(self):
        self.completed_ns = None   # t_c, once known
        self.ended = False         # switched

    def complete_at(self, stamp_ns):
        """The path completed at the instant stamp_ns (the first report counts)."""
        if self.completed_ns is None:
            self.completed_ns = int(stamp_ns)

    def switch(self, stamp_ns):
        """True once: at the first instant after t_c (the caller switches then)."""
        if self.ended or self.completed_ns is None or stamp_ns <= self.completed_ns:
            return False
        self.ended = True
        return True


PARAMETER_DESCRIPTIONS = {
    'mission.end_behaviour': "after the path's end: 'stop' (propeller stopped, fins "
                             "neutral) or 'loiter' (circle the end at its depth)",
    'mission.loiter.radius': "radius of the loiter circle about the path's end, m",
    'mission.loiter.speed': 'desired relative surge speed u_rd while loitering, m/s',
}
READ_ONLY = {'mission.': 'the end of the mission is planned at start'}
