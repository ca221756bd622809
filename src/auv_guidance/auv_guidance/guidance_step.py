"""The guidance node's work at one instant, without ROS: the node's callback and the
batch runner (auv_batch.batch) both call `GuidanceStep.step`.

Per instant t_k: at the first instant after the path's end with the loiter behaviour,
the law is retuned to the loiter speed (auv_common.mission); the odometry and the water
velocity through the node's navigation filter; the tracking errors and their measured
rates from the target (auv_guidance.error_rates.guidance_inputs); the law stepped over
at most one control period (auv_path.time_step); the LOS point it aims at
(auv_guidance.ilos.los_point).
"""

from typing import NamedTuple

from auv_common.mission import EndSwitch
from auv_common.navigation import condition
from auv_guidance.error_rates import guidance_inputs
from auv_guidance.ilos import los_point, with_speed
from auv_path.time_step import StepLimit


class GuidedInstant(NamedTuple):
    """One instant of the guidance node: the law's GuidanceOutput (reference, internals,
    internal_rates), the LOS point (NED, m; interfaces.LOS_FIELDS) and `loiter`: true at
    the instant the law was retuned to the loiter speed."""

    output: object
    los: tuple
    loiter: bool


class GuidanceStep:
    """`step(stamp_ns, dt, eta, nu, nu_r, target) -> GuidedInstant` of a GuidanceLaw
    (auv_guidance.laws.make_guidance), the MissionEnd, the control period (s, the longest
    step the law integrates) and the node's NavigationFilter (None: the inputs as they
    came). `complete_at(t_c)`: the path completed at t_c (path/complete); after a step
    `steps.gap` names a gap that began there."""

    def __init__(self, law, mission_end, control_period, navigation=None):
        self.law = law
        self.mission_end = mission_end
        self.steps = StepLimit(control_period)
        self.navigation = navigation
        self.end = EndSwitch()

    def complete_at(self, stamp_ns):
        """The path completed at the instant stamp_ns (the first report counts)."""
        self.end.complete_at(stamp_ns)

    @property
    def loitering(self):
        return self.end.ended and self.mission_end.behaviour == 'loiter'

    def gains(self, gains):
        """`gains` as the law flies them: at the loiter speed once loitering."""
        return with_speed(gains, self.mission_end.loiter_speed) if self.loitering else gains

    def retune(self, gains):
        """New gains (a parameter change) from the next instant on; the law's states kept."""
        self.law.retune(self.gains(gains))

    def step(self, stamp_ns, dt, eta, nu, nu_r, target):
        """The reference at the instant stamp_ns (ns), dt s after the previous one (0 on
        the first); eta, nu, nu_r as measured; target = (P_P [m, NED], theta_F, psi_F
        [rad], u_F [m/s], q_F, r_F [rad/s]) as the target message gives them."""
        loiter = self.end.switch(stamp_ns) and self.mission_end.behaviour == 'loiter'
        if loiter:
            self.law.retune(self.gains(self.law.gains))
        eta, nu, _ = condition(self.navigation,
                               {'odometry': (eta, nu), 'water_velocity': nu_r}, dt)
        errors, frame = guidance_inputs(eta, nu, *target)
        out = self.law.step(errors, frame, self.steps(dt))
        los = los_point(errors, frame, out.reference, target[0], self.law.look_ahead)
        return GuidedInstant(out, los, loiter)
