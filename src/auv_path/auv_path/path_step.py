"""The path node's work at one instant, without ROS: the node's callback and the batch
runner (auv_batch.batch) both call `PathStep.step`, so they cannot drift apart.

Per instant t_k: the matched odometry (eta, nu) and water velocity nu_r through the
node's navigation filter (auv_common.navigation, navigation.*), then the mission's
virtual target (7) (auv_path.mission_target: the hold at the path's end, the loiter
circle after it), integrated over at most one control period (auv_path.time_step).
"""

from typing import NamedTuple

from auv_common.navigation import condition


class PathInstant(NamedTuple):
    """One instant of the path node: the TargetOutput of the mission's target (its
    `complete` true from the path's end on), and the (eta, nu) it was computed from (the
    navigation filter's output: the errors' rates and the envelope use them)."""

    target: object
    eta: tuple
    nu: tuple


class PathStep:
    """`step(dt, eta, nu, nu_r) -> PathInstant` of a MissionTarget (auv_path.parameters.
    mission_target) and the node's NavigationFilter (None: the inputs as they came).
    After a step the target's `steps.gap` names a gap that began there (to be logged
    once) and `target.waiting` the hold at the end."""

    def __init__(self, target, navigation=None):
        self.target = target
        self.navigation = navigation

    def step(self, dt, eta, nu, nu_r):
        """The target at this instant, dt s after the previous one (0 on the first);
        eta = [x y z phi theta psi] (NED, rad), nu, nu_r (m/s, rad/s) as measured."""
        eta, nu, nu_r = condition(self.navigation,
                                  {'odometry': (eta, nu), 'water_velocity': nu_r}, dt)
        return PathInstant(self.target.step(eta, nu_r, dt), eta, nu)
