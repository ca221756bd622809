"""The virtual target of the whole mission (pure Python, no ROS): the path's target (7)
until it reaches the path's end, then what the mission's end behaviour asks for
(auv_common.mission): with ``stop`` it stays at the end; with ``loiter``, from the next
instant on, a target of the same gains (and d_x_hat) goes round the loiter circle about
the end (auv_path.loiter). The path node and the batch runner step it alike."""

from auv_path.loiter import loiter_path
from auv_path.virtual_target import VirtualTarget


class MissionTarget:
    """`step(eta, nu_r, dt) -> TargetOutput` as VirtualTarget's; `complete` stays true
    from the instant the path's end was reached (`completed_s`, that instant's s)."""

    def __init__(self, target, mission_end):
        self.path_target = target
        self.mission_end = mission_end
        self.loiter = None          # the VirtualTarget on the loiter circle, once there
        self.complete = False

    @property
    def active(self):
        """The VirtualTarget being stepped."""
        return self.loiter if self.loiter is not None else self.path_target

    def retune(self, k1, k2):
        """New gains of (7) for the target being stepped (and the loiter one to come)."""
        self.path_target.retune(k1, k2)
        if self.loiter is not None:
            self.loiter.retune(k1, k2)

    def step(self, eta, nu_r, dt):
        if self.complete and self.loiter is None and self.mission_end.behaviour == 'loiter':
            end = self.path_target.path.evaluate(self.path_target.path.length)
            path, loop_from = loiter_path(end.position, end.psi,
                                          self.mission_end.loiter_radius)
            self.loiter = VirtualTarget(path, self.path_target.k1, self.path_target.k2,
                                        d_x_hat0=self.path_target.d_x_hat,
                                        loop_from=loop_from)
        out = self.active.step(eta, nu_r, dt)
        if self.loiter is None:
            self.complete = out.complete
            return out
        return out._replace(complete=True)
