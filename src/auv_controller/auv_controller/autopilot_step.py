"""The autopilot node's work at one instant, without ROS: the node's callback and the
batch runner (auv_batch.batch) both call `AutopilotStep.step`.

Per instant t_k: at the first instant after the path's end the node switches to the
mission's end behaviour (auv_common.mission); with 'stop' the command is STOP
(propeller stopped, fins neutral) from then on, else the odometry and water velocity go
through the node's navigation filter and the law (auv_controller.autopilot.make_autopilot)
steps with the reference.
"""

from auv_common.mission import EndSwitch
from auv_common.navigation import condition
from auv_controller.command import STOP


class AutopilotStep:
    """`step(stamp_ns, dt, reference, eta, nu, nu_r) -> Command` of an AutopilotLaw, the
    MissionEnd and the node's NavigationFilter (None: the inputs as they came).
    `complete_at(t_c)`: the path completed at t_c (path/complete); `switch(stamp_ns)`:
    true once, at the first instant after t_c (step makes it too: a caller that must
    know it before the step, to say so, may call it first)."""

    def __init__(self, law, mission_end, navigation=None):
        self.law = law
        self.mission_end = mission_end
        self.navigation = navigation
        self.end = EndSwitch()

    def complete_at(self, stamp_ns):
        """The path completed at the instant stamp_ns (the first report counts)."""
        self.end.complete_at(stamp_ns)

    def switch(self, stamp_ns):
        """True once: the first instant after the path's end (the end behaviour's start)."""
        return self.end.switch(stamp_ns)

    @property
    def stopped(self):
        """The end behaviour 'stop' is on: the command is STOP."""
        return self.end.ended and self.mission_end.behaviour == 'stop'

    def step(self, stamp_ns, dt, reference, eta, nu, nu_r):
        """The Command at the instant stamp_ns (ns), dt s after the previous one (0 on the
        first); reference: auv_common.reference.Reference; eta, nu, nu_r as measured.
        STOP (no internals) once stopped."""
        self.switch(stamp_ns)
        if self.stopped:
            return STOP
        eta, _, nu_r = condition(self.navigation,
                                 {'odometry': (eta, nu), 'water_velocity': nu_r}, dt)
        return self.law.step(reference, eta, nu_r, dt)
