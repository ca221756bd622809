"""Angle helpers shared by every package (radians throughout)."""

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_to_pi(angle):
    """Wrap an angle (scalar or array, rad) to [-pi, pi)."""
    if isinstance(angle, float):   # the control loop's case; Python's float % is np.mod's
        return (angle + math.pi) % TWO_PI - math.pi
    wrapped = np.mod(np.asarray(angle, dtype=float) + math.pi, TWO_PI) - math.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
