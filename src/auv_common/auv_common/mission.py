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

from dataclasses import dataclass

from auv_common.schema import STR, Schema, Spec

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
        checked = PARAMETERS.check(values, source)
        return cls(checked['mission.end_behaviour'], checked['mission.loiter.radius'],
                   checked['mission.loiter.speed'])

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


_PLANNED = 'the end of the mission is planned at start'
PARAMETERS = Schema({
    'mission.end_behaviour': Spec("after the path's end: 'stop' (propeller stopped, fins "
                                  "neutral) or 'loiter' (circle the end at its depth)",
                                  kind=STR, choices=END_BEHAVIOURS, read_only=_PLANNED),
    'mission.loiter.radius': Spec("radius of the loiter circle about the path's end", 'm',
                                  low=0.0, low_open=True, read_only=_PLANNED),
    'mission.loiter.speed': Spec('desired relative surge speed u_rd while loitering', 'm/s',
                                 low=0.0, low_open=True, read_only=_PLANNED),
})
READ_ONLY = PARAMETERS.read_only()
