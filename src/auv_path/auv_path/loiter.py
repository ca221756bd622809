"""The loiter circle of the mission's end (auv_common.mission, `loiter`): a level circle
of radius R about the path's end point E, at its depth, flown clockwise seen from above
(psi increasing, right turns), and the way onto it.

From E, heading along the path's final azimuth psi_end (level), a half circle of radius
R/2 turning right ends at E + R n (n the right normal of the heading) heading the other
way, psi_end + pi: there the circle about E, flown clockwise, has that very tangent. So
the loiter path is two Helix segments of pitch 0 joined with a continuous tangent (the
curvature goes from 2/R to 1/R, a step like the path's own fillets); the virtual target
goes round the circle for good (VirtualTarget loop_from = the half circle's length).
"""

import math

import numpy as np

from auv_path.geometry import Helix, Path3D

CLOCKWISE = 1


def loiter_path(end_point, end_psi, radius):
    """(Path3D, loop_from): the entry half circle and one turn of the circle of `radius`
    (m) about `end_point` (NED, m), entered heading `end_psi` (rad); loop_from (m) is the
    arc length where the circle starts, the target's loop."""
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f'loiter radius must be > 0 m, got {radius}')
    end = np.asarray(end_point, dtype=float)
    entry = Helix(end, end_psi, 0.5 * radius, 0.0, 0.5, CLOCKWISE)
    right = np.array([-math.sin(end_psi), math.cos(end_psi), 0.0])
    circle = Helix(end + radius * right, end_psi + math.pi, radius, 0.0, 1.0, CLOCKWISE)
    return Path3D([entry, circle]), entry.length
